// Placeholder: the verb is registered when it lands (until then `unihm-eval table` does not exist).
#include "evaluator/cli/commands.hpp"

namespace unihm::cli {
void add_table_command(CLI::App&, Action&) {}
}  // namespace unihm::cli
