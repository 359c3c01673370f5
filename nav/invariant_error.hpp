// The left-invariant navigation error of the invariant EKF (ErrorModel::kInvariant), and its maps
// to and from the standard error state of error_state.hpp.
//
// The group. The navigation state is the extended pose X = (R_eb, v_e, p_e) in SE_2(3): attitude,
// velocity with respect to the Earth and position, all in the Earth-fixed frame e (ECEF). The
// filter's error is left-invariant, eta = X^-1 X_hat, with its logarithm in the body frame:
//   R_eb_hat = R_eb Exp(xi_att),   v_e_hat = v_e + R_eb J(xi_att) xi_vel,   p_e_hat = p_e + R_eb J(xi_att) xi_pos,
// J the left Jacobian of SO(3). To first order xi_att is the attitude error, xi_vel = R_be (v_hat - v)
// and xi_pos = R_be (p_hat - p): the standard errors resolved in the (true) body axes. The three
// blocks sit where the standard position, velocity and attitude errors sit (state::kPos, kVel, kAtt),
// so every layout keeps its order; the sensor blocks after them are the same additive states.
//
// Why this error. With it the error dynamics of the rotating-Earth mechanization,
//   R_eb' = R_eb [omega_ib_b x] - [omega_ie_e x] R_eb,  v_e' = R_eb f_ib_b - 2 omega_ie_e x v_e + g_e(p_e),  p_e' = v_e,
// are, to first order (derivation in invariant_error.cpp):
//   xi_att' = -omega_ib_b x xi_att + d_omega
//   xi_vel' = -f_ib_b x xi_att - (omega_ib_b + omega_ie_b) x xi_vel + R_be Gamma_e R_eb xi_pos + d_f
//   xi_pos' = xi_vel - (omega_ib_b - omega_ie_b) x xi_pos
// with d_omega and d_f the residual rate and specific-force errors in body axes (the sensor
// states' contribution, the same terms a standard filter carries through R_lb). The attitude row
// is exact (the Earth rate cancels) and the only terms that depend on the estimate are the Earth
// rate in body axes, omega_ie_b = R_be omega_ie_e (7.3e-5 rad/s), and the gravity gradient Gamma_e
// (|Gamma| = 2 g / R = 3.1e-6 s^-2): the group-affine property holds up to those two. Everything
// else depends only on the IMU's own measurements, not on the estimate: a heading error does not
// change F, so it cannot make heading look observable when it is not (the standard EKF's -[f_l x]
// is the specific force rotated by the estimated attitude). The GPS position at the antenna,
// y = p_e + R_eb l_b, is a left-invariant observation: its innovation resolved in body axes is
// -xi_pos + [l_b x] xi_att, estimate-independent as well.
//
// Frames and units: xi in body axes, [m, m/s, rad]; the standard error in error_state.hpp's
// (lat, lon [rad], h [m]; ENU velocity [m/s]; l-frame misalignment [rad]).
// Flight code: fixed size, no heap, no exceptions.
#pragma once

#include <Eigen/Core>

#include "nav/nav_state.hpp"

namespace nav {

using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Vector9d = Eigen::Matrix<double, 9, 1>;

// d(standard error)/d(xi) at the estimate s, to first order: position D^-1 R_lb xi_pos,
// velocity R_lb xi_vel + [v_l x] theta, attitude R_lb xi_att - theta, where theta = Theta dr is
// the rotation of the estimate's l-frame against the truth's that the position error dr = D^-1 R_lb
// xi_pos makes (Theta: lat -> -east axis, lon -> the Earth's axis in l).
Matrix9d standardFromInvariant(const NavState& s);
// Its inverse (exact inverse of the matrix above).
Matrix9d invariantFromStandard(const NavState& s);

// The truth X_hat Exp(xi)^-1 from the estimate s and an estimated error xi (the feedback of the
// invariant filter): R_eb <- R_eb Exp(-xi_att), v_e <- v_e - R_eb J(-xi_att) xi_vel, p_e likewise.
// The position step is taken in the estimate's l-frame (metres, converted to lat, lon, h to first
// order: |step|^2 / R, 1.6 mm for 100 m) and the l-frame's rotation over it applied to velocity and
// attitude, so the result is the group operation in e to that order.
NavState invariantRetract(const NavState& s, const Vector9d& xi);

// The covariance reset after the feedback of xi: the new error is log(Exp(xi_true) Exp(-xi)) =
// e + ad(xi) e / 2 + O(e^2) (Baker-Campbell-Hausdorff) for the residual e = xi_true - xi, so
// P_nav <- G P_nav G^T with G = I + ad(xi) / 2 (and the cross-covariances with G on the left).
// ad(xi) in the state order (pos, vel, att): rows pos [att x, 0, pos x], vel [0, att x, vel x],
// att [0, 0, att x].
Matrix9d invariantResetJacobian(const Vector9d& xi);

}  // namespace nav
