// Continuous and discrete error dynamics of the INS (paper equations 1-9) for the error state of
// error_state.hpp: dx' = F dx + G w, and its discretisation over an interval dt.
//
// `paper`: F exactly as the paper writes it: position errors driven by velocity errors (eq. 1),
// velocity errors by tilt through the specific force and by accelerometer bias (eq. 2), attitude
// errors by velocity errors through the transport rate and by gyro drift (eq. 3), first-order
// Gauss-Markov sensor errors (eqs. 4-5).
// `full`: the exact Jacobian of the mechanization of mechanization.hpp: adds the Earth-rate and
// transport-rate couplings (omega_il x eps, position terms of omega_ie and omega_el), Coriolis on the
// velocity error, the height and latitude dependence of normal gravity, and the latitude derivatives
// of the radii M and N. A test checks it against central differences of navDerivative().
//
// Process noise w: accelerometer white noise (VRW) into dv through R_lb, gyro white noise (ARW) into
// eps through R_lb, and the Gauss-Markov driving noises sqrt(2 beta sigma^2) w of eqs. 4-5.
//
// Discretisation over dt (second order; Farrell 2008, sec. 4.7; the neglected terms are
// O((|F| dt)^3), below 1e-9 relative for the 20 ms IMU interval and below 1e-5 over a 1 s
// decimated interval):
//   Phi = I + F dt + (F dt)^2 / 2
//   Qd  = (Phi Qc Phi^T + Qc) dt / 2            (trapezoid on Phi(t) Qc Phi(t)^T)
#pragma once

#include <Eigen/Core>

#include "nav/error_state.hpp"
#include "nav/filter_config.hpp"
#include "nav/nav_state.hpp"

namespace nav {

using Matrix15d = Eigen::Matrix<double, 15, 15>;

// F (15 x 15) at the nominal state s, with the specific force f_l resolved in l [m/s^2].
Matrix15d continuousF(ErrorModel model, const NavState& s, const Eigen::Vector3d& f_l, const ImuNoiseModel& imu);

// Qc = G Q G^T (15 x 15) at the attitude R_lb, with the tuning multipliers of the config.
Matrix15d continuousQ(const FilterConfig& cfg, const Eigen::Matrix3d& R_lb);

// Phi and Qd over dt from F and Qc (top-left N x N blocks for a reduced state set).
template <int N>
void discretise(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                Eigen::Matrix<double, N, N>& Phi, Eigen::Matrix<double, N, N>& Qd) {
  const Eigen::Matrix<double, N, N> Fdt = F * dt;
  Phi.setIdentity();
  Phi.noalias() += Fdt;
  Phi.noalias() += 0.5 * Fdt * Fdt;
  Eigen::Matrix<double, N, N> PhiQ;
  PhiQ.noalias() = Phi * Qc;
  Qd.noalias() = PhiQ * Phi.transpose();
  Qd += Qc;
  Qd *= 0.5 * dt;
}

}  // namespace nav
