// Placeholder: the verb is registered when it lands (until then `unihm-eval track` does not exist).
#include "evaluator/cli/commands.hpp"

namespace unihm::cli {
void add_track_command(CLI::App&, Action&) {}
}  // namespace unihm::cli
