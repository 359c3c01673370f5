#include "nav/mechanization.hpp"

#include <cmath>

#include "nav/attitude.hpp"

namespace nav {

namespace {
// Series coefficients as products: a division by a constant is a long-latency instruction on the
// mechanization's critical path, and the compiler may not replace it by the (inexact) reciprocal.
constexpr double kSixth = 1.0 / 6.0;
constexpr double kTwelfth = 1.0 / 12.0;
}  // namespace

NavDerivative navDerivative(const NavState& s, const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b) {
  const earth::LatTrig tr = earth::latTrig(s.lat);
  const earth::Radii r = earth::radii(tr);
  const Eigen::Vector3d w_ie = earth::omegaIeL(tr);
  const Eigen::Vector3d w_el = earth::omegaElL(tr, s.h, r, s.v_l);
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const Eigen::Vector3d g_l(0.0, 0.0, -earth::normalGravity(tr, s.h).g);
  NavDerivative d;
  d.r_dot = {s.v_l.y() / (r.M + s.h), s.v_l.x() / ((r.N + s.h) * tr.c), s.v_l.z()};
  d.v_dot_l = R_lb * f_ib_b - (2.0 * w_ie + w_el).cross(s.v_l) + g_l;
  d.omega_lb_b = omega_ib_b - R_lb.transpose() * (w_ie + w_el);
  return d;
}

void Strapdown::reset(const NavState& s) {
  state_ = s;
  state_.q_lb.normalize();
  prev_state_ = state_;
  have_prev_state_ = false;
  have_prev_imu_ = false;
  prev_dtheta_.setZero();
  prev_dvel_.setZero();
  f_l_.setZero();
}

void Strapdown::correct(const NavState& corrected) {
  prev_state_.lat += corrected.lat - state_.lat;
  prev_state_.lon += corrected.lon - state_.lon;
  prev_state_.h += corrected.h - state_.h;
  prev_state_.v_l += corrected.v_l - state_.v_l;
  state_ = corrected;
  state_.q_lb.normalize();
}

void Strapdown::update(const ImuIncrement& imu) {
  const double dt = imu.dt;
  const NavState old = state_;
  const Eigen::Vector3d& dth = imu.dtheta_b;
  const Eigen::Vector3d& dv = imu.dvel_b;

  // Mid-interval position and velocity, extrapolated from the last step (first step: current).
  // The latitudes used below (t_{k-1}, mid-interval, and the two mid-step estimates) lie within a
  // few 1e-7 rad of each other, so one libm sin/cos at t_{k-1} serves them all (latTrigNear).
  double dlat_mid = 0.0, h_mid = old.h;
  Eigen::Vector3d v_mid = old.v_l;
  if (have_prev_state_) {
    dlat_mid = 0.5 * (old.lat - prev_state_.lat);
    h_mid = old.h + 0.5 * (old.h - prev_state_.h);
    v_mid = old.v_l + 0.5 * (old.v_l - prev_state_.v_l);
  }
  const earth::LatTrig t_old = earth::latTrig(old.lat);
  const earth::LatTrig t_mid = earth::latTrigNear(t_old, old.lat, dlat_mid);

  // 1. Velocity.
  const earth::Radii r_mid = earth::radii(t_mid);
  const Eigen::Vector3d w_ie_mid = earth::omegaIeL(t_mid);
  const Eigen::Vector3d w_el_mid = earth::omegaElL(t_mid, h_mid, r_mid, v_mid);
  // Rotation compensation to third order: for a constant rate the body-frame integral is
  // dvel + 1/2 dtheta x dvel + 1/6 dtheta x (dtheta x dvel); the third-order term is what keeps a
  // sustained turn (0.5 rad/s, 4 m/s^2 lateral) from leaking ~1e-4 m/s^2 into the velocity.
  Eigen::Vector3d dv_b = dv + 0.5 * dth.cross(dv) + dth.cross(dth.cross(dv)) * kSixth;
  if (have_prev_imu_) dv_b += (prev_dtheta_.cross(dv) + prev_dvel_.cross(dth)) * kTwelfth;
  // The l-frame turns by zeta over the interval; the increment is averaged over that turn,
  // int_0^1 exp(-s [zeta x]) ds = I - 1/2 [zeta x] + 1/6 [zeta x]^2.
  const Eigen::Vector3d zeta = (w_ie_mid + w_el_mid) * dt;
  const Eigen::Vector3d dv_b_l = old.q_lb * dv_b;
  const Eigen::Vector3d dv_f_l = dv_b_l - 0.5 * zeta.cross(dv_b_l) + zeta.cross(zeta.cross(dv_b_l)) * kSixth;
  const Eigen::Vector3d g_l(0.0, 0.0, -earth::normalGravity(t_mid, h_mid).g);
  const Eigen::Vector3d dv_gcor_l = (g_l - (2.0 * w_ie_mid + w_el_mid).cross(v_mid)) * dt;
  state_.v_l = old.v_l + dv_f_l + dv_gcor_l;
  f_l_ = dv_f_l * (1.0 / dt);

  // 2. Position: height, then latitude with the mid height, then longitude with both.
  const Eigen::Vector3d v_avg = 0.5 * (old.v_l + state_.v_l);
  state_.h = old.h + v_avg.z() * dt;
  const double h_avg = 0.5 * (old.h + state_.h);
  const double dlat0 = v_avg.y() / (earth::radii(t_old).M + h_avg) * dt;
  // Refine M with the mid latitude (one fixed-point pass is enough at IMU rates).
  const double dlat = v_avg.y() / (earth::radii(earth::latTrigNear(t_old, old.lat, 0.5 * dlat0)).M + h_avg) * dt;
  state_.lat = old.lat + dlat;
  const earth::LatTrig t_avg = earth::latTrigNear(t_old, old.lat, 0.5 * dlat);
  const earth::Radii r_avg = earth::radii(t_avg);
  state_.lon = old.lon + v_avg.x() / ((r_avg.N + h_avg) * t_avg.c) * dt;

  // 3. Attitude: body rotation (with coning) on the right, l-frame rotation on the left.
  Eigen::Vector3d phi_b = dth;
  if (have_prev_imu_) phi_b += prev_dtheta_.cross(dth) * kTwelfth;
  const Eigen::Vector3d w_il_avg = earth::omegaIeL(t_avg) + earth::omegaElL(t_avg, h_avg, r_avg, v_avg);
  const Eigen::Quaterniond q_bb = quatFromRotationVector(phi_b);
  const Eigen::Quaterniond q_ll = quatFromRotationVector(-w_il_avg * dt);
  state_.q_lb = (q_ll * old.q_lb * q_bb).normalized();
  state_.t = imu.t;

  prev_state_ = old;
  have_prev_state_ = true;
  prev_dtheta_ = dth;
  prev_dvel_ = dv;
  have_prev_imu_ = true;
}

}  // namespace nav
