// The sensor error the filter's sensor-error states stand for, and the filter noise that follows
// from the IMU's error budget by one documented rule.
//
// Truth of the states. nav/error_state.hpp defines the gyro-drift and accelerometer-bias states
// (body axes) as the error left in the compensated measurement. With the sensor model of
// sim/imu_model.hpp, in the IMU's own axes s,
//   w_meas_s = (I + S_g + M_g) w_s + G f_s + b_g + n_g,    f_meas_s = (I + S_a + M_a) f_s + b_a + n_a,
// that error is, at an epoch with true body rate w_b and specific force f_b,
//   dw_b = R_bs [ (S_g + M_g) R_sb w_b + G R_sb f_b + b_g ],    df_b = R_bs [ (S_a + M_a) R_sb f_b + b_a ],
// with b the whole bias (turn-on constant + Gauss-Markov drift + random walk). Left out: the white
// noise n and the quantisation error, zero-mean and white, which the filter carries as its angle and
// velocity random walk, not in a state; and saturation, which is not an additive error. So with
// scale factor, misalignment or g-sensitivity the bias states' truth moves with the motion: the
// g-sensitivity alone adds G g (0.1 deg/s for the MPU-6050) while the vehicle stands still.
//
// Filter noise rule (matchedBiasModel). A filter without scale-factor, misalignment or
// g-sensitivity states can only carry those errors in its bias states and its white noise. The
// motion-dependent error e(t) = S w(t) (and M w, G f) splits into its mean over the drive, a
// constant, and its fluctuation, of variance var(e) and correlated over the motion's correlation
// time tau_m (DriveMotion). Per axis i of s:
//   sigma^2 = turn_on^2 + gm_sigma^2 + sigma_G^2 |<f>|^2 + S^2 <w_i>^2 + sigma_M^2 sum_{j != i} <w_j>^2
//             (gyro; the accelerometer has no G term and uses f for w),
//   q       = 2 gm_sigma^2 / gm_tau + K^2            (the truth's in-run driving noise PSD),
//   tau     = 2 sigma^2 / q                          (a random constant, 1e12 s, when q = 0),
//   extra white PSD = 2 tau_m (sigma_G^2 sum_j var(f_j) + S^2 var(w_i) + sigma_M^2 sum_{j != i} var(w_j)),
// the low-frequency PSD of a first-order process of that variance and correlation time, added
// to the angle (velocity) random walk squared. So the filter's initial and steady-state sigma
// cover the constant terms the bias states absorb, its bias Q is exactly the wander the truth
// has, and the error that moves with the motion is noise of the size and time scale the motion
// gives it. For a truth of Gauss-Markov biases alone it is the truth's own model (sigma =
// gm_sigma, tau = gm_tau, no extra noise). What no rule can give: the fluctuation is not white
// (a 90 deg turn leaves S x 90 deg of heading error, however it is modelled); scale-factor or
// misalignment states are the remedy. The variances are rotated into body axes with the mounting R_bs.
// The white noise the filter assumes is the sensor's density with its quantisation added as white
// noise of variance LSB^2 / 12 per sample (density LSB sqrt(dt / 12); sim::filterConfigOf).
//
// Units: SI (rad/s, m/s^2, s); frames b = body right-forward-up, s = IMU axes, R_bs maps s to b.
#pragma once

#include <Eigen/Core>

#include "sim/imu_model.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace sim {

struct EffectiveSensorError {
  Eigen::Vector3d gyro_b = Eigen::Vector3d::Zero();   // dw_b [rad/s]
  Eigen::Vector3d accel_b = Eigen::Vector3d::Zero();  // df_b [m/s^2]
};

// dw_b and df_b above, from the trial's constant terms (S, M, G; their turn-on biases are not used here), the mounting, the whole biases b_g, b_a (s axes) and the
// true body rate and specific force at the epoch.
EffectiveSensorError effectiveSensorError(const ImuTrialConstants& terms, const Eigen::Matrix3d& R_bs,
                                          const Eigen::Vector3d& gyro_bias_s, const Eigen::Vector3d& accel_bias_s,
                                          const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b);

// The motion a drive puts on the sensor errors that scale with it, body axes: the mean and the
// covariance of the rate and of the specific force, and the correlation time of each one's
// fluctuation (the lag where the variance-weighted autocorrelation of its three axes falls to
// 1/e, from 0.1 s block means, at most kMaxCorrelationTime).
struct DriveMotion {
  Eigen::Vector3d omega_ib_b_mean = Eigen::Vector3d::Zero();  // [rad/s]
  Eigen::Vector3d f_ib_b_mean = Eigen::Vector3d::Zero();      // [m/s^2]
  Eigen::Matrix3d omega_ib_b_cov = Eigen::Matrix3d::Zero();   // [rad^2/s^2]
  Eigen::Matrix3d f_ib_b_cov = Eigen::Matrix3d::Zero();       // [m^2/s^4]
  double rate_correlation_time = 0.0;                         // [s]
  double force_correlation_time = 0.0;                        // [s]
  static constexpr double kMaxCorrelationTime = 20.0;         // [s]
  // A vehicle at rest on a level surface: f = g up, no rotation (the Earth rate is negligible here).
  static DriveMotion atRest(double g = 9.80665);
};

// Streams samples (interval-average rate and specific force, body axes, over dt) into a
// DriveMotion; fixed memory (the autocorrelation sums of the 0.1 s block means up to the maximum lag).
class MotionStatistics {
 public:
  void add(const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b, double dt);
  DriveMotion result() const;

 private:
  static constexpr double kBlock = 0.1;  // [s]
  static constexpr int kLags = static_cast<int>(DriveMotion::kMaxCorrelationTime / kBlock) + 1;
  void closeBlock();
  double t_ = 0.0;
  Eigen::Matrix<double, 6, 1> sum_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix3d sum_ww_ = Eigen::Matrix3d::Zero(), sum_ff_ = Eigen::Matrix3d::Zero();
  // 0.1 s block means and their lagged products.
  Eigen::Matrix<double, 6, 1> block_ = Eigen::Matrix<double, 6, 1>::Zero();
  double block_dt_ = 0.0;
  std::int64_t blocks_ = 0;
  Eigen::Matrix<double, 6, kLags> ring_ = Eigen::Matrix<double, 6, kLags>::Zero();
  Eigen::Matrix<double, 6, kLags> lag_sum_ = Eigen::Matrix<double, 6, kLags>::Zero();  // sum x_k x_{k-L}
  Eigen::Matrix<double, 6, 1> block_sum_ = Eigen::Matrix<double, 6, 1>::Zero();
};

// The interval-average rate and specific force of every sample after the first (sample 0 has no
// interval).
DriveMotion driveMotion(const Trajectory& truth);

struct BiasModel {
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();  // steady-state and initial 1-sigma, body axes
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();    // correlation time [s]; +inf: a random constant
};

struct MatchedBiasModels {
  BiasModel gyro;   // [rad/s]
  BiasModel accel;  // [m/s^2]
  // The fluctuating part of the motion-dependent errors as equivalent white noise (PSD per body
  // axis, added to the angle and velocity random walk squared) [rad^2/s], [m^2/s^3].
  Eigen::Vector3d gyro_extra_psd = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_extra_psd = Eigen::Vector3d::Zero();
  BiasModel gyro_wander;  // the in-run drift's own state (gyro_wander_states), body axes [rad/s]
};

// The filter noise rule above for the IMU errors `e` mounted with `mounting_R_bs` on a drive with
// `motion`. scale_factor_states: the filter has scale-factor states (layouts 21, 24, 33), so the
// S terms leave both sums; g_sensitivity_states (27, 33): likewise the G terms. Misalignment
// stays: no layout carries it.
// misalignment_states (the 48-state layout): the misalignments leave the bias and the white noise
// as the scale factor does; gyro_wander_states: the gyro's in-run Gauss-Markov drift has a state
// of its own (gyro_wander, its sigma through the mounting and its tau), so the drift's sigma and
// Q keep only the turn-on constant and the rate random walk.
MatchedBiasModels matchedBiasModel(const ImuErrors& e, const Eigen::Matrix3d& mounting_R_bs, const DriveMotion& motion,
                                   bool scale_factor_states = false, bool g_sensitivity_states = false,
                                   bool misalignment_states = false, bool gyro_wander_states = false);

}  // namespace sim
