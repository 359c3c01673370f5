// One Monte Carlo trial: the sensors of trial k synthesised from the shared truth, and every
// estimator of the scenario run on that same data.
//
// Pipeline per trial: ImuSynthesizer and GpsSynthesizer (sim/) -> alignment (nav::Aligner: static
// levelling over the scenario's stationary period, the attitude carried against the local frame,
// azimuth from GPS velocity or given) -> the estimators, each started from the same aligned state
// with the Aligner's initial covariance, which describes the alignment's real error -> one
// TrialEpoch per estimator at every output epoch (and optionally at every IMU epoch, for `insmc
// trial`).
//
// Estimators: ins_only (free inertial from the aligned start; its covariance is propagated by an
// ekf15_full that never updates, so its NEES tests the free-inertial error model), gps_only (the
// fix itself, held between fixes, with the receiver's reported sigmas), ekf15_full, ekf15_paper,
// ekf9_paper, ekf9_full (nav::Ekf<15> / nav::Ekf<9> with the `full` or `paper` error model),
// ekf18_gps, ekf21_sf, ekf24 (the larger layouts, below). Every filter takes each fix at its
// time of validity (nav::Ekf::updateGps), which filter.gps_latency_s may override.
//
// Frames and units: SI inside, l = ENU, body = right-forward-up (nav/nav.hpp). The IMU's samples are
// rotated from its own axes into the body frame with the known mounting before the filter sees them.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/nav.hpp"
#include "sim/effective_error.hpp"
#include "sim/gps_model.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace mc {

// The layouts beyond 15 (nav/error_state.hpp), all with the `full` error model:
//   kEkf18Gps  (ekf18_gps): + the receiver's Gauss-Markov position error, sigma and correlation
//              time from the scenario's gps: block (the truth's own model);
//   kEkf21Scale (ekf21_sf): + gyro and accelerometer scale factors, sigma from the IMU truth's
//              scale-factor sigma through the mounting, random constants; the noise rule then
//              leaves the scale factor out of the bias and white noise (sim::filterConfigOf);
//   kEkf24     (ekf24): both;
//   kEkf27GSens (ekf27_gs): + the GPS error and the gyro g-sensitivity (9 states, each element the
//              IMU truth's sigma, random constants; the noise rule leaves G out of bias and noise);
//   kEkf33     (ekf33): every optional block;
//   kEkf48     (ekf48): ekf33 + gyro and accelerometer misalignment + the gyro's in-run drift;
//   kEkf16Odo  (ekf16_odo): + the wheel odometer's scale factor, its sigma the truth odometer's
//              (a random constant), with the odometer update on (nav/odometer.hpp);
//   kEkf17Slip (ekf17_nhc): + the car's random lateral and vertical velocity as Gauss-Markov
//              states for the NHC (nav/nhc.hpp), the truth's vehicle model;
//   kEkf19Slip (ekf19_nhc): the same velocities as second-order processes with their rates
//              (nav/error_model.hpp: the slip pair; sim::filterConfigOf: its poles).
enum class EstimatorKind {
  kInsOnly, kGpsOnly, kEkf15Full, kEkf15Paper, kEkf9Paper, kEkf9Full, kEkf18Gps, kEkf21Scale, kEkf24, kEkf27GSens, kEkf33, kEkf48,
  kEkf16Odo, kEkf17Slip, kEkf19Slip
};

struct EstimatorSpec {
  std::string name;
  EstimatorKind kind;  // of sim::standardEstimator(name): the iekf* share their layout and noise
  int states() const;  // error states it carries a covariance for: its layout's size (6 for gps_only)
};

// The estimators a scenario names, in its order. Throws std::runtime_error for an unknown name.
std::vector<EstimatorSpec> estimatorsOf(const sim::Scenario& sc);

// The flight code's configuration comes from sim::filterConfigOf and sim::alignmentSettingsOf
// (sim/filter_setup.hpp), the alignment from nav::Aligner (nav/alignment.hpp): the replay uses the
// same two.

// What one estimator knows at one epoch, beside the truth.
struct TrialEpoch {
  int estimator = 0;  // index into the EstimatorSpec list
  double t = 0.0;     // [s]
  bool in_outage = false;
  nav::NavState estimate;
  nav::NavState truth;
  Eigen::Vector3d gyro_drift_est = Eigen::Vector3d::Zero(), accel_bias_est = Eigen::Vector3d::Zero();    // body [rad/s, m/s^2]
  Eigen::Vector3d gyro_drift_true = Eigen::Vector3d::Zero(), accel_bias_true = Eigen::Vector3d::Zero();  // body
  // Error state in nav/error_state.hpp conventions and the estimator's own layout order (computed
  // minus true for navigation states and the GPS error, true minus estimate for the sensor
  // states), first `states` entries valid; P likewise.
  static constexpr int kMaxStates = nav::state::kComplete;
  Eigen::Matrix<double, kMaxStates, 1> error = Eigen::Matrix<double, kMaxStates, 1>::Zero();
  // Only its top-left states x states is written: zeroing all 48 x 48 (18 KB) per epoch and
  // estimator cost the Monte Carlo 8 % of its time.
  Eigen::Matrix<double, kMaxStates, kMaxStates> P;
  int states = 0;      // the layout size (9, 15, 18, 21, 24), 6 (gps_only: position and velocity) or 0
  bool has_nis = false;  // a GPS update was attempted since the previous epoch of this estimator
  nav::GpsUpdateReport gps;  // the last such update
  // The non-holonomic constraint's last update since the previous epoch (the *_nhc estimators): its
  // NIS and dof (2; gated-out ones included; 0 without one). One per epoch, not the sum of the ten
  // a second: consecutive updates share the car's correlated slip, so their sum is not chi-square
  // in the summed dof, while one update per trial and epoch is, across independent trials.
  double nhc_nis = 0.0;
  int nhc_dof = 0;
  // The wheel odometer's last update since the previous epoch (the ekf16_odo* estimators): NIS and
  // dof (1; gated-out ones included; 0 without one), one per epoch for the same reason.
  double odo_nis = 0.0;
  int odo_dof = 0;
  // The *_zupt estimators' stop detector (nav/zupt.hpp): the verdict of its last window, 1
  // stationary, 0 moving; -1 without a detector.
  int stop_verdict = -1;
  // Whether the car stands (its shared truth's speed under 1 mm/s): a stopped car's rocking
  // (sim/scenario.hpp, idle) moves the trial's truth by millimetres a second, not its wheels.
  bool truth_standing = false;
};

struct TrialOptions {
  double output_dt = 1.0;       // output epoch interval [s] (0: every IMU epoch)
  int covariance_decimation = 0;  // override of the scenario's value when > 0
  // Test-only fault injection, so tests can show the gates fail: multiplies the process noise.
  double fault_q_scale = 1.0;
  // The drive's motion for the filter-noise rule (sim/effective_error.hpp), the same for every
  // trial; computed from the truth when null (runMonteCarlo computes it once).
  std::shared_ptr<const sim::DriveMotion> motion;
  // Taps on the data the filters see, for `insmc export` (study/export.hpp), which writes them out
  // so that a replay runs on exactly this trial. on_imu: every IMU epoch t [s] with its increment in
  // the body frame, as the filters (or the alignment) take it. on_fix: every delivered fix with the
  // IMU epoch t_applied [s] at which the trial hands it to the alignment or the filters (its
  // arrival, on the IMU grid). Empty: not called.
  std::function<void(double t, const nav::ImuIncrement& inc_b)> on_imu;
  std::function<void(const sim::GpsMeasurement& gm, double t_applied)> on_fix;
  // on_odometer: every odometer reading the trial's odometer delivered (before the start too).
  std::function<void(const nav::OdometerMeasurement& m)> on_odometer;
};

// A yaw bank's outcome in one trial: when it resolved, from the filters' start [s] (+inf: it never
// did, or gave up at its maximum duration), and whether its handover reset the filter's heading.
struct YawBankOutcome {
  bool on = false;
  double resolved_s = std::numeric_limits<double>::quiet_NaN();
  bool reset = false;
};

// What a trial did: how many IMU epochs it ran and whether its filters started (alignment done and
// a fix that gave an azimuth), and if not, why, in words a user can act on.
struct TrialRun {
  std::size_t imu_epochs = 0;
  bool started = false;
  double start_t = std::numeric_limits<double>::quiet_NaN();  // [s]
  std::string not_started_reason;  // "" when started
  // Per estimator (list order): the covariance repairs of its filter (nav/covariance_health.hpp;
  // 0 for ins_only's never, gps_only has no filter).
  std::vector<std::uint64_t> covariance_repairs;
  // Per estimator: fixes its filter refused for their time of validity (nav::Status::kFixTooOld,
  // kFixInFuture: a latency beyond the state history, or filter.gps_latency_s above the truth's).
  std::vector<std::uint64_t> fix_time_rejections;
  // Per estimator: non-holonomic constraint updates its gate rejected, and stationary windows whose
  // zero-velocity update was refused (the filter's speed above filter.zupt.max_speed_mps or the
  // gate): aids that did not apply, counted so that none is silent.
  std::vector<std::uint64_t> nhc_rejections, zupt_refusals;
  // Per estimator: odometer readings its filter did not apply (gate, interval outside the history
  // or the configured range); and the readings the odometer lost (its dropout) in this trial.
  std::vector<std::uint64_t> odometer_rejections;
  std::uint64_t odometer_dropouts = 0;
  // Per estimator: what its yaw bank did (nav/yaw_bank.hpp; `on` false without one).
  std::vector<YawBankOutcome> yaw_bank;
  // What the filters were configured with, so a replay can be given the same values: the filter
  // configurations of the two error models (sim::filterConfigOf after the decimation override and
  // the fault scale), the alignment settings, and the azimuth the start took when filter.azimuth is
  // `given` (the truth's plus its drawn error [rad]; NaN otherwise or when not started).
  // config_scale: ekf21_sf and ekf24; config_gsens: ekf27_gs; config_every: ekf33; config_complete: ekf48.
  nav::FilterConfig config_full, config_paper, config_scale, config_gsens, config_every, config_complete;
  nav::AlignmentSettings alignment;
  double given_azimuth = std::numeric_limits<double>::quiet_NaN();
  double start_fix_t = std::numeric_limits<double>::quiet_NaN();  // time of validity of the fix it started on [s]
};

// Runs trial `trial` of the scenario on the shared truth. `sink` receives every TrialEpoch in
// time order (for each epoch, estimators in list order), none if the filters never start.
TrialRun runTrial(const sim::Scenario& sc, const sim::Trajectory& truth, const std::vector<EstimatorSpec>& estimators,
                     std::uint32_t trial, const TrialOptions& opt, const std::function<void(const TrialEpoch&)>& sink);

}  // namespace mc
