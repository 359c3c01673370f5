// insmc export: trial K of a scenario written as the logs other filters read, plus the replay
// configs that run this harness's own filter on them, so that a replay of the files is the trial.
//
// The data are tapped from mc::runTrial itself (TrialOptions::on_imu / on_fix), so they are the
// trial's exactly: the same seed streams, every sensor error already in the increments (scale
// factor, misalignment, g-sensitivity, quantisation, saturation: whatever the format has no field
// for), the fixes as delivered (outages removed, latency applied).
//
// Files in OUT (a result directory, study/result_dir.hpp: locked, each file atomic, export.json last
// with the manifest):
//   imu.txt       i2Nav / KF-GINS IMU text: sow, angular increments x y z [rad], velocity increments
//                 x y z [m/s] over the interval since the previous line, axes forward-right-down
//                 (body right-forward-up (x, y, z) -> frd (y, x, -z)); the first line is the start of
//                 the first interval (zero increments). Every IMU epoch of the drive.
//   gnss.txt      i2Nav 13-column GNSS text: sow, lat lon [deg], h [m], std N E D [m], vN vE vD [m/s],
//                 std vN vE vD [m/s]: the fixes the trial's filter receives, stamped at the IMU epoch at
//                 which it takes them (its arrival: validity + latency, on the IMU grid). Antenna.
//   gnss.pos      the same fixes as an RTKLIB solution (GPST calendar time, RTKLIB's own column widths:
//                 lat/lon 1e-9 deg, h 0.1 mm, sigmas 0.1 mm, velocity 0.01 mm/s; Q 5).
//   truth.nav     i2Nav reference: week sow lat lon h [deg, m] vN vE vD [m/s] roll pitch yaw [deg]
//                 (frd body in NED), the IMU's true state at every IMU epoch.
//   replay.yaml, replay_rtklib.yaml   insmc replay configs over imu.txt + gnss.txt (gnss.pos) +
//                 truth.nav, with every filter value the trial used written out (SI keys where the
//                 loader has them, otherwise values that read back to the same bits), checked after
//                 writing by loading them back and comparing the configuration the replay would build
//                 with the trial's, field by field.
//   README.txt    the above for a reader of the files.
// Numbers are written in the shortest text that reads back to the same double (std::to_chars),
// except in gnss.pos, which keeps RTKLIB's fixed decimals (the replay test states the tolerance
// that follows from them).
//
// Time: the scenario's t = 0 is GPS week `gps_week`, second of week `start_sow`; files count
// seconds of week. Units SI at the interface; degrees only in the files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace study {

struct ExportConfig {
  std::filesystem::path scenario;
  std::uint32_t trial = 0;
  std::optional<std::uint64_t> seed;     // overrides the scenario's seed
  std::filesystem::path out_dir;
  std::optional<std::string> estimator;  // default: the scenario's first estimator replay can run
  int decimation = 0;                    // covariance decimation override (> 0), as `insmc trial --decimation`
  int gps_week = 2300;                   // GPS week of the scenario's t = 0 (2024-02-04)
  double start_sow = 345600.0;           // [s] its second of week (Wednesday 00:00 GPST)
};

struct ExportOutput {
  std::filesystem::path out_dir;
  nlohmann::json manifest;  // export.json
  std::string report;       // the text for stdout
};

// The estimators `insmc replay` runs: one GNSS-aided filter (ekf15_full, ekf15_paper, ekf9_full,
// ekf9_paper). ins_only and gps_only are not filters a replay can run.
bool replayCanRun(const std::string& estimator);

// Loads the scenario (sim::ScenarioError for a bad file), checks the options (std::runtime_error
// naming the option: an estimator not in the scenario or not replayable, a drive that crosses the
// end of the GPS week), locks and cleans OUT, runs the trial and writes the files. Throws
// std::runtime_error if the trial's filters never start (nothing is exported then).
ExportOutput exportTrial(const ExportConfig& config);

}  // namespace study
