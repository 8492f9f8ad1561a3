// Placeholder: the verb is registered when it lands (until then `unihm-eval merge` does not exist).
#include "evaluator/cli/commands.hpp"

namespace unihm::cli {
void add_merge_command(CLI::App&, Action&) {}
}  // namespace unihm::cli
