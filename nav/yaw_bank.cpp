#include "nav/yaw_bank.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Cholesky>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"

namespace nav {

namespace {

// The time over which a constant acceleration (heading-rate) error builds a velocity (heading)
// error before the next fix: the receiver's 1 s interval (yaw_bank.hpp).
constexpr double kFixIntervalS = 1.0;

// Rz(-beta) applied to a horizontal E, N vector: the hypothesis' rotation about up.
Eigen::Vector2d rotateHeading(double beta, const Eigen::Vector2d& u) {
  const double c = std::cos(beta), s = std::sin(beta);
  return {c * u(0) + s * u(1), -s * u(0) + c * u(1)};
}

}  // namespace

void YawBank::start(const FilterConfig& c, const NavState& s0, const Eigen::Matrix2d& P_vel_en, double tilt_var) {
  state_ = State::kOff;
  const YawBankConfig& b = c.yaw_bank;
  if (b.models < 2 || b.models > kMaxModels || !(b.converged_sigma > 0.0) || !(b.max_duration > 0.0) ||
      !P_vel_en.allFinite() || !std::isfinite(tilt_var))
    return;
  models_ = b.models;
  min_fixes_ = std::max(1, b.min_fixes);
  converged_var_ = b.converged_sigma * b.converged_sigma;
  max_duration_ = b.max_duration;
  shared_.reset(s0);
  lever_arm_b_ = c.lever_arm_b;
  omega_ib_b_.setZero();
  const ImuNoiseModel& m = c.imu;
  tilt_var0_ = std::max(0.0, tilt_var);
  arw_h2_ = 0.5 * (m.gyro_arw(0) * m.gyro_arw(0) + m.gyro_arw(1) * m.gyro_arw(1));
  arw_z2_ = m.gyro_arw(2) * m.gyro_arw(2);
  q_vel_white_ = 0.5 * (m.accel_vrw(0) * m.accel_vrw(0) + m.accel_vrw(1) * m.accel_vrw(1));
  t0_ = s0.t;
  t_end_ = s0.t;
  fixes_ = 0;
  const double sector = 2.0 * std::numbers::pi / models_;
  for (int k = 0; k < models_; ++k) {
    x_[k] = Vec3(s0.v_l(0), s0.v_l(1), wrapPi(k * sector));
    P_[k].setZero();
    P_[k].topLeftCorner<2, 2>() = 0.5 * (P_vel_en + P_vel_en.transpose());
    P_[k](2, 2) = 0.25 * sector * sector;
    log_w_[k] = -std::log(static_cast<double>(models_));
  }
  state_ = State::kRunning;
}

void YawBank::predict(const ImuIncrement& c, const Eigen::Vector3d& gyro_bias_var_b, const Eigen::Vector3d& accel_bias_var_b) {
  if (state_ != State::kRunning || !(c.dt > 0.0)) return;
  omega_ib_b_ = c.dtheta_b / c.dt;
  shared_.update(c);
  const double t = shared_.state().t - t0_;
  if (t > max_duration_) {
    state_ = State::kTimedOut;
    t_end_ = shared_.state().t;
    return;
  }
  const Eigen::Vector2d u = (shared_.lastSpecificForceL() * c.dt).head<2>();
  const double g = earth::normalGravity(shared_.state().lat, shared_.state().h).g;
  const double bg_h2 = 0.5 * (gyro_bias_var_b(0) + gyro_bias_var_b(1));
  const double ba_h2 = 0.5 * (accel_bias_var_b(0) + accel_bias_var_b(1));
  const double tilt_var = tilt_var0_ + arw_h2_ * t + bg_h2 * t * t;
  const double q_vel = (q_vel_white_ + (g * g * tilt_var + ba_h2) * kFixIntervalS) * c.dt;
  const double q_beta = (arw_z2_ + gyro_bias_var_b(2) * kFixIntervalS) * c.dt;
  for (int k = 0; k < models_; ++k) {
    const Eigen::Vector2d uk = rotateHeading(x_[k](2), u);
    x_[k].head<2>() += uk;
    Mat3 F = Mat3::Identity();
    F(0, 2) = uk(1);
    F(1, 2) = -uk(0);
    Mat3 P = F * P_[k] * F.transpose();
    P(0, 0) += q_vel;
    P(1, 1) += q_vel;
    P(2, 2) += q_beta;
    P_[k] = 0.5 * (P + P.transpose());
  }
}

bool YawBank::update(const Eigen::Vector2d& v_en, const Eigen::Matrix2d& R, const NavState& filter_now) {
  if (state_ != State::kRunning || !v_en.allFinite() || !R.allFinite()) return false;
  // The lever arm's velocity in the shared attitude, rotated per hypothesis below.
  const Eigen::Matrix3d R_lb = shared_.state().q_lb.toRotationMatrix();
  const Eigen::Vector2d lever = (R_lb * omega_ib_b_.cross(lever_arm_b_)).head<2>();
  std::array<double, kMaxModels> log_l{};
  int used = 0;
  for (int k = 0; k < models_; ++k) {
    const Eigen::Vector2d lk = rotateHeading(x_[k](2), lever);
    const Eigen::Vector2d nu = x_[k].head<2>() + lk - v_en;  // predicted - measured
    Eigen::Matrix<double, 2, 3> H = Eigen::Matrix<double, 2, 3>::Zero();
    H(0, 0) = 1.0;
    H(1, 1) = 1.0;
    H(0, 2) = lk(1);
    H(1, 2) = -lk(0);
    const Eigen::Matrix<double, 3, 2> PHt = P_[k] * H.transpose();
    const Eigen::Matrix2d S = H * PHt + R;
    const Eigen::LLT<Eigen::Matrix2d> llt(S);
    if (llt.info() != Eigen::Success) {
      log_l[k] = -std::numeric_limits<double>::infinity();
      continue;
    }
    const Eigen::Matrix<double, 3, 2> K = llt.solve(PHt.transpose()).transpose();
    x_[k] -= K * nu;
    x_[k](2) = wrapPi(x_[k](2));
    const Mat3 IKH = Mat3::Identity() - K * H;
    const Mat3 P = IKH * P_[k] * IKH.transpose() + K * R * K.transpose();
    P_[k] = 0.5 * (P + P.transpose());
    const Eigen::Matrix2d L = llt.matrixL();
    // log N(nu; 0, S) without the 2 pi, which every hypothesis shares.
    log_l[k] = -0.5 * nu.dot(llt.solve(nu)) - std::log(L(0, 0) * L(1, 1));
    ++used;
  }
  if (used == 0) return false;
  // Weights: w_k <- w_k l_k, normalised through the largest term (log-sum-exp).
  double top = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < models_; ++k) {
    log_w_[k] += log_l[k];
    top = std::max(top, log_w_[k]);
  }
  double sum = 0.0;
  for (int k = 0; k < models_; ++k) sum += std::exp(log_w_[k] - top);
  const double norm = top + std::log(sum);
  for (int k = 0; k < models_; ++k) log_w_[k] -= norm;
  ++fixes_;
  // Only the attitude is the bank's own: position and velocity follow the filter.
  NavState s = filter_now;
  s.q_lb = shared_.state().q_lb;
  s.t = shared_.state().t;
  shared_.correct(s);
  if (fixes_ >= min_fixes_ && headingVariance() < converged_var_) {
    state_ = State::kResolved;
    t_end_ = shared_.state().t;
    return true;
  }
  return false;
}

double YawBank::sharedHeading() const {
  return eulerFromRotationLb(shared_.state().q_lb.toRotationMatrix()).azimuth;
}

double YawBank::modelHeading(int k) const { return wrapTwoPi(sharedHeading() + x_[k](2)); }

double YawBank::weight(int k) const { return std::exp(log_w_[k]); }

double YawBank::heading() const {
  double s = 0.0, c = 0.0;
  for (int k = 0; k < models_; ++k) {
    const double w = weight(k), psi = modelHeading(k);
    s += w * std::sin(psi);
    c += w * std::cos(psi);
  }
  return wrapTwoPi(std::atan2(s, c));
}

double YawBank::headingVariance() const {
  const double mean = heading();
  double var = 0.0;
  for (int k = 0; k < models_; ++k) {
    const double d = wrapPi(modelHeading(k) - mean);
    var += weight(k) * (P_[k](2, 2) + d * d);
  }
  return var;
}

}  // namespace nav
