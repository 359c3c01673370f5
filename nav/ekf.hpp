// The loosely coupled, closed-loop error-state EKF of the paper (section 2.2).
//
// The nominal state (position, velocity, attitude: NavState) and the sensor-error estimates are
// whole-state; the filter keeps only the covariance P of the error state (error_state.hpp). After
// every accepted measurement the estimated errors are fed back into the nominal state and the sensor
// estimates, and the error state is reset to zero (closed loop), so no error mean is propagated.
//
// Ekf<15> is the paper's full filter (`ekf15`); Ekf<9> is its real-time variant (`ekf9`), which does
// not estimate the sensor errors: its drift and bias stay at the values given at initialisation.
// Ekf<18>, Ekf<21>, Ekf<24>, Ekf<27>, Ekf<33> add the optional blocks of error_state.hpp (GPS
// Gauss-Markov position error, gyro and accelerometer scale factors, gyro g-sensitivity), Ekf<16>
// the wheel odometer's scale factor: N names the layout (StateLayout<N>).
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
#include "nav/state_history.hpp"
#include "nav/yaw_bank.hpp"

namespace nav {

enum class Status {
  kOk,
  kNotInitialised,
  kRejectedByGate,  // innovation failed the chi-square gate; nothing was changed
  kNumericalError,  // S not positive definite, or a non-finite value
  kBadInput,        // non-positive dt, non-finite measurement or standard deviation
  kResetToFix,      // rejected by the gate after cfg.gps_reset_after of rejections: the filter was
                    // reset to the fix (Ekf::resetToFix)
  kFixTooOld,       // the fix's time of validity is older than the state history holds; nothing changed
  kFixInFuture,     // the fix's time of validity is after the current filter time; nothing changed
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
  double lag = 0.0;    // filter time minus the fix's time of validity [s] (0: applied at its epoch)
  bool accepted = false;
};

struct GpsMeasurementModel;  // nav/gps_update.hpp

template <int N>
class Ekf {
 public:
  using Layout = StateLayout<N>;
  static constexpr int kStates = N;
  static constexpr bool kEstimatesSensorErrors = Layout::kHasBias;
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  // IMU epochs of nominal solution kept for delayed fixes: 1.28 s at 50 Hz, 0.64 s at 100 Hz.
  using History = StateHistory<64>;
  // A fix this close to an IMU epoch [s] is valid at it (the replay's split tolerance).
  static constexpr double kFixTimeTolerance = 1e-6;
  // Gauss-Newton refinements of an invariant filter's update (gps_update.cpp: its position
  // residual is nonlinear in attitude times position error); it stops earlier once converged.
  static constexpr int kInvariantUpdateIterations = 3;

  // Starts the filter at s0 with sensor-error estimates (IMU body axes) and P0 built from
  // cfg.p0. Returns kBadInput for a non-positive noise parameter or correlation time.
  Status initialise(const FilterConfig& cfg, const NavState& s0, const Eigen::Vector3d& gyro_drift0_b,
                    const Eigen::Vector3d& accel_bias0_b);
  // Same, with an explicit initial covariance.
  Status initialise(const FilterConfig& cfg, const NavState& s0, const Eigen::Vector3d& gyro_drift0_b,
                    const Eigen::Vector3d& accel_bias0_b, const Matrix& P0);

  // One IMU sample of raw (uncompensated) increments in the body frame.
  Status predict(const ImuIncrement& imu);

  // One GPS fix at its time of validity fix.t, at or before the current filter time (the caller
  // feeds the IMU samples up to the fix's arrival first). A fix valid at the current epoch (within
  // kFixTimeTolerance) is compared with the current solution. An older one, as a receiver's
  // latency makes it, is compared with the solution at fix.t from the state history
  // (state_history.hpp) and its measurement matrix referred to now (gps_update.cpp); older than
  // the history: kFixTooOld; later than now: kFixInFuture. Rejected fixes change nothing but the
  // record of the last rejected fix, unless every fix has been rejected for cfg.gps_reset_after
  // (Status::kResetToFix, see resetToFix); accepted ones are fed back. The reported sigmas are
  // floored at cfg.gps_min_pos_sigma and cfg.gps_min_vel_sigma before R is formed.
  GpsUpdateReport updateGps(const GpsFix& fix);

  // Brings P up to the current time (needed only with covariance_decimation > 1).
  void flushCovariance();

  // P at the current time without changing the filter: the propagation pending since the last
  // flush applied to a copy. For output, so that what is logged never changes what is computed.
  // In the standard error coordinates of error_state.hpp whatever the filter's own (an invariant
  // filter's P mapped through invariant_error.hpp's standardFromInvariant at the current state).
  Matrix currentCovariance() const;
  // P as of the last propagation, in the standard coordinates (the same map).
  Matrix standardCovariance() const;

  bool initialised() const { return initialised_; }
  const NavState& state() const { return mech_.state(); }
  // P as of the last propagation (see currentCovariance), in the filter's own error coordinates:
  // the standard ones, or for ErrorModel::kInvariant the invariant navigation error.
  const Matrix& covariance() const { return P_; }
  bool invariant() const { return cfg_.model == ErrorModel::kInvariant; }
  const Eigen::Vector3d& gyroDrift() const { return gyro_drift_b_; }  // estimate [rad/s]
  const Eigen::Vector3d& accelBias() const { return accel_bias_b_; }  // estimate [m/s^2]
  // Estimates of the optional blocks (zero in layouts without them): the GPS position error
  // E, N, U [m] and the scale factors per body axis [-].
  const Eigen::Vector3d& gpsError() const { return gps_error_enu_; }
  const Eigen::Vector3d& gyroScale() const { return gyro_scale_b_; }
  const Eigen::Vector3d& accelScale() const { return accel_scale_b_; }
  // Gyro g-sensitivity estimate, body axes [rad/s per m/s^2] (zero in layouts without it).
  const Eigen::Matrix3d& gyroGSensitivity() const { return gyro_g_sens_b_; }
  // The 48-state layout's misalignments (zero diagonal) and the gyro's in-run drift estimate.
  const Eigen::Matrix3d& gyroMisalignment() const { return gyro_misalign_b_; }
  const Eigen::Matrix3d& accelMisalignment() const { return accel_misalign_b_; }
  const Eigen::Vector3d& gyroWander() const { return gyro_wander_b_; }
  // Wheel-odometer scale factor estimate k [-] (zero in layouts without it; odometer.hpp).
  double odometerScale() const { return odo_scale_; }
  // The car's random lateral and vertical velocity estimate, vehicle x and z [m/s], before its fade
  // at walking speed (the NHC applies the fade: nhc.hpp); zero in layouts without it.
  const Eigen::Vector2d& slipVelocity() const { return slip_v_; }
  // Its rate of change [m/s^2] in the 19-state layout (second-order slip; zero elsewhere).
  const Eigen::Vector2d& slipAcceleration() const { return slip_a_; }
  const FilterConfig& config() const { return cfg_; }
  // Compensated angular rate of the last sample [rad/s], for the lever-arm velocity.
  const Eigen::Vector3d& lastOmegaIbB() const { return omega_ib_b_; }
  // The nominal solution of the last History::kCapacity IMU epochs, newest first.
  const History& history() const { return history_; }
  // What the covariance guard has repaired since initialise (covariance_health.hpp).
  const CovarianceHealth& covarianceHealth() const { return guard_.health(); }

  // Replaces P as given, without any check: the guard sees it at the next propagation or update.
  // For tests of the guard (and nothing else: a filter never needs it).
  void setCovarianceUnchecked(const Matrix& P) { P_ = P; }

  // Applies an estimated error dx in the filter's own coordinates (error_state.hpp; the invariant
  // error for ErrorModel::kInvariant) to the nominal state and the sensor estimates, and carries it
  // into the state history: a sample tau earlier gets the position correction minus the velocity
  // correction's displacement over tau, the same velocity and attitude corrections (an invariant
  // filter's through their standard equivalent). The invariant filter also resets P on the group
  // (invariantResetJacobian). Public so that other aiding sources and tests share one feedback.
  void feedback(const Vector& dx);

  // Sets the heading (clockwise from north [rad]) with variance heading_var [rad^2]: the attitude
  // and its history turn about l's up axis, position and velocity stay (they come from the fixes).
  // A heading that was far off has corrupted what the filter learnt through it, so the sensor
  // estimates restart from their initial values with P0's variances and no correlations, the tilt
  // variances are raised to at least P0's, and the heading's correlations are zeroed. The yaw
  // bank's handover (FilterConfig::yaw_bank); public for other heading sources and tests.
  void resetHeading(double heading, double heading_var);

  // The heading-hypothesis bank (yaw_bank.hpp; off unless FilterConfig::yaw_bank.models > 0) and
  // what its handover did: the filter's heading minus the bank's when it resolved [rad] (NaN
  // before), and whether that reset the filter's heading.
  const YawBank& yawBank() const { return yaw_bank_; }
  double yawBankDisagreement() const { return yaw_bank_disagreement_; }
  bool yawBankReset() const { return yaw_bank_reset_; }

  // P <- (I - K H) P (I - K H)^T + K R K^T for an M-row measurement, then symmetrised.
  template <int M>
  void josephUpdate(const Eigen::Matrix<double, N, M>& K, const Eigen::Matrix<double, M, N>& H,
                    const Eigen::Matrix<double, M, M>& R);
  // The same for a measurement whose noise v is correlated with the prior error, C = E[dx v^T]
  // (nu = H dx + v): the Joseph form's two more terms - (I - K H) C K^T - K C^T (I - K H)^T
  // (zupt.hpp: the ZARU's window mean carries the rate noise that drove the attitude error).
  template <int M>
  void josephUpdate(const Eigen::Matrix<double, N, M>& K, const Eigen::Matrix<double, M, N>& H,
                    const Eigen::Matrix<double, M, M>& R, const Eigen::Matrix<double, N, M>& C);

 private:
  void propagatePending(Matrix& P) const;
  // The update of updateGps() without the yaw bank.
  GpsUpdateReport updateGpsFilter(const GpsFix& fix);
  // The yaw bank's update with a fix, referred to now through the solution's velocity change since
  // fix.t, and its handover once it resolves.
  void updateYawBank(const GpsFix& fix);
  // The state and history part of feedback(), without the covariance reset.
  void correct(const Vector& dx);
  // P <- T P T^T with T = blockdiag(J, I): a change of the navigation block's coordinates.
  static void mapNavigationBlock(const Eigen::Matrix<double, 9, 9>& J, Matrix& P);
  // An invariant filter's P (its own coordinates, at the current state) in the standard error
  // state's; a standard filter's is left as it is.
  void toStandard(Matrix& P) const;
  // H of a fix valid lag seconds ago, referred to the current error state: dx(t_fix) =
  // Phi(t_fix -> now)^-1 dx(now), with Phi^-1 = exp(-F lag) to second order, F at the current
  // state with the mean inputs since t_fix. The process noise over the lag is neglected (its
  // correlation with the current error; 0.2 s of MPU-6050 noise is millimetres).
  void referToNow(double t_fix, double lag, Eigen::Matrix<double, 6, N>& H) const;
  void pushHistory(const Eigen::Vector3d& f_ib_b);
  // The reset after a run of rejected fixes (PX4 ekf2-style): reset what the fix observes, inflate
  // what it does not, so that the next fixes pass the gate.
  //   - Position is set to the fix, its covariance to the fix's R.
  //   - Velocity: with a velocity fix, set to it, covariance R. Position-only, with the previous
  //     rejected fix of this run (time t1, innovation nu1, position variance R1; this fix t2, nu2,
  //     R2; nu = predicted - measured, in metres per axis): the INS velocity error is the change of
  //     the position innovation, dv = (nu2 - nu1) / dt, dt = t2 - t1, i.e. the fixes' position
  //     change with the INS's own displacement between them in place of the unknown acceleration.
  //     It estimates the mean error over [t1, t2]; the end point differs from it by the error's
  //     drift over dt/2. Variance per axis: (R1 + R2) / dt^2 (the two fixes' noise) +
  //     (dt/2)^2 (|f_l|^2 max(sigma_att^2) + max(sigma_ba^2)) (the velocity error's drift rate
  //     -f_l x eps + R_lb b_a, exact at the end point for a constant rate, with the attitude and
  //     accelerometer-bias sigmas after their inflation below) + VRW^2 dt / 3 (the random walk's
  //     end point against its mean); its covariance with the new position is R2 / dt (the fix
  //     enters both). Without a previous rejected fix (or dt <= 0) the velocity is kept and its
  //     variance raised to at least max(P0, (|nu2| / gps_reset_after)^2) per axis: the error that
  //     would build |nu2| over one reset timeout.
  //   - Every cross-covariance with position and velocity is zeroed: they now come from the fix.
  //   - Attitude and sensor-error variances (the states a run of rejected fixes says nothing about,
  //     and that may be why the filter lost lock) are raised to at least their initial values
  //     (P0's diagonal), their correlations among themselves kept: adding a non-negative diagonal
  //     keeps P positive definite.
  //   - P goes through the guard, and the record of the run of rejected fixes is cleared.
  void resetToFix(const GpsMeasurementModel& m, const GpsFix& fix, double t);
  // Records a rejected fix for the velocity of a later position-only reset.
  void rememberRejected(const GpsMeasurementModel& m, double t);

  FilterConfig cfg_;
  Strapdown mech_;
  Matrix P_ = Matrix::Identity();
  Eigen::Vector3d gyro_drift_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_ib_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gps_error_enu_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_scale_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_scale_b_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyro_g_sens_b_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d gyro_misalign_b_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d accel_misalign_b_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d gyro_wander_b_ = Eigen::Vector3d::Zero();
  double odo_scale_ = 0.0;
  Eigen::Vector2d slip_v_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d slip_a_ = Eigen::Vector2d::Zero();
  // exp(-dt / tau) of each Gauss-Markov estimate for the last sample interval dt (predict():
  // the estimates follow their conditional mean), recomputed only when dt changes.
  struct MeanDecay {
    double dt = -1.0;
    // 1 (no decay) until the first sample sets them; also keeps -Wmaybe-uninitialized quiet.
    Eigen::Vector3d gyro_drift = Eigen::Vector3d::Ones(), accel_bias = Eigen::Vector3d::Ones(),
                    gyro_scale = Eigen::Vector3d::Ones(), accel_scale = Eigen::Vector3d::Ones(),
                    gps_error = Eigen::Vector3d::Ones(), gyro_wander = Eigen::Vector3d::Ones();
    double gyro_g_sens = 1.0, odo_scale = 1.0, slip_lateral = 1.0, slip_vertical = 1.0;
  };
  MeanDecay decay_;
  // Covariance propagation pending since the last flush: time, and the compensated increments
  // in l (specific force) and b (rate and specific force, for the scale-factor blocks).
  double pending_dt_ = 0.0;
  Eigen::Vector3d pending_dvel_l_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d pending_dtheta_b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d pending_dvel_b_ = Eigen::Vector3d::Zero();
  int pending_samples_ = 0;
  // The Gauss-Markov coefficients of the last propagation interval (error_model.hpp); mutable
  // because currentCovariance() propagates a copy with the same interval.
  mutable GaussMarkovCache gm_cache_;
  CovarianceGuard<N> guard_;
  History history_;
  // Filter time of the first fix of the current run of rejected fixes [s]; NaN after an accepted one.
  double rejected_since_ = std::numeric_limits<double>::quiet_NaN();
  // The previous rejected fix of the current run (fixed size): its time (NaN: none), position
  // innovation (predicted - measured, the fix's position is the prediction minus it) and its
  // position variances, filter units.
  double prev_rejected_t_ = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d prev_rejected_innovation_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_rejected_var_ = Eigen::Vector3d::Zero();
  Vector p0_diag_ = Vector::Zero();  // the initial covariance's diagonal, the reset's inflation floor
  Eigen::Vector3d gyro_drift0_b_ = Eigen::Vector3d::Zero();  // the estimates initialise() was given
  Eigen::Vector3d accel_bias0_b_ = Eigen::Vector3d::Zero();
  YawBank yaw_bank_;
  double yaw_bank_disagreement_ = std::numeric_limits<double>::quiet_NaN();
  bool yaw_bank_reset_ = false;
  bool initialised_ = false;
};

using Ekf15 = Ekf<state::kFull>;
using Ekf9 = Ekf<state::kNav>;
using Ekf18 = Ekf<state::kGps>;
using Ekf21 = Ekf<state::kScale>;
using Ekf24 = Ekf<state::kAll>;
using Ekf27 = Ekf<state::kGpsGSens>;
using Ekf33 = Ekf<state::kEvery>;
using Ekf48 = Ekf<state::kComplete>;
using Ekf16 = Ekf<state::kOdo>;
using Ekf17 = Ekf<state::kSlip>;
using Ekf19 = Ekf<state::kSlip2>;

extern template class Ekf<state::kFull>;
extern template class Ekf<state::kNav>;
extern template class Ekf<state::kGps>;
extern template class Ekf<state::kScale>;
extern template class Ekf<state::kAll>;
extern template class Ekf<state::kGpsGSens>;
extern template class Ekf<state::kEvery>;
extern template class Ekf<state::kComplete>;
extern template class Ekf<state::kOdo>;
extern template class Ekf<state::kSlip>;
extern template class Ekf<state::kSlip2>;

// P0 (N x N) from the configured 1-sigma values at the position of s0.
template <int N>
Eigen::Matrix<double, N, N> initialCovariance(const FilterConfig& cfg, const NavState& s0);

}  // namespace nav
