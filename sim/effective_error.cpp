#include "sim/effective_error.hpp"

#include <algorithm>
#include <cmath>

namespace sim {

namespace {

// A random constant is the tau -> infinity limit of a Gauss-Markov process; the flight code needs a
// finite tau. Over any drive this one's decay (dt / tau) and driving noise (2 sigma^2 / tau) are
// below double precision beside the other terms.
constexpr double kRandomConstantTau = 1e12;  // [s]

}  // namespace

EffectiveSensorError effectiveSensorError(const ImuTrialConstants& t, const Eigen::Matrix3d& R_bs,
                                          const Eigen::Vector3d& gyro_bias_s, const Eigen::Vector3d& accel_bias_s,
                                          const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b) {
  const Eigen::Matrix3d R_sb = R_bs.transpose();
  const Eigen::Vector3d w_s = R_sb * omega_ib_b, f_s = R_sb * f_ib_b;
  EffectiveSensorError e;
  e.gyro_b = R_bs * ((t.gyro_scale + t.gyro_misalign) * w_s + t.gyro_g_sensitivity * f_s + gyro_bias_s);
  e.accel_b = R_bs * ((t.accel_scale + t.accel_misalign) * f_s + accel_bias_s);
  return e;
}

DriveMotion DriveMotion::atRest(double g) {
  DriveMotion m;
  m.f_ib_b_sq(2, 2) = g * g;
  return m;
}

DriveMotion driveMotion(const Trajectory& truth) {
  DriveMotion m;
  if (truth.size() < 2) return m;
  const double inv_dt = 1.0 / truth.dt();
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const Eigen::Vector3d w = truth[k].imu.dtheta_b * inv_dt, f = truth[k].imu.dvel_b * inv_dt;
    m.omega_ib_b_sq += w * w.transpose();
    m.f_ib_b_sq += f * f.transpose();
  }
  const double n = static_cast<double>(truth.size() - 1);
  m.omega_ib_b_sq /= n;
  m.f_ib_b_sq /= n;
  return m;
}

MatchedBiasModels matchedBiasModel(const ImuErrors& e, const Eigen::Matrix3d& R_bs, const DriveMotion& motion) {
  const Eigen::Matrix3d R_sb = R_bs.transpose();
  // Mean squares of the rate and specific force along each sensor axis.
  const Eigen::Vector3d w2 = (R_sb * motion.omega_ib_b_sq * R_bs).diagonal();
  const Eigen::Vector3d f2 = (R_sb * motion.f_ib_b_sq * R_bs).diagonal();
  const double f2_total = f2.sum();

  // Variance and driving PSD per sensor axis, then rotated into body axes.
  Eigen::Vector3d var_g, var_a, q_g, q_a;
  for (int i = 0; i < 3; ++i) {
    const double w2_others = w2.sum() - w2(i), f2_others = f2_total - f2(i);
    var_g(i) = e.gyro_turn_on(i) * e.gyro_turn_on(i) + e.gyro_gm_sigma(i) * e.gyro_gm_sigma(i) +
               e.gyro_g_sensitivity * e.gyro_g_sensitivity * f2_total +
               e.gyro_scale_sigma(i) * e.gyro_scale_sigma(i) * w2(i) + e.gyro_misalign_sigma * e.gyro_misalign_sigma * w2_others;
    var_a(i) = e.accel_turn_on(i) * e.accel_turn_on(i) + e.accel_gm_sigma(i) * e.accel_gm_sigma(i) +
               e.accel_scale_sigma(i) * e.accel_scale_sigma(i) * f2(i) +
               e.accel_misalign_sigma * e.accel_misalign_sigma * f2_others;
    q_g(i) = (e.gyro_gm_sigma(i) > 0.0 ? 2.0 * e.gyro_gm_sigma(i) * e.gyro_gm_sigma(i) / e.gyro_gm_tau(i) : 0.0) +
             e.gyro_rrw(i) * e.gyro_rrw(i);
    q_a(i) = (e.accel_gm_sigma(i) > 0.0 ? 2.0 * e.accel_gm_sigma(i) * e.accel_gm_sigma(i) / e.accel_gm_tau(i) : 0.0) +
             e.accel_rrw(i) * e.accel_rrw(i);
  }
  const Eigen::Matrix3d R2 = R_bs.cwiseAbs2();  // an axis' variance spreads over the body axes it projects on
  const auto model = [&](const Eigen::Vector3d& var_s, const Eigen::Vector3d& q_s) {
    BiasModel b;
    const Eigen::Vector3d var_b = R2 * var_s, q_b = R2 * q_s;
    for (int i = 0; i < 3; ++i) {
      b.sigma(i) = std::sqrt(var_b(i));
      b.tau(i) = q_b(i) > 0.0 ? std::min(2.0 * var_b(i) / q_b(i), kRandomConstantTau) : kRandomConstantTau;
    }
    return b;
  };
  return {model(var_g, q_g), model(var_a, q_a)};
}

}  // namespace sim
