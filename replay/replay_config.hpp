// The configuration of one `insmc replay` (scenarios/replay/*.yaml): which logs, their formats and
// units, how the IMU sits in the body, how to align, and the filter (the same imu: and filter: keys
// as scenarios, read by sim::readImuConfig / sim::readFilterSettings).
//
// Keys (units in the suffix; errors are sim::ScenarioError "FILE:LINE: key '...': message"):
//   name, description
//   imu_log:       file (required) + the format keys of replay::readImuLogFormat (imu_log.hpp)
//   gnss_log:      file (required), format, time_offset_s, leap_seconds, header_lines, gap_factor,
//                  latency_s (stamps are arrival times; gnss_log.hpp GnssLogFormat),
//                  noise: {quality_scale, min_pos_sigma_m, ...} (gnss_log.hpp GnssNoise)
//   reference_log: (optional) file, format (i2nav_nav | rtklib_pos), time_offset_s, max_quality
//   odometer_log:  (optional; the ekf16_odo* estimators need it) file, delimiter, columns {time,
//                  distance | speed}, time_offset_s (odometer_log.hpp), and the sensor as a
//                  scenario's odometer: block describes it (rate_hz, wheel_radius_m, pulses_per_rev,
//                  scale_factor_sigma_pct, speed_noise_mps), from which the filter's noise follows
//   imu:           profile, mounting_rpy_deg (IMU axes -> body right-forward-up, R_bs of
//                  sim/imu_model.hpp), error overrides: the filter's noise defaults, as in scenarios
//   lever_arm_m:   GNSS antenna from the IMU in the body frame [m]
//   alignment:     level_s (static levelling over the first level_s seconds of the IMU log; 0: roll
//                  and pitch given), roll_deg, pitch_deg, tilt_sigma_deg (the given attitude at the
//                  log's start and its 1-sigma, only with level_s 0, where tilt_sigma_deg is required),
//                  azimuth_deg (the forward axis at the start, used when filter.azimuth is `given`),
//                  gyro_bias_from_static (default true with levelling: the mean rate at rest minus the
//                  Earth's rate starts the drift estimate), start_velocity_mps [E, N, U] and
//                  start_velocity_sigma_mps (a moving start from a GNSS log without velocity)
//   filter:        the scenario filter keys; estimators: exactly one of ekf15_full, ekf15_paper,
//                  ekf9_full, ekf9_paper, ekf18_gps, ekf21_sf, ekf24, ekf27_gs, ekf33 (the
//                  GPS-error layouts need gps_error_sigma_h_m, gps_error_sigma_v_m,
//                  gps_error_tau_s; the scale-factor and g-sensitivity ones take their sigmas from
//                  the imu: profile unless {gyro,accel}_scale_sigma_ppm or
//                  gyro_g_sensitivity_sigma_dph_per_g say otherwise); alignment_speed_mps, azimuth (gps | given),
//                  azimuth_sigma_deg, p0_*, covariance_decimation, ...
//   output:        interval_s (0: every IMU epoch, the default), start_s / end_s (replay only that
//                  part of the IMU log, seconds from its first record),
//                  outages: [{start_s, duration_s}] (GNSS removed, seconds from the first IMU record)
// Relative file names are resolved against the config's folder first, then the current directory,
// then $INSMC_SOURCE_DIR (the repository); the first that exists wins.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/alignment.hpp"
#include "replay/gnss_log.hpp"
#include "replay/imu_log.hpp"
#include "replay/odometer_log.hpp"
#include "replay/reference_log.hpp"
#include "sim/scenario.hpp"

namespace replay {

struct ReplayConfig {
  std::string name;
  std::string description;
  std::string source_path;  // the YAML file

  std::string imu_file;
  ImuLogFormat imu_format;
  std::string gnss_file;
  GnssLogFormat gnss_format;
  GnssNoise gnss_noise;
  std::optional<std::string> reference_file;
  ReferenceLogFormat reference_format;
  std::optional<std::string> odometer_file;
  OdometerLogFormat odometer_format;
  sim::OdometerSensor odometer;  // present with an odometer_log

  sim::ImuConfig imu;                                     // profile, mounting, error model
  Eigen::Vector3d lever_arm_b = Eigen::Vector3d::Zero();  // [m]
  double level_s = 0.0;                                   // [s]
  double azimuth = 0.0;                                   // given azimuth [rad]
  // Start the gyro-drift estimate at the mean rate over the levelling period: a consumer gyro's
  // turn-on bias (hundreds of deg/h) dwarfs the Earth rate (<= 15 deg/h) that the mean also holds;
  // filter.p0_gyro_bias_dph must cover that remainder.
  bool gyro_bias_from_static = true;
  double roll = 0.0, pitch = 0.0;  // given attitude at the log's start (level_s == 0) [rad]
  double tilt_sigma = 0.0;         // its 1-sigma [rad]
  std::optional<Eigen::Vector3d> start_velocity;  // [m/s] E, N, U
  Eigen::Vector3d start_velocity_sigma = Eigen::Vector3d::Constant(0.1);  // [m/s]
  sim::FilterSettings filter;

  double output_interval = 0.0;  // [s]; 0: every IMU epoch
  double start_s = 0.0;          // [s] from the first IMU record
  double end_s = std::numeric_limits<double>::infinity();
  std::vector<sim::OutageWindow> outages;  // [s] from the first IMU record
};

// Throws sim::ScenarioError for every problem of the file, including a log file that is not found.
ReplayConfig loadReplayConfig(const std::string& path);
// `base_dir` resolves relative log paths (the config's folder for a file).
ReplayConfig loadReplayConfigFromString(const std::string& text, const std::string& pseudo_path,
                                        const std::string& base_dir);

// The sim::filterConfigOf view of the config: a Scenario holding its imu, filter, lever arm and
// levelling period.
sim::Scenario scenarioView(const ReplayConfig& c);

// The alignment the config describes (sim::alignmentSettingsOf of the view, with the replay's own
// alignment keys).
nav::AlignmentSettings alignmentSettingsOf(const ReplayConfig& c);

// Parses "START:DURATION" [s] (the --outage option). Throws std::invalid_argument.
sim::OutageWindow parseOutage(const std::string& text);

}  // namespace replay
