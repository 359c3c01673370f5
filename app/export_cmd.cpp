// insmc export: trial K of a scenario as i2Nav / RTKLIB files and replay configs (study/export.hpp):
// the command line and the text it prints. Exit codes as app/commands.hpp: 1 an error (an
// estimator replay cannot run, a trial whose filters never start), 2 a scenario file error.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "study/export.hpp"

namespace app {

CommandAction addExportCommand(CLI::App& root) {
  struct Options {
    std::string scenario, out;
    int trial = 0;
    std::optional<std::uint64_t> seed;
    std::optional<std::string> estimator;
    int decimation = 0;
    int gps_week = study::ExportConfig{}.gps_week;
    double start_sow = study::ExportConfig{}.start_sow;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand(
      "export", "Write trial K of a scenario as i2Nav text (IMU increments, GNSS, reference .nav) and an RTKLIB .pos, "
                "with insmc replay configs that reproduce the trial (see OUT/README.txt)");
  cmd->add_option("scenario", o->scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--trial", o->trial, "Trial index K [0-based], as for insmc trial")->required()->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", o->seed, "Random seed [integer] (default: the scenario's seed)");
  cmd->add_option("--out", o->out, "Output directory (a result directory: locked, export.json written last)")->required();
  cmd->add_option("--estimator", o->estimator,
                  "The filter the replay configs run (default: the scenario's first of ekf15_full, ekf15_paper, "
                  "ekf9_full, ekf9_paper)");
  cmd->add_option("--decimation", o->decimation, "Covariance decimation [IMU samples], as for insmc trial")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--gps-week", o->gps_week, "GPS week of the scenario's t = 0")->default_val(o->gps_week)->check(CLI::NonNegativeNumber);
  cmd->add_option("--start-sow", o->start_sow, "GPS second of week of the scenario's t = 0 [s]")
      ->default_val(o->start_sow)
      ->check(CLI::NonNegativeNumber);
  return [cmd, o]() -> int {
    if (!*cmd) return -1;
    study::ExportConfig c;
    c.scenario = o->scenario;
    c.trial = static_cast<std::uint32_t>(o->trial);
    c.seed = o->seed;
    c.out_dir = o->out;
    c.estimator = o->estimator;
    c.decimation = o->decimation;
    c.gps_week = o->gps_week;
    c.start_sow = o->start_sow;
    std::cout << study::exportTrial(c).report;
    return 0;
  };
}

}  // namespace app
