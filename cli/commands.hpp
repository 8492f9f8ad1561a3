#pragma once
// One file per verb; each adds its subcommand to the app and returns the action to run after parsing.
#include <functional>

#include <CLI/CLI.hpp>

namespace unihm::cli {

using Action = std::function<int()>;  // returns the exit code

void add_score_command(CLI::App& app, Action& action);  // score_command.cpp
void add_demo_command(CLI::App& app, Action& action);   // demo_command.cpp
void add_convert_command(CLI::App& app, Action& action);  // convert_command.cpp
void add_table_command(CLI::App& app, Action& action);    // table_command.cpp
void add_track_command(CLI::App& app, Action& action);    // track_command.cpp
void add_report_command(CLI::App& app, Action& action);   // report_command.cpp
void add_merge_command(CLI::App& app, Action& action);    // merge_command.cpp
void add_sample_command(CLI::App& app, Action& action);   // sample_command.cpp
void add_view_command(CLI::App& app, Action& action);     // view_command.cpp
void add_render_command(CLI::App& app, Action& action);   // render_command.cpp

}  // namespace unihm::cli
