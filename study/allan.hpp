// The Allan study behind `insmc allan`: the noise terms of an IMU from a static log, as the function
// the command line and the tests share.
//
// Model: each of the six sensor axes (gyro x y z, accel x y z, the log's own sensor axes s) is
// white noise + first-order Gauss-Markov drift + rate random walk, the error model of
// sim/imu_model.hpp and of the filter. The overlapping Allan deviation of each axis
// (analysis/allan.hpp) gives the IEEE Std 952 readings (-1/2 line at 1 s, flicker floor / 0.664,
// +1/2 line at 3 s) and the joint fit of that model, each with a chi-square confidence interval
// from the edf of the ADEV where it is read. Units: SI inside (rad/s, m/s^2, s); the JSON, the
// profile and the table add datasheet units (deg/sqrt(h), deg/h, m/s/sqrt(h), ug/sqrt(Hz), mg).
//
// Output directory (default results/allan_<log stem>/), locked for the analysis and emptied of
// the previous one (study/result_dir.hpp), every file atomic (study::AtomicFile):
//   allan.csv     tau and, per axis, ADEV with its confidence bounds and edf (units in the names)
//   allan.json    the fits with their intervals per axis, in SI and datasheet units; written after
//                 allan.csv and profile.yaml, with the run id and their manifest in its "run"
//   profile.yaml  an `imu:` block in the scenario keys (sim/scenario_io.cpp): the joint fit's
//                 noise terms on top of a base profile; `imu: {profile_file: profile.yaml}` in a
//                 scenario, or the block pasted into one, uses it
//   allan.png     analysis/report/allan_plot.py (python3 + matplotlib); if it fails the other
//                 files stay and AllanOutput::plot_error says why
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "analysis/allan.hpp"
#include "study/files.hpp"
#include "study/result_dir.hpp"
#include "replay/imu_log.hpp"
#include "sim/scenario.hpp"

namespace study {

struct AllanConfig {
  std::filesystem::path imu_file;
  replay::ImuLogFormat format;
  std::optional<std::filesystem::path> out_dir;  // default results/allan_<imu_file stem>
  double confidence = 0.683;       // two-sided probability of every interval [-]
  int points_per_decade = 10;
  std::string base_profile = "mpu6050";  // the profile the noise terms override
  bool plot = true;
  std::string python = reportPython();  // for allan_plot.py (study/files.hpp)
};

struct AllanAxis {
  std::string sensor;  // "gyro" or "accel"
  std::string axis;    // "x", "y", "z"
  analysis::AllanDeviation curve;
  analysis::AxisNoiseFit fit;
};

struct AllanOutput {
  std::filesystem::path out_dir;
  std::size_t samples = 0;
  double dt = 0.0;  // median sample interval [s]
  std::array<AllanAxis, 6> axes;  // gyro x y z, accel x y z
  sim::ImuErrors profile;         // the noise terms written to profile.yaml, on the base profile
  nlohmann::json json;            // allan.json
  std::string profile_yaml;       // profile.yaml
  std::string table;              // the fits as printed to stdout
  bool plot_written = false;
  std::string plot_error;         // why allan.png is missing ("" if written or not asked for)
};

// Reads the log, analyses it and writes the files. Throws sim::ScenarioError "FILE:LINE: ..." for a
// log the Allan deviation cannot use (a malformed, duplicate, backwards or missing sample: the
// analysis needs an unbroken uniformly sampled record) and std::runtime_error for the rest (an
// unreadable file, too short a record, an unknown base profile, a write failure).
AllanOutput runAllan(const AllanConfig& cfg);

// The profile.yaml text for `errors` (only the noise keys; the rest comes from `base_profile`).
std::string allanProfileYaml(const sim::ImuErrors& errors, const std::string& base_profile, const std::string& header);

}  // namespace study
