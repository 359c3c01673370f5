// Strapdown mechanization in the local-level frame (l = ENU, body = right-forward-up).
//
// Continuous model (Noureldin et al. 2013, ch. 5; the paper's section 2):
//   lat' = vN / (M + h),  lon' = vE / ((N + h) cos lat),  h' = vU
//   v_l' = R_lb f_ib_b - (2 omega_ie_l + omega_el_l) x v_l + g_l,   g_l = [0, 0, -gamma(lat, h)]
//   R_lb' = R_lb [omega_ib_b x] - [omega_il_l x] R_lb,            omega_il_l = omega_ie_l + omega_el_l
//
// Discrete update at the IMU rate from the angle and velocity increments of one sample, in this
// order (Savage 1998; Shin 2006 for the two-sample corrections):
//   1. velocity: the body velocity increment gets the rotation compensation (1/2 dtheta x dvel plus
//      the third-order 1/6 dtheta x (dtheta x dvel)) and the sculling correction
//      (dtheta_prev x dvel + dvel_prev x dtheta) / 12, is rotated into l with the attitude at t_{k-1}
//      and averaged over the rotation of l during the interval, then gravity and Coriolis are
//      added, evaluated at the mid-interval position and velocity (extrapolated from the last step);
//   2. position: trapezoidal in velocity, height first, then latitude, then longitude, each with the
//      radii at the mid-interval values;
//   3. attitude: body rotation vector dtheta + (dtheta_prev x dtheta) / 12 (coning correction) on the
//      right, rotation of l over the interval (omega_il at the mid-interval of the new position and
//      velocity) on the left, then normalisation.
// No heap, no exceptions, no I/O: this is flight code.
#pragma once

#include <Eigen/Core>

#include "nav/earth.hpp"
#include "nav/nav_state.hpp"

namespace nav {

// Time derivative of the nominal state for an instantaneous rate and specific force.
struct NavDerivative {
  Eigen::Vector3d r_dot;       // [lat' rad/s, lon' rad/s, h' m/s]
  Eigen::Vector3d v_dot_l;     // [m/s^2]
  Eigen::Vector3d omega_lb_b;  // body rate with respect to l, in body [rad/s]: q_lb' = 1/2 q_lb (x) [0, omega_lb_b]
};

NavDerivative navDerivative(const NavState& s, const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b);

class Strapdown {
 public:
  // Starts the mechanization from a known state. The previous increments (for coning and sculling)
  // are cleared: the first update uses the single-sample form.
  void reset(const NavState& s);

  // Advances the state by one IMU sample. The increments must already be compensated for the
  // estimated sensor errors.
  void update(const ImuIncrement& imu);

  const NavState& state() const { return state_; }

  // Replaces the state after a filter correction. The stored t_{k-1} state moves by the same
  // position and velocity change, so the next mid-interval extrapolation stays smooth.
  void correct(const NavState& corrected);

  // Specific force in l averaged over the last sample [m/s^2], for the error model's F.
  const Eigen::Vector3d& lastSpecificForceL() const { return f_l_; }

 private:
  NavState state_;
  NavState prev_state_;  // state at t_{k-1}, for mid-interval extrapolation
  bool have_prev_state_ = false;
  Eigen::Vector3d prev_dtheta_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_dvel_ = Eigen::Vector3d::Zero();
  bool have_prev_imu_ = false;
  Eigen::Vector3d f_l_ = Eigen::Vector3d::Zero();
};

}  // namespace nav
