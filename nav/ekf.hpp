// The loosely coupled, closed-loop error-state EKF of the paper (section 2.2).
//
// The nominal state (position, velocity, attitude: NavState) and the sensor-error estimates are
// whole-state; the filter keeps only the covariance P of the error state (error_state.hpp). After
// every accepted measurement the estimated errors are fed back into the nominal state and the sensor
// estimates, and the error state is reset to zero (closed loop), so no error mean is propagated.
//
// Ekf<15> is the paper's full filter (`ekf15`); Ekf<9> is its real-time variant (`ekf9`), which does
// not estimate the sensor errors: its drift and bias stay at the values given at initialisation.
//
// Per IMU sample: predict() compensates the raw increments with the sensor estimates, runs the
// strapdown mechanization and propagates P (every sample, or every covariance_decimation samples).
// Per GPS fix: updateGps() (gps_update.cpp) brings P up to date, forms the innovation and applies it.
// After every propagation and update P goes through the covariance guard (covariance_health.hpp),
// which repairs and counts what is not a covariance (covarianceHealth()); an update whose
// correction is not finite changes nothing (kNumericalError).
// Flight code: fixed-size matrices, no heap, no exceptions, no I/O; failures are reported as Status.
#pragma once

#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nav/covariance_health.hpp"
#include "nav/error_model.hpp"
#include "nav/error_state.hpp"
#include "nav/filter_config.hpp"
#include "nav/mechanization.hpp"
#include "nav/nav_state.hpp"

namespace nav {

enum class Status {
  kOk,
  kNotInitialised,
  kRejectedByGate,  // innovation failed the chi-square gate; nothing was changed
  kNumericalError,  // S not positive definite, or a non-finite value
  kBadInput,        // non-positive dt, non-finite measurement or standard deviation
  kResetToFix,      // rejected by the gate after cfg.gps_reset_after of rejections: position and
                    // velocity were reset to the fix, their covariance to the fix's
};

const char* toString(Status s);

// What one GPS update did, for logging, NIS statistics and tests. Rows are the paper's measurement
// order (equation 10): lat, lon, h, vE, vN, vU; only the first `dim` rows are valid.
struct GpsUpdateReport {
  Status status = Status::kNotInitialised;
  int dim = 0;                                   // 6 (position and velocity) or 3 (position only)
  Eigen::Matrix<double, 6, 1> innovation = Eigen::Matrix<double, 6, 1>::Zero();  // predicted - measured [rad, rad, m, m/s x3]
  Eigen::Matrix<double, 6, 1> innovation_m = Eigen::Matrix<double, 6, 1>::Zero();  // same, position in metres (N, E, U)
  Eigen::Matrix<double, 6, 6> S = Eigen::Matrix<double, 6, 6>::Zero();             // innovation covariance (filter units)
  double nis = 0.0;    // innovation' S^-1 innovation
  double gate = 0.0;   // chi-square threshold it was compared with
  bool accepted = false;
};

struct GpsMeasurementModel;  // nav/gps_update.hpp

template <int N>
class Ekf {
  static_assert(N == state::kFull || N == state::kNav, "Ekf supports the ekf15 and ekf9 state sets");

 public:
  static constexpr int kStates = N;
  static constexpr bool kEstimatesSensorErrors = (N == state::kFull);
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  // Starts the filter at s0 with sensor-error estimates (IMU body axes) and P0 built from
  // cfg.p0. Returns kBadInput for a non-positive noise parameter or correlation time.
  Status initialise(const FilterConfig& cfg, const NavState& s0, const Eigen::Vector3d& gyro_drift0_b,
                    const Eigen::Vector3d& accel_bias0_b);
  // Same, with an explicit initial covariance.
  Status initialise(const FilterConfig& cfg, const NavState& s0, const Eigen::Vector3d& gyro_drift0_b,
                    const Eigen::Vector3d& accel_bias0_b, const Matrix& P0);

  // One IMU sample of raw (uncompensated) increments in the body frame.
  Status predict(const ImuIncrement& imu);

  // One GPS fix, applied at the current filter time (the caller feeds IMU samples up to the fix's
  // time of validity first). Rejected fixes change nothing, unless every fix has been rejected for
  // cfg.gps_reset_after (Status::kResetToFix); accepted ones are fed back.
  GpsUpdateReport updateGps(const GpsFix& fix);

  // Brings P up to the current time (needed only with covariance_decimation > 1).
  void flushCovariance();

  // P at the current time without changing the filter: the propagation pending since the last
  // flush applied to a copy. For output, so that what is logged never changes what is computed.
  Matrix currentCovariance() const;

  bool initialised() const { return initialised_; }
  const NavState& state() const { return mech_.state(); }
  const Matrix& covariance() const { return P_; }  // as of the last propagation (see currentCovariance)
  const Eigen::Vector3d& gyroDrift() const { return gyro_drift_b_; }  // estimate [rad/s]
  const Eigen::Vector3d& accelBias() const { return accel_bias_b_; }  // estimate [m/s^2]
  const FilterConfig& config() const { return cfg_; }
  // Compensated angular rate of the last sample [rad/s], for the lever-arm velocity.
  const Eigen::Vector3d& lastOmegaIbB() const { return omega_ib_b_; }
  // What the covariance guard has repaired since initialise (covariance_health.hpp).
  const CovarianceHealth& covarianceHealth() const { return guard_.health(); }

  // Replaces P as given, without any check: the guard sees it at the next propagation or update.
  // For tests of the guard (and nothing else: a filter never needs it).
  void setCovarianceUnchecked(const Matrix& P) { P_ = P; }

  // Applies an estimated error dx (error_state.hpp conventions) to the nominal state and the
  // sensor estimates. Public so that other aiding sources and tests share one feedback.
  void feedback(const Vector& dx);

  // P <- (I - K H) P (I - K H)^T + K R K^T for an M-row measurement, then symmetrised.
  template <int M>
  void josephUpdate(const Eigen::Matrix<double, N, M>& K, const Eigen::Matrix<double, M, N>& H,
                    const Eigen::Matrix<double, M, M>& R);

 private:
  void propagatePending(Matrix& P) const;
  // Position (and velocity, if the fix has it) set to the fix; their covariance rows and columns
  // replaced by the fix's variances alone, since the state now comes from the fix.
  void resetToFix(const GpsMeasurementModel& m, bool with_velocity);

  FilterConfig cfg_;
  Strapdown mech_;
  Matrix P_ = Matrix::Identity();
  Eigen::Vector3d gyro_drift_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_ib_b_ = Eigen::Vector3d::Zero();
  // Covariance propagation pending since the last flush.
  double pending_dt_ = 0.0;
  Eigen::Vector3d pending_dvel_l_ = Eigen::Vector3d::Zero();
  int pending_samples_ = 0;
  // The Gauss-Markov coefficients of the last propagation interval (error_model.hpp); mutable
  // because currentCovariance() propagates a copy with the same interval.
  mutable GaussMarkovCache gm_cache_;
  CovarianceGuard<N> guard_;
  // Filter time of the first fix of the current run of rejected fixes [s]; NaN after an accepted one.
  double rejected_since_ = std::numeric_limits<double>::quiet_NaN();
  bool initialised_ = false;
};

using Ekf15 = Ekf<state::kFull>;
using Ekf9 = Ekf<state::kNav>;

extern template class Ekf<state::kFull>;
extern template class Ekf<state::kNav>;

// P0 (N x N) from the configured 1-sigma values at the position of s0.
template <int N>
Eigen::Matrix<double, N, N> initialCovariance(const FilterConfig& cfg, const NavState& s0);

}  // namespace nav
