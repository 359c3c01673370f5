// insmc allan: the command line of the Allan study of a static IMU log (study/allan.hpp).
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "sim/imu_profiles.hpp"
#include "study/allan.hpp"

namespace app {

using namespace study;

CommandAction addAllanCommand(CLI::App& root) {
  struct Options {
    AllanConfig cfg;
    std::string type = "csv", time_unit = "s", accel_unit = "mps2", gyro_unit = "rad_s";
    std::vector<int> accel_columns{1, 2, 3}, gyro_columns{4, 5, 6};
    std::optional<std::string> out;
    bool no_plot = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand(
      "allan", "Overlapping Allan deviation of a static IMU log per axis: ARW/VRW, bias instability and rate random "
               "walk with their confidence, allan.csv, allan.json, profile.yaml (an imu: block) and allan.png");
  replay::ImuLogFormat& f = o->cfg.format;
  cmd->add_option("--imu", o->cfg.imu_file, "Static IMU log")->required()->check(CLI::ExistingFile);
  cmd->add_option("--format", o->type, "Log format")->check(CLI::IsMember(replay::imuLogTypeNames()))->capture_default_str();
  cmd->add_option("--delimiter", f.delimiter, "csv: one-character field delimiter, or 'whitespace'")->capture_default_str();
  cmd->add_option("--header-lines", f.header_lines, "csv: lines skipped at the top [count]")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--time-column", f.time_column, "csv: 0-based column of the time")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--accel-columns", o->accel_columns, "csv: 0-based columns of accel x y z")->expected(3)
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--gyro-columns", o->gyro_columns, "csv: 0-based columns of gyro x y z")->expected(3)
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--time-unit", o->time_unit, "csv: unit of the time column")
      ->check(CLI::IsMember(replay::timeUnitNames()))->capture_default_str();
  cmd->add_option("--accel-unit", o->accel_unit, "csv: unit of the specific force")
      ->check(CLI::IsMember(replay::accelUnitNames()))->capture_default_str();
  cmd->add_option("--gyro-unit", o->gyro_unit, "csv: unit of the angular rate")
      ->check(CLI::IsMember(replay::gyroUnitNames()))->capture_default_str();
  cmd->add_option("--accel-full-scale-g", f.accel_full_scale_g, "counts: MPU-6050 accel range [g]")
      ->check(CLI::IsMember({2, 4, 8, 16}))->capture_default_str();
  cmd->add_option("--gyro-full-scale-dps", f.gyro_full_scale_dps, "counts: MPU-6050 gyro range [deg/s]")
      ->check(CLI::IsMember({250, 500, 1000, 2000}))->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory (default: results/allan_<log stem>/)");
  cmd->add_option("--confidence", o->cfg.confidence, "Two-sided probability of the intervals [-]")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  cmd->add_option("--points-per-decade", o->cfg.points_per_decade, "Cluster sizes per decade of tau")
      ->check(CLI::Range(1, 100))->capture_default_str();
  cmd->add_option("--base-profile", o->cfg.base_profile, "Profile whose other error terms profile.yaml keeps")
      ->check(CLI::IsMember(sim::imuProfileNames()))->capture_default_str();
  cmd->add_flag("--no-plot", o->no_plot, "Do not run analysis/report/allan_plot.py");
  return [cmd, o]() -> int {
    if (!*cmd) return -1;
    AllanConfig cfg = o->cfg;
    try {
      cfg.format.type = replay::imuLogTypeFromName(o->type);
      cfg.format.time_scale = replay::timeScaleFromName(o->time_unit);
      cfg.format.accel_unit = replay::accelUnitFromName(o->accel_unit);
      cfg.format.gyro_unit = replay::gyroUnitFromName(o->gyro_unit);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("insmc allan: ") + e.what());
    }
    for (std::size_t i = 0; i < 3; ++i) {
      cfg.format.accel_columns[i] = o->accel_columns[i];
      cfg.format.gyro_columns[i] = o->gyro_columns[i];
    }
    if (o->out) cfg.out_dir = *o->out;
    cfg.plot = !o->no_plot;
    const AllanOutput out = runAllan(cfg);
    std::cout << out.table;
    if (cfg.plot && !out.plot_written) {
      std::cerr << "insmc allan: allan.png not written (allan.csv, allan.json and profile.yaml are): " << out.plot_error
                << "\n";
      return 1;
    }
    return 0;
  };
}

}  // namespace app
