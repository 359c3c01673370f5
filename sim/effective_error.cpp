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
  m.f_ib_b_mean.z() = g;
  return m;
}

void MotionStatistics::add(const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b, double dt) {
  if (!(dt > 0.0)) return;
  Eigen::Matrix<double, 6, 1> x;
  x << omega_ib_b, f_ib_b;
  sum_ += x * dt;
  sum_ww_ += omega_ib_b * omega_ib_b.transpose() * dt;
  sum_ff_ += f_ib_b * f_ib_b.transpose() * dt;
  t_ += dt;
  block_ += x * dt;
  block_dt_ += dt;
  if (block_dt_ >= kBlock * (1.0 - 1e-9)) closeBlock();
}

void MotionStatistics::closeBlock() {
  const Eigen::Matrix<double, 6, 1> x = block_ / block_dt_;
  ring_.col(static_cast<int>(blocks_ % kLags)) = x;
  const std::int64_t lags = std::min<std::int64_t>(blocks_ + 1, kLags);
  for (std::int64_t L = 0; L < lags; ++L)
    lag_sum_.col(static_cast<int>(L)) += x.cwiseProduct(ring_.col(static_cast<int>((blocks_ - L) % kLags)));
  block_sum_ += x;
  ++blocks_;
  block_.setZero();
  block_dt_ = 0.0;
}

DriveMotion MotionStatistics::result() const {
  DriveMotion m;
  if (!(t_ > 0.0)) return m;
  m.omega_ib_b_mean = sum_.head<3>() / t_;
  m.f_ib_b_mean = sum_.tail<3>() / t_;
  m.omega_ib_b_cov = sum_ww_ / t_ - m.omega_ib_b_mean * m.omega_ib_b_mean.transpose();
  m.f_ib_b_cov = sum_ff_ / t_ - m.f_ib_b_mean * m.f_ib_b_mean.transpose();
  // Correlation time of each triad: the first lag where the summed autocovariance of its axes
  // falls below 1/e of the summed variance, interpolated between blocks.
  const auto correlationTime = [&](int first) {
    if (blocks_ < 2) return 0.0;
    const Eigen::Matrix<double, 6, 1> mu = block_sum_ / static_cast<double>(blocks_);
    const auto autocov = [&](std::int64_t L) {
      double c = 0.0;
      for (int i = first; i < first + 3; ++i)
        c += lag_sum_(i, static_cast<int>(L)) / static_cast<double>(blocks_ - L) - mu(i) * mu(i);
      return c;
    };
    const double c0 = autocov(0);
    // No fluctuation beyond rounding (a constant): no correlation time.
    if (!(c0 > 1e-12 * mu.segment<3>(first).squaredNorm() + 1e-300)) return 0.0;
    double prev = 1.0;
    const std::int64_t lags = std::min<std::int64_t>(blocks_ - 1, kLags - 1);
    for (std::int64_t L = 1; L <= lags; ++L) {
      const double rho = autocov(L) / c0;
      if (rho < std::exp(-1.0)) {
        const double frac = (prev - std::exp(-1.0)) / (prev - rho);
        return (static_cast<double>(L - 1) + frac) * kBlock;
      }
      prev = rho;
    }
    return DriveMotion::kMaxCorrelationTime;
  };
  m.rate_correlation_time = correlationTime(0);
  m.force_correlation_time = correlationTime(3);
  return m;
}

DriveMotion driveMotion(const Trajectory& truth) {
  MotionStatistics ms;
  const double dt = truth.dt(), inv_dt = 1.0 / dt;
  for (std::size_t k = 1; k < truth.size(); ++k) ms.add(truth[k].imu.dtheta_b * inv_dt, truth[k].imu.dvel_b * inv_dt, dt);
  return ms.result();
}

MatchedBiasModels matchedBiasModel(const ImuErrors& e, const Eigen::Matrix3d& R_bs, const DriveMotion& motion,
                                   bool scale_factor_states, bool g_sensitivity_states, bool misalignment_states,
                                   bool gyro_wander_states) {
  const Eigen::Matrix3d R_sb = R_bs.transpose();
  // The mean and the variance of the rate and specific force along each sensor axis.
  const Eigen::Vector3d w_mean2 = (R_sb * motion.omega_ib_b_mean).cwiseAbs2();
  const Eigen::Vector3d f_mean2 = (R_sb * motion.f_ib_b_mean).cwiseAbs2();
  const Eigen::Vector3d w_var = (R_sb * motion.omega_ib_b_cov * R_bs).diagonal().cwiseMax(0.0);
  const Eigen::Vector3d f_var = (R_sb * motion.f_ib_b_cov * R_bs).diagonal().cwiseMax(0.0);
  const double tau_w = motion.rate_correlation_time, tau_f = motion.force_correlation_time;

  // Variance, driving PSD and equivalent white noise per sensor axis, then rotated into body axes.
  Eigen::Vector3d var_g, var_a, q_g, q_a, white_g, white_a;
  const double G2 = g_sensitivity_states ? 0.0 : e.gyro_g_sensitivity * e.gyro_g_sensitivity;
  const double ms = misalignment_states ? 0.0 : 1.0;
  const double Mg2 = ms * e.gyro_misalign_sigma * e.gyro_misalign_sigma, Ma2 = ms * e.accel_misalign_sigma * e.accel_misalign_sigma;
  const double wg = gyro_wander_states ? 0.0 : 1.0;  // the in-run drift in the drift state
  for (int i = 0; i < 3; ++i) {
    // With scale-factor states the filter carries S itself: it leaves the bias and the white noise.
    const double sf = scale_factor_states ? 0.0 : 1.0;
    const double Sg2 = sf * e.gyro_scale_sigma(i) * e.gyro_scale_sigma(i);
    const double Sa2 = sf * e.accel_scale_sigma(i) * e.accel_scale_sigma(i);
    var_g(i) = e.gyro_turn_on(i) * e.gyro_turn_on(i) + wg * e.gyro_gm_sigma(i) * e.gyro_gm_sigma(i) + G2 * f_mean2.sum() +
               Sg2 * w_mean2(i) + Mg2 * (w_mean2.sum() - w_mean2(i));
    var_a(i) = e.accel_turn_on(i) * e.accel_turn_on(i) + e.accel_gm_sigma(i) * e.accel_gm_sigma(i) + Sa2 * f_mean2(i) +
               Ma2 * (f_mean2.sum() - f_mean2(i));
    white_g(i) = 2.0 * tau_f * G2 * f_var.sum() + 2.0 * tau_w * (Sg2 * w_var(i) + Mg2 * (w_var.sum() - w_var(i)));
    white_a(i) = 2.0 * tau_f * (Sa2 * f_var(i) + Ma2 * (f_var.sum() - f_var(i)));
    q_g(i) = (e.gyro_gm_sigma(i) > 0.0 ? wg * 2.0 * e.gyro_gm_sigma(i) * e.gyro_gm_sigma(i) / e.gyro_gm_tau(i) : 0.0) +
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
  MatchedBiasModels out{model(var_g, q_g), model(var_a, q_a), R2 * white_g, R2 * white_a, {}};
  if (gyro_wander_states) {
    // Its own Gauss-Markov process: the truth's sigma and tau through the mounting (a rotated
    // mounting averages the taus of the sensor axes it mixes; the profiles give them equal).
    const Eigen::Vector3d var_b = R2 * e.gyro_gm_sigma.cwiseAbs2(), tau_b = R2 * e.gyro_gm_tau;
    for (int i = 0; i < 3; ++i) {
      out.gyro_wander.sigma(i) = std::sqrt(var_b(i));
      out.gyro_wander.tau(i) = tau_b(i) > 0.0 ? tau_b(i) : kRandomConstantTau;
    }
  }
  return out;
}

}  // namespace sim
