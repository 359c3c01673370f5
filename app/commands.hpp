// The subcommands of insmc. Each one registers its options on the root CLI::App and returns the
// action main() runs when that subcommand was chosen; the action returns the process exit code.
//
// Exit codes shared by every command: 0 success, 1 any error, 2 a scenario or config file error
// (the message names FILE:LINE and the key), 3 a check failed (insmc gate), 4 the results are
// complete but carry warnings (printed on stderr, listed in summary.json: a trial whose filters
// never started, non-finite estimates, failed NEES solves, covariance repairs).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace app {

using CommandAction = std::function<int()>;
inline constexpr int kExitWarnings = 4;

CommandAction addRunCommand(CLI::App& root);     // app/run_cmd.cpp: insmc run
CommandAction addTrialCommand(CLI::App& root);   // app/run_cmd.cpp: insmc trial
CommandAction addSweepCommand(CLI::App& root);   // app/sweep_cmd.cpp: insmc sweep
CommandAction addGateCommand(CLI::App& root);    // app/gate_cmd.cpp: insmc gate
CommandAction addAllanCommand(CLI::App& root);   // app/allan_cmd.cpp: insmc allan
CommandAction addReplayCommand(CLI::App& root);  // app/replay_cmd.cpp: insmc replay
CommandAction addExportCommand(CLI::App& root);  // app/export_cmd.cpp: insmc export
// Further commands add their declaration here and one line in insmc.cpp.

}  // namespace app
