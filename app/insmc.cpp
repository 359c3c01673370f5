// insmc: the command line of the Monte Carlo harness. Every subcommand lives in its own file and
// registers itself here (app/commands.hpp); `insmc --help` lists them.
// Exit codes: 0 success, 1 error, 2 scenario or config file error (FILE:LINE: ...), 3 a check failed.
#include <exception>
#include <iostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "sim/scenario_io.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"insmc: Monte Carlo simulation of a loosely coupled MEMS INS/GPS EKF.\n"
               "Exit codes: 0 ok, 1 error, 2 scenario or config file error, 3 a check failed."};
  cli.require_subcommand(1);

  // An action returns -1 when its subcommand was not the one chosen.
  std::vector<app::CommandAction> commands;
  commands.push_back(app::addRunCommand(cli));
  commands.push_back(app::addTrialCommand(cli));

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }

  try {
    for (const auto& action : commands) {
      const int rc = action();
      if (rc >= 0) return rc;
    }
  } catch (const sim::ScenarioError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "insmc: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
