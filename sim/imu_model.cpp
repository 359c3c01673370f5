#include "sim/imu_model.hpp"

#include "sim/effective_error.hpp"

#include <algorithm>
#include <cmath>
#include <source_location>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace sim {
namespace {

[[noreturn]] void fail(const std::string& msg, std::source_location loc = std::source_location::current()) {
  throw std::runtime_error(std::string(loc.file_name()) + ":" + std::to_string(loc.line()) + ": " + msg);
}

// f(x) = x - 2 (1 - e^-x) + (1 - e^-2x) / 2, the integral of (1 - e^-v)^2 over [0, x]. It is
// O(x^3) and the direct form cancels catastrophically at the x = dt / tau ~ 1e-4 of a 50 Hz IMU
// with a 100 s correlation time, so small x uses the series sum_{n>=3} (-1)^(n+1) (2^(n-1) - 2) x^n / n!.
double integralOneMinusExpSquared(double x) {
  if (x > 0.5) return x + 2.0 * std::expm1(-x) - 0.5 * std::expm1(-2.0 * x);
  double term = x * x / 2.0;  // x^n / n! for n = 2
  double pow2 = 2.0;          // 2^(n-1) for n = 2
  double sum = 0.0;
  for (int n = 3; n <= 30; ++n) {
    term *= x / n;
    pow2 *= 2.0;
    const double c = (n % 2 == 1 ? 1.0 : -1.0) * (pow2 - 2.0) * term;
    sum += c;
    if (std::abs(c) < 1e-18 * std::abs(sum)) break;
  }
  return sum;
}

void requireNonNegative(const Eigen::Vector3d& v, const std::string& field,
                        std::source_location loc = std::source_location::current()) {
  if (!(v.array() >= 0.0).all()) fail("imu.errors." + field + " must be >= 0 on every axis", loc);
}

}  // namespace

Eigen::Matrix3d mountingRotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

// Discretisation over one interval of length h, per axis, for the GM process b (sigma, tau,
// driving white-noise PSD q = 2 sigma^2 / tau), the random walk r (density K) and white noise of
// density N. With x = h / tau, phi = e^-x and everything conditional on the states at t_{k-1}:
//   GM end:      b_k = phi b_{k-1} + w_e,          Var w_e = sigma^2 (1 - phi^2)
//   GM average:  a_k = b_{k-1} (1 - phi) / x + w_a, Var w_a = 2 sigma^2 f(x) / x^2,
//                Cov(w_a, w_e) = sigma^2 (1 - phi)^2 / x
//   RW end:      r_k = r_{k-1} + u_e,  Var u_e = K^2 h
//   RW average:  r_{k-1} + u_a,        Var u_a = K^2 h / 3,  Cov(u_a, u_e) = K^2 h / 2
//   white:       n_k,                  Var n_k = N^2 / h
// (w_a = (1/h) int_0^h sqrt(q) tau (1 - e^{-(h-u)/tau}) dW(u) and w_e = int_0^h sqrt(q) e^{-(h-u)/tau} dW(u)).
// The GM and RW parts are independent, so the Cholesky factor of [w_e, u_e, w_a + u_a + n] is
//   [l_gm_end 0 0; 0 l_rw_end 0; l_avg_gm l_avg_rw l_avg_white].
void ImuSynthesizer::Channel::setup(double h, const Eigen::Vector3d& density, const Eigen::Vector3d& gm_sigma,
                                    const Eigen::Vector3d& gm_tau, const Eigen::Vector3d& rw_density, const char* what) {
  const std::string w(what);
  requireNonNegative(density, w == "gyro" ? "gyro_arw" : "accel_vrw");
  requireNonNegative(gm_sigma, w + "_gm_sigma");
  requireNonNegative(rw_density, w + "_rrw");
  for (int i = 0; i < 3; ++i) {
    const double N = density[i], K = rw_density[i], s = gm_sigma[i];
    double var_avg = N * N / h + K * K * h / 12.0;  // white + RW conditional on its end value
    if (s > 0.0) {
      const double tau = gm_tau[i];
      if (!(tau > 0.0)) fail("imu.errors." + w + "_gm_tau must be > 0 where " + w + "_gm_sigma is > 0");
      const double x = h / tau;
      const double one_minus_phi = -std::expm1(-x);
      const double one_minus_phi2 = -std::expm1(-2.0 * x);
      phi[i] = std::exp(-x);
      gm_mean[i] = one_minus_phi / x;
      l_gm_end[i] = s * std::sqrt(one_minus_phi2);
      const double cov = s * s * one_minus_phi * one_minus_phi / x;
      l_avg_gm[i] = cov / l_gm_end[i];
      const double var_wa = 2.0 * s * s * integralOneMinusExpSquared(x) / (x * x);
      var_avg += std::max(0.0, var_wa - l_avg_gm[i] * l_avg_gm[i]);
      has_gm = true;
    }
    if (K > 0.0) {
      l_rw_end[i] = K * std::sqrt(h);
      l_avg_rw[i] = 0.5 * K * std::sqrt(h);
      has_rw = true;
    }
    l_avg_white[i] = std::sqrt(var_avg);
  }
  // The GM process starts stationary: its first three draws are the initial state.
  if (has_gm) gm = gm_sigma.array() * gm_stream.normal3().array();
}

Eigen::Vector3d ImuSynthesizer::Channel::step() {
  Eigen::Array3d avg = turn_on + rw + l_avg_white * white.normal3().array();
  if (has_gm) {
    const Eigen::Array3d z = gm_stream.normal3().array();
    avg += gm_mean * gm + l_avg_gm * z;
    gm = phi * gm + l_gm_end * z;
  }
  if (has_rw) {
    const Eigen::Array3d z = rw_stream.normal3().array();
    avg += l_avg_rw * z;
    rw += l_rw_end * z;
  }
  return avg.matrix();
}

Eigen::Vector3d ImuSynthesizer::Channel::quantise(const Eigen::Vector3d& v) const {
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (lsb > 0.0) {
      // Clamping before rounding gives the same integer (q_max is one) and keeps |x| small for
      // the 1.5 * 2^52 trick, which rounds to nearest (ties to even) without a libm call.
      double x = v[i] / lsb;
      if (full_scale > 0.0) x = std::clamp(x, -q_max, q_max);
      constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52
      const double q = std::abs(x) < 0x1p51 ? (x + kRound) - kRound : x;
      out[i] = q * lsb;
    } else if (full_scale > 0.0) {
      out[i] = std::clamp(v[i], -full_scale, full_scale);
    } else {
      out[i] = v[i];
    }
  }
  return out;
}

ImuSynthesizer::ImuSynthesizer(const ImuConfig& config, const Trajectory& trajectory, std::uint64_t seed,
                               std::uint32_t trial)
    : trajectory_(&trajectory),
      dt_(trajectory.dt()),
      gyro_(seed, trial, NoiseSource::GyroWhite, NoiseSource::GyroGaussMarkov, NoiseSource::GyroRateRandomWalk),
      accel_(seed, trial, NoiseSource::AccelWhite, NoiseSource::AccelGaussMarkov, NoiseSource::AccelRandomWalk) {
  if (!(config.rate_hz > 0.0)) fail("imu.rate_hz must be > 0");
  if (!(dt_ > 0.0) || std::abs(config.rate_hz * dt_ - 1.0) > 1e-9)
    fail("imu.rate_hz = " + std::to_string(config.rate_hz) + " does not match the trajectory sample interval " +
         std::to_string(dt_) + " s");
  const ImuErrors& e = config.errors;
  for (const double v : {e.gyro_misalign_sigma, e.accel_misalign_sigma, e.gyro_g_sensitivity, e.gyro_full_scale,
                         e.accel_full_scale, e.gyro_lsb, e.accel_lsb})
    if (!(v >= 0.0)) fail("imu.errors: misalignment, g-sensitivity, full-scale and LSB entries must be >= 0");
  requireNonNegative(e.gyro_turn_on, "gyro_turn_on");
  requireNonNegative(e.accel_turn_on, "accel_turn_on");
  requireNonNegative(e.gyro_scale_sigma, "gyro_scale_sigma");
  requireNonNegative(e.accel_scale_sigma, "accel_scale_sigma");

  R_bs_ = mountingRotation(config.mounting_rpy);
  gyro_.setup(dt_, e.gyro_arw, e.gyro_gm_sigma, e.gyro_gm_tau, e.gyro_rrw, "gyro");
  accel_.setup(dt_, e.accel_vrw, e.accel_gm_sigma, e.accel_gm_tau, e.accel_rrw, "accel");

  // Per-trial constants, each from its own stream (a zero sigma still draws, harmlessly).
  ImuTrialConstants& c = constants_;
  RandomStream turn_on_g(seed, trial, NoiseSource::GyroTurnOnBias), turn_on_a(seed, trial, NoiseSource::AccelTurnOnBias);
  c.gyro_turn_on_s = e.gyro_turn_on.cwiseProduct(turn_on_g.normal3());
  c.accel_turn_on_s = e.accel_turn_on.cwiseProduct(turn_on_a.normal3());
  gyro_.turn_on = c.gyro_turn_on_s.array();
  accel_.turn_on = c.accel_turn_on_s.array();

  RandomStream sf_g(seed, trial, NoiseSource::GyroScaleFactor), sf_a(seed, trial, NoiseSource::AccelScaleFactor);
  c.gyro_scale = e.gyro_scale_sigma.cwiseProduct(sf_g.normal3()).asDiagonal();
  c.accel_scale = e.accel_scale_sigma.cwiseProduct(sf_a.normal3()).asDiagonal();

  RandomStream ma_g(seed, trial, NoiseSource::GyroMisalignment), ma_a(seed, trial, NoiseSource::AccelMisalignment);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j) {
        c.gyro_misalign(i, j) = e.gyro_misalign_sigma * ma_g.normal();
        c.accel_misalign(i, j) = e.accel_misalign_sigma * ma_a.normal();
      }

  RandomStream gs(seed, trial, NoiseSource::GyroGSensitivity);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c.gyro_g_sensitivity(i, j) = e.gyro_g_sensitivity * gs.normal();

  const Eigen::Matrix3d R_sb = R_bs_.transpose();
  A_g_ = (Eigen::Matrix3d::Identity() + c.gyro_scale + c.gyro_misalign) * R_sb;
  A_a_ = (Eigen::Matrix3d::Identity() + c.accel_scale + c.accel_misalign) * R_sb;
  G_b_ = c.gyro_g_sensitivity * R_sb;

  gyro_.lsb = e.gyro_lsb;
  gyro_.full_scale = e.gyro_full_scale;
  gyro_.q_max = e.gyro_lsb > 0.0 ? std::floor(e.gyro_full_scale / e.gyro_lsb) : 0.0;
  accel_.lsb = e.accel_lsb;
  accel_.full_scale = e.accel_full_scale;
  accel_.q_max = e.accel_lsb > 0.0 ? std::floor(e.accel_full_scale / e.accel_lsb) : 0.0;
}

nav::ImuIncrement ImuSynthesizer::next() {
  if (!hasNext()) fail("ImuSynthesizer::next: past the end of the trajectory (" + std::to_string(trajectory_->size()) +
                       " samples)");
  ++k_;
  const TruthSample& s = (*trajectory_)[k_];
  const double inv_dt = 1.0 / dt_;
  omega_ib_b_ = s.imu.dtheta_b * inv_dt;
  f_ib_b_ = s.imu.dvel_b * inv_dt;
  gyro_raw_ = A_g_ * omega_ib_b_ + G_b_ * f_ib_b_ + gyro_.step();
  accel_raw_ = A_a_ * f_ib_b_ + accel_.step();
  nav::ImuIncrement out;
  out.t = s.state.t;
  out.dt = dt_;
  out.dtheta_b = gyro_.quantise(gyro_raw_) * dt_;
  out.dvel_b = accel_.quantise(accel_raw_) * dt_;
  return out;
}

ImuErrorState ImuSynthesizer::errorState() const {
  ImuErrorState st;
  st.t = (*trajectory_)[k_].state.t;
  st.gyro_gm_s = gyro_.gm.matrix();
  st.accel_gm_s = accel_.gm.matrix();
  st.gyro_rw_s = gyro_.rw.matrix();
  st.accel_rw_s = accel_.rw.matrix();
  st.gyro_bias_s = constants_.gyro_turn_on_s + st.gyro_gm_s + st.gyro_rw_s;
  st.accel_bias_s = constants_.accel_turn_on_s + st.accel_gm_s + st.accel_rw_s;
  st.gyro_bias_b = R_bs_ * st.gyro_bias_s;
  st.accel_bias_b = R_bs_ * st.accel_bias_s;
  const EffectiveSensorError eff = effectiveSensorError(constants_, R_bs_, st.gyro_bias_s, st.accel_bias_s, omega_ib_b_, f_ib_b_);
  st.gyro_error_b = eff.gyro_b;
  st.accel_error_b = eff.accel_b;
  st.gyro_scale_b = (R_bs_ * constants_.gyro_scale * R_bs_.transpose()).diagonal();
  st.accel_scale_b = (R_bs_ * constants_.accel_scale * R_bs_.transpose()).diagonal();
  st.gyro_error_without_scale_b = eff.gyro_b - st.gyro_scale_b.cwiseProduct(omega_ib_b_);
  st.accel_error_without_scale_b = eff.accel_b - st.accel_scale_b.cwiseProduct(f_ib_b_);
  st.gyro_g_sensitivity_b = R_bs_ * constants_.gyro_g_sensitivity * R_bs_.transpose();
  st.gyro_error_without_g_b = eff.gyro_b - st.gyro_g_sensitivity_b * f_ib_b_;
  st.gyro_error_without_scale_g_b = st.gyro_error_without_scale_b - st.gyro_g_sensitivity_b * f_ib_b_;
  const auto offDiagonal = [](Eigen::Matrix3d m) {
    m.diagonal().setZero();
    return m;
  };
  st.gyro_misalign_b = offDiagonal(R_bs_ * (constants_.gyro_scale + constants_.gyro_misalign) * R_bs_.transpose());
  st.accel_misalign_b = offDiagonal(R_bs_ * (constants_.accel_scale + constants_.accel_misalign) * R_bs_.transpose());
  st.gyro_wander_b = R_bs_ * st.gyro_gm_s;
  // Written out rather than subtracted from the whole error, so that a part the truth lacks is an
  // exact zero (a drift state of zero sigma, urban_outages: no turn-on, no rate random walk): what is
  // left is the bias without its GM part (gyro) and the diagonal a rotated mounting gives M.
  const Eigen::Vector3d M_g_diag = (R_bs_ * constants_.gyro_misalign * R_bs_.transpose()).diagonal();
  const Eigen::Vector3d M_a_diag = (R_bs_ * constants_.accel_misalign * R_bs_.transpose()).diagonal();
  st.gyro_error_complete_b = R_bs_ * (constants_.gyro_turn_on_s + st.gyro_rw_s) + M_g_diag.cwiseProduct(omega_ib_b_);
  st.accel_error_complete_b = st.accel_bias_b + M_a_diag.cwiseProduct(f_ib_b_);
  return st;
}

}  // namespace sim
