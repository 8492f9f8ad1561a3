#pragma once
// One file per verb; each adds its subcommand to the app and returns the action to run after parsing.
#include <functional>

#include <CLI/CLI.hpp>

namespace unihm::cli {

using Action = std::function<int()>;  // returns the exit code

void add_score_command(CLI::App& app, Action& action);  // score_command.cpp
void add_demo_command(CLI::App& app, Action& action);   // demo_command.cpp

}  // namespace unihm::cli
