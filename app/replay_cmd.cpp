// insmc replay: recorded IMU and GNSS logs through the flight filter (study/replay_run.hpp): the
// command line, the text it prints and the exit code (4 when the replay met problems: log faults
// with their lines, non-finite rows; all also in summary.json's warnings).
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "study/replay_run.hpp"

namespace app {

CommandAction addReplayCommand(CLI::App& root) {
  struct Options {
    std::string config;
    std::optional<std::string> out_dir;
    std::vector<std::string> outages, outages_at;
    std::optional<double> interval;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand(
      "replay", "Replay recorded IMU and GNSS logs through the flight filter; write solution.csv and summary.json");
  cmd->add_option("--config", o->config, "Replay config YAML (scenarios/replay/*.yaml)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out_dir, "Output directory (default: results/replay/<config name>/)");
  cmd->add_option("--outage", o->outages,
                  "Remove GNSS over START:DURATION [s, START from the first IMU record, printed as the time base]; repeatable");
  cmd->add_option("--outage-at", o->outages_at,
                  "Remove GNSS over START:DURATION [s, START in the logs' own time, as printed]; repeatable");
  cmd->add_option("--interval", o->interval, "Output interval [s] (default: the config's; 0 = every IMU epoch)")
      ->check(CLI::NonNegativeNumber);
  return [cmd, o]() -> int {
    if (!*cmd) return -1;
    replay::ReplayOptions opt;
    try {
      for (const std::string& s : o->outages) opt.extra_outages.push_back(replay::parseOutage(s));
      for (const std::string& s : o->outages_at) opt.extra_outages_at.push_back(replay::parseOutage(s));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
    opt.output_interval = o->interval;
    const study::ReplayOutput out =
        study::runReplayStudy(o->config, opt, o->out_dir ? std::optional<std::filesystem::path>(*o->out_dir) : std::nullopt);
    std::cout << out.report;
    for (const study::RunWarning& w : out.warnings) std::cerr << "insmc replay: warning [" << w.code << "]: " << w.message << "\n";
    return out.warnings.empty() ? 0 : kExitWarnings;
  };
}

}  // namespace app
