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
// g-sensitivity states can only carry those errors in its bias states, as a first-order
// Gauss-Markov process per axis. Its parameters follow from the truth's error budget:
//   sigma^2 = turn_on^2 + gm_sigma^2 + sigma_G^2 <|f|^2> + S^2 <w_i^2> + sigma_M^2 sum_{j != i} <w_j^2>
//             (gyro, axis i of s; the accelerometer has no G term and uses f for w),
//   q       = 2 gm_sigma^2 / gm_tau + K^2            (the truth's in-run driving noise PSD),
//   tau     = 2 sigma^2 / q                          (infinite, a random constant, when q = 0),
// where <.> is the mean square over the drive of the truth's rate and specific force in s axes
// (DriveMotion). So the filter's initial and steady-state sigma cover every term the bias states
// absorb, and its process noise is exactly the wander the truth has: it neither invents a decay the
// constant parts do not have nor hides the in-run drift. For a truth of Gauss-Markov biases alone
// it is the truth's own model (sigma = gm_sigma, tau = gm_tau). What it cannot describe: the
// motion-dependent parts change with every turn and every change of attitude against gravity,
// faster than any tau that also fits the constant parts; a filter needs scale-factor or
// misalignment states for that. The variances are rotated into body axes with the mounting R_bs.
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

// Second moments of the truth's motion over a drive, body axes: E[w w'] and E[f f'] over the samples.
struct DriveMotion {
  Eigen::Matrix3d omega_ib_b_sq = Eigen::Matrix3d::Zero();  // [rad^2/s^2]
  Eigen::Matrix3d f_ib_b_sq = Eigen::Matrix3d::Zero();      // [m^2/s^4]
  // A vehicle at rest on a level surface: f = g up, no rotation (the Earth rate is negligible here).
  static DriveMotion atRest(double g = 9.80665);
};

// The interval-average rate and specific force of every sample after the first (sample 0 has no
// interval), averaged as outer products.
DriveMotion driveMotion(const Trajectory& truth);

struct BiasModel {
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();  // steady-state and initial 1-sigma, body axes
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();    // correlation time [s]; +inf: a random constant
};

struct MatchedBiasModels {
  BiasModel gyro;   // [rad/s]
  BiasModel accel;  // [m/s^2]
};

// The filter noise rule above for the IMU errors `e` mounted with `mounting_R_bs` on a drive with
// `motion`.
MatchedBiasModels matchedBiasModel(const ImuErrors& e, const Eigen::Matrix3d& mounting_R_bs, const DriveMotion& motion);

}  // namespace sim
