// Placeholder: the verb is registered when it lands (until then `unihm-eval report` does not exist).
#include "evaluator/cli/commands.hpp"

namespace unihm::cli {
void add_report_command(CLI::App&, Action&) {}
}  // namespace unihm::cli
