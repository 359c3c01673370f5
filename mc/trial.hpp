// One Monte Carlo trial: the sensors of trial k synthesised from the shared truth, and every
// estimator of the scenario run on that same data.
//
// Pipeline per trial: ImuSynthesizer and GpsSynthesizer (sim/) -> alignment (nav::StaticLeveller over
// the scenario's stationary period, azimuth from GPS velocity or given) -> the estimators, each
// started from the same aligned state with an initial covariance that describes the alignment's
// real error -> one TrialEpoch per estimator at every output epoch (and optionally at every IMU
// epoch, for `insmc trial`).
//
// Estimators: ins_only (free inertial from the aligned start; its covariance is propagated by an
// ekf15_full that never updates, so its NEES tests the free-inertial error model), gps_only (the
// fix itself, held between fixes, with the receiver's reported sigmas), ekf15_full, ekf15_paper,
// ekf9_paper, ekf9_full (nav::Ekf<15> / nav::Ekf<9> with the `full` or `paper` error model).
//
// Frames and units: SI inside, l = ENU, body = right-forward-up (nav/nav.hpp). The IMU's samples are
// rotated from its own axes into the body frame with the known mounting before the filter sees them.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/nav.hpp"
#include "sim/effective_error.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace mc {

enum class EstimatorKind { kInsOnly, kGpsOnly, kEkf15Full, kEkf15Paper, kEkf9Paper, kEkf9Full };

struct EstimatorSpec {
  std::string name;
  EstimatorKind kind;
  int states() const;  // error states it carries a covariance for (0 for gps_only: it has none)
};

// The estimators a scenario names, in its order. Throws std::runtime_error for an unknown name.
std::vector<EstimatorSpec> estimatorsOf(const sim::Scenario& sc);

// The flight-code configuration the scenario's filter settings describe, for the given state set
// and error model: noise from the filter keys or, where a key is unset, from the IMU truth by the
// rule of sim/effective_error.hpp (the bias states' sigma and tau cover the turn-on, Gauss-Markov,
// g-sensitivity, scale-factor and misalignment terms at the drive's `motion`), tuning scales,
// chi-square gates from gate_probability (Boost.Math), the lever arm, covariance decimation.
nav::FilterConfig filterConfigOf(const sim::Scenario& sc, nav::ErrorModel model, const sim::DriveMotion& motion);

// ---- Alignment pieces shared with `insmc replay` (replay/replay.cpp) ----

// Initial 15-state covariance that describes the alignment's real error: position and velocity from
// the fix's reported sigmas; tilt from levelling (the horizontal accelerometer bias seen as gravity,
// correlated with the accelerometer-bias state) plus the averaged accelerometer noise
// (tilt_noise_sigma [rad]); azimuth_sigma [rad] of the given or GPS-course azimuth; and the
// attitude the gyros integrated over wait_s [s] between levelling and the start (correlated with the
// gyro-drift state). s is the start state, R_lb_at_levelling the levelled attitude.
Eigen::Matrix<double, 15, 15> alignmentCovariance(const nav::FilterConfig& cfg, const nav::NavState& s,
                                                  const Eigen::Matrix3d& R_lb_at_levelling, const nav::GpsFix& fix,
                                                  double tilt_noise_sigma, double azimuth_sigma, double wait_s,
                                                  bool azimuth_from_velocity);

// The levelled attitude `tilt` followed by the body rotation since levelling q_b0b, turned about
// the vertical so that the body's forward axis points along `azimuth` [rad].
struct AzimuthAlignment {
  Eigen::Matrix3d R_lb_level;  // the levelled attitude turned to the azimuth
  Eigen::Quaterniond q_lb;     // the attitude now
};
AzimuthAlignment alignToAzimuth(const nav::EulerAngles& tilt, const Eigen::Quaterniond& q_b0b, double azimuth);

// The IMU's state at time t from a fix at the antenna: position minus the lever arm (body frame,
// rotated with q_lb), the fix's velocity (zero if it has none), attitude q_lb.
nav::NavState imuStateAtFix(const nav::GpsFix& fix, double t, const Eigen::Quaterniond& q_lb,
                            const Eigen::Vector3d& lever_arm_b);

// What one estimator knows at one epoch, beside the truth.
struct TrialEpoch {
  int estimator = 0;  // index into the EstimatorSpec list
  double t = 0.0;     // [s]
  bool in_outage = false;
  nav::NavState estimate;
  nav::NavState truth;
  Eigen::Vector3d gyro_drift_est = Eigen::Vector3d::Zero(), accel_bias_est = Eigen::Vector3d::Zero();    // body [rad/s, m/s^2]
  Eigen::Vector3d gyro_drift_true = Eigen::Vector3d::Zero(), accel_bias_true = Eigen::Vector3d::Zero();  // body
  // Error state in nav/error_state.hpp conventions (computed minus true for navigation states,
  // true minus estimate for the sensor states), first `states` entries valid.
  Eigen::Matrix<double, 15, 1> error = Eigen::Matrix<double, 15, 1>::Zero();
  Eigen::Matrix<double, 15, 15> P = Eigen::Matrix<double, 15, 15>::Zero();
  int states = 0;      // 15, 9, 6 (gps_only: position and velocity) or 0
  bool has_nis = false;  // a GPS update was attempted since the previous epoch of this estimator
  nav::GpsUpdateReport gps;  // the last such update
};

struct TrialOptions {
  double output_dt = 1.0;       // output epoch interval [s] (0: every IMU epoch)
  int covariance_decimation = 0;  // override of the scenario's value when > 0
  // Test-only fault injection, so tests can show the gates fail: multiplies the process noise.
  double fault_q_scale = 1.0;
};

// What a trial did: how many IMU epochs it ran and whether its filters started (alignment done and
// a fix that gave an azimuth), and if not, why, in words a user can act on.
struct TrialRun {
  std::size_t imu_epochs = 0;
  bool started = false;
  double start_t = std::numeric_limits<double>::quiet_NaN();  // [s]
  std::string not_started_reason;  // "" when started
};

// Runs trial `trial` of the scenario on the shared truth. `sink` receives every TrialEpoch in
// time order (for each epoch, estimators in list order), none if the filters never start.
TrialRun runTrial(const sim::Scenario& sc, const sim::Trajectory& truth, const std::vector<EstimatorSpec>& estimators,
                     std::uint32_t trial, const TrialOptions& opt, const std::function<void(const TrialEpoch&)>& sink);

}  // namespace mc
