// The replay engine: recorded IMU and GNSS logs through exactly the flight code (nav::Ekf<15> or
// nav::Ekf<9>, nav::StaticLeveller, nav::azimuthFromVelocity), configured as the Monte Carlo
// configures it (mc::filterConfigOf, mc::alignmentCovariance, mc::alignToAzimuth).
//
// Pipeline: the IMU log is streamed record by record, rotated into the body (right-forward-up)
// with the configured mounting, and turned into increments (rates: rate * dt over the interval
// that ends at the sample, the sample taken as the interval's mean rate). The GNSS log is merged by
// time: a fix whose time falls inside an IMU interval splits that interval's increment in
// proportion to time (constant rate within one sample), the filter is propagated to the fix time,
// updated, then propagated over the rest. Fixes in an outage window are not applied.
//
// Alignment: static levelling over the first level_s seconds (the log must start at rest), then
// the gyros carry the attitude until a fix gives the azimuth (GNSS course once faster than
// filter.alignment_speed, or the given azimuth); the filter starts there with the alignment
// covariance of the Monte Carlo.
//
// Output: one CSV row per output epoch (every IMU epoch by default): the solution (geodetic deg, m,
// ENU m/s, pitch/roll/azimuth deg), its standard deviations (as of the last covariance
// propagation, at most covariance_decimation samples old, so that logging never costs a
// propagation) and the sensor-error estimates. With a reference: errors at each reference epoch
// on its grid, of the solution before any GNSS update at that same instant (interpolated linearly
// within one propagation step), as analysis::EpochRecord into the Monte Carlo's EpochStatistics and
// OutageStatistics (one trial), plus plain statistics and the per-outage drift.
// Units SI inside; time is the logs' common time scale [s].
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/consistency.hpp"
#include "nav/attitude.hpp"
#include "nav/covariance_health.hpp"
#include "nav/land_aids.hpp"
#include "replay/log_text.hpp"
#include "replay/replay_config.hpp"

namespace replay {

// Interval of the consistency statistics' grid [s]: the Monte Carlo engine's output epochs
// (ReplayResult::statistics_interval).
inline constexpr double kStatisticsInterval = 1.0;

struct ReplayOptions {
  std::vector<sim::OutageWindow> extra_outages;     // --outage, [s] from the first IMU record
  std::vector<sim::OutageWindow> extra_outages_at;  // --outage-at, [s] in the logs' own time
  std::optional<double> output_interval;         // overrides output.interval_s [s]
  bool write_solution = true;                    // false: no CSV rows (statistics only)
};

// Plain error statistics over reference epochs [m, m/s].
struct ErrorStats {
  std::int64_t count = 0;
  double h_rms = analysis::kNaN, h_p50 = analysis::kNaN, h_p95 = analysis::kNaN, h_max = analysis::kNaN;
  double v_rms = analysis::kNaN, v_max = analysis::kNaN;  // vertical
  double vel_rms = analysis::kNaN;                         // 3-D velocity error
  double att_rms_deg = analysis::kNaN;                     // attitude misalignment norm, if known
};

struct OutageDrift {
  double start = 0.0, duration = 0.0;  // [s] from the first IMU record
  std::int64_t reference_epochs = 0;   // reference epochs inside the window
  double end_h_err_m = analysis::kNaN;  // at the last reference epoch inside the window
  double max_h_err_m = analysis::kNaN;  // largest inside the window
  double end_v_err_m = analysis::kNaN;
  // The filter's own view at that last epoch: sqrt(trace) of its horizontal position covariance
  // [m] and the 2-dof NEES of the horizontal error (chi-square(2) for a consistent filter).
  double end_sigma_h_m = analysis::kNaN;
  double end_nees_h = analysis::kNaN;
};

struct ReplayResult {
  std::size_t imu_records = 0;  // good IMU records read
  std::size_t imu_epochs = 0;   // IMU epochs run through the filter (after the start)
  std::size_t rows = 0;         // CSV rows written
  std::size_t gnss_fixes = 0, gnss_dropped = 0, gnss_in_outage = 0;
  std::size_t gnss_accepted = 0, gnss_rejected = 0, gnss_failed = 0;
  std::size_t gnss_resets = 0;  // rejected fixes that reset the filter to the fix (nav::Status::kResetToFix)
  // Rows and reference epochs whose solution held a non-finite value: counted, never skipped
  // silently (the statistics leave them out and say how many).
  std::size_t nonfinite_rows = 0;
  std::size_t nonfinite_reference_epochs = 0;
  nav::CovarianceHealth covariance;  // what the filter's covariance guard repaired
  // The yaw bank of a *_gsf estimator (nav/yaw_bank.hpp): whether it ran, whether it resolved and
  // when [s, the logs' time], whether its handover reset the heading, and the filter's heading
  // minus the bank's when it resolved [rad]; NaN where it does not apply.
  bool yaw_bank = false, yaw_bank_resolved = false, yaw_bank_reset = false;
  double yaw_bank_t = analysis::kNaN, yaw_bank_disagreement = analysis::kNaN;
  // The land-vehicle aids of a *_nhc / *_zupt estimator (nav/land_aids.hpp): what they did.
  nav::LandAidCounts aids;
  std::size_t odometer_before_start = 0;  // odometer intervals that began before the filter started
  nav::FilterConfig filter;          // the configuration the filter ran with (keys + the noise rule)
  double t_first = 0.0;   // first IMU record [s]
  double t_start = 0.0;   // filter start [s]
  double t_last = 0.0;    // last IMU epoch [s]
  double level_duration = 0.0;  // [s]
  nav::EulerAngles start_attitude{0.0, 0.0, 0.0};
  double azimuth_sigma = 0.0;  // [rad]
  bool started = false;
  std::vector<sim::OutageWindow> outages;  // all windows, [s] from t_first
  bool has_reference = false;
  // The consistency statistics (epochs, outage_summary) use every reference epoch on a grid of
  // this interval [s]: kStatisticsInterval, or the reference's own interval if longer.
  double statistics_interval = analysis::kNaN;
  std::optional<analysis::EpochStatisticsSummary> epochs;
  std::optional<analysis::OutageSummary> outage_summary;
  ErrorStats all, gps_available, in_outage;
  std::vector<OutageDrift> drifts;
  double rms_max_drift_m = analysis::kNaN;  // RMS over outages of the per-outage maximum (KF-GINS method)
  LogIssues issues;
  double wall_s = 0.0;
  double cpu_s = 0.0;  // process CPU time of the replay (one thread: the one-core figure on a busy machine)
  double epochsPerSecond() const { return wall_s > 0.0 ? static_cast<double>(imu_epochs) / wall_s : 0.0; }
  double epochsPerCpuSecond() const { return cpu_s > 0.0 ? static_cast<double>(imu_epochs) / cpu_s : 0.0; }
};

// The solution file's columns for a filter of `states` error states: the 15-state columns, then
// the optional layout blocks it has (GPS error E, N, U [m]; scale factors per body axis [ppm];
// the odometer's scale factor [ppm]; the car's lateral and vertical slip velocity [m/s]),
// the GNSS counters, and the land-vehicle aids a filter runs: with the stop detector `stationary`
// (its last window's verdict: 1, 0, -1 before the first), with the NHC `nhc_updates` (since the
// previous row) and the last update's innovation (the constrained point's lateral and vertical
// velocity, predicted minus zero [m/s]) and NIS.
std::vector<std::string> solutionCsvColumns(int states = nav::state::kFull, bool nhc = false, bool zupt = false);

// Runs the replay; `sink` receives the CSV text (header first) in large chunks. Throws
// std::runtime_error for what stops a replay (unreadable file, levelling failed, the filter
// rejecting its configuration); log problems go to ReplayResult::issues instead.
ReplayResult runReplay(const ReplayConfig& config, const ReplayOptions& options,
                       const std::function<void(std::string_view)>& sink);

}  // namespace replay
