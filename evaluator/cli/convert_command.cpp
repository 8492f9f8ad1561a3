// Placeholder: the verb is registered when it lands (until then `unihm-eval convert` does not exist).
#include "evaluator/cli/commands.hpp"

namespace unihm::cli {
void add_convert_command(CLI::App&, Action&) {}
}  // namespace unihm::cli
