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
// Discretisation over dt: third-order Taylor series of the matrix exponential and of Van Loan's
// integral Qd = int_0^dt Phi(s) Qc Phi(s)^T ds (Van Loan 1978), both exact to O((|F| dt)^4):
//   Phi = I + F dt + (F dt)^2 / 2 + (F dt)^3 / 6
//   Qd  = Qc dt + (F Qc + Qc F^T) dt^2 / 2 + (F^2 Qc + 2 F Qc F^T + Qc F^T^2) dt^3 / 6
// The third-order Qd term matters: the common trapezoid (Phi Qc Phi^T + Qc) dt / 2 overstates the
// noise that reaches position through velocity, and velocity through tilt, by 50 %, which would
// make a filter propagated over decimated intervals inconsistent with one propagated every sample.
//
// Fast path (discretiseStructured, propagateCovariance): the same Phi, Qd and Phi P Phi^T + Qd,
// evaluated block by block. continuousF has this 3 x 3 block pattern (p position, v velocity,
// a attitude, g gyro drift, b accelerometer bias; X may be non-zero, D is diagonal):
//          p  v  a  g  b
//     p  [ X  X  0  0  0 ]
//     v  [ X  X  X  0  X ]        and continuousQ = blockdiag(0, Qvv, Qaa, diag, diag).
//     a  [ X  X  X  X  0 ]
//     g  [ 0  0  0  D  0 ]
//     b  [ 0  0  0  0  D ]
// With n the nine navigation states and s the six sensor states, A = F dt = [Ann Ans; 0 D], so every
// power of A has a zero sn block and a diagonal ss block, and the series above become
//   Phi_nn = I + Ann + Ann^2/2 + Ann^3/6,     Phi_ss = I + D + D^2/2 + D^3/6,
//   Phi_ns = Ans (I + D/2 + D^2/6) + Ann Ans (I/2 + D/6) + Ann^2 Ans / 6,
//   Qd_nn  = [Qn + (C + C^T)/2 + (C2 + C2^T + 2 Ann Qn Ann^T + 2 Ans Qs Ans^T)/6] dt,  C = Ann Qn, C2 = Ann^2 Qn,
//   Qd_ns  = [Ans Qs (I + D)/2 + Ann Ans Qs / 6] dt,   Qd_ss = Qs (I + D + 2 D^2/3) dt,
// where Ans has only two non-zero 3 x 3 blocks (R_lb dt at v-b and a-g). Phi P Phi^T needs only the
// nine navigation rows of Phi P; the sensor blocks are diagonal scalings. These are the dense
// formulas with the structural zeros left out, so they agree with discretise() to round-off (a
// test compares them); about a quarter of the dense operation count.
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
  using Mat = Eigen::Matrix<double, N, N>;
  const Mat A = F * dt;
  Mat A2;
  A2.noalias() = A * A;
  Phi.setIdentity();
  Phi += A + 0.5 * A2;
  Phi.noalias() += (1.0 / 6.0) * A2 * A;
  Mat AQ;  // F Qc dt
  AQ.noalias() = A * Qc;
  Mat AAQ, AQAt;
  AAQ.noalias() = A * AQ;
  AQAt.noalias() = AQ * A.transpose();
  Qd = Qc + 0.5 * (AQ + AQ.transpose()) + (1.0 / 6.0) * (AAQ + AAQ.transpose() + 2.0 * AQAt);
  Qd *= dt;
}

// True if F and Qc (the top-left N x N of the 15-state matrices, N = 15 or 9) have the block
// pattern of continuousF / continuousQ documented above: every entry outside it exactly zero.
template <int N>
bool hasFilterStructure(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc);

// Phi and Qd of discretise(), evaluated block by block; discretise() itself when F or Qc lack the
// structure. N = 15 or 9.
template <int N>
void discretiseStructured(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                          Eigen::Matrix<double, N, N>& Phi, Eigen::Matrix<double, N, N>& Qd);

// P <- Phi P Phi^T + Qd with the Phi and Qd of discretise() over dt, then symmetrised; block by block
// when F and Qc have the structure, dense otherwise. N = 15 or 9. No heap, no exceptions.
template <int N>
void propagateCovariance(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                         Eigen::Matrix<double, N, N>& P);

}  // namespace nav
