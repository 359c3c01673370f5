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
// Discretisation over dt (dense, for any F: discretise): third-order Taylor series of the matrix
// exponential and of Van Loan's integral Qd = int_0^dt Phi(s) Qc Phi(s)^T ds (Van Loan 1978), both
// exact to O((|F| dt)^4):
//   Phi = I + F dt + (F dt)^2 / 2 + (F dt)^3 / 6
//   Qd  = Qc dt + (F Qc + Qc F^T) dt^2 / 2 + (F^2 Qc + 2 F Qc F^T + Qc F^T^2) dt^3 / 6
// The third-order Qd term matters: the common trapezoid (Phi Qc Phi^T + Qc) dt / 2 overstates the
// noise that reaches position through velocity, and velocity through tilt, by 50 %, which would
// make a filter propagated over decimated intervals inconsistent with one propagated every sample.
// The series needs every |F dt| small; the Gauss-Markov entries -dt / tau are not (dt / tau = 4
// for tau = 0.05 s over a decimated 0.2 s), and there it diverges. The filter's path below is exact
// in them instead.
//
// Filter path (discretiseStructured, propagateCovariance). For every layout each state after the
// nine navigation states is Gauss-Markov (diagonal in F and Qc) and drives at most one 3-row block
// of the navigation states (gyro drift and gyro scale: attitude; accelerometer bias and scale:
// velocity; GPS error: none), so the per-column formulas below hold for all. For the 15 states
// continuousF has this 3 x 3 block pattern (p position, v velocity, a attitude, g gyro drift, b accelerometer bias; X may be
// non-zero, D is diagonal):
//          p  v  a  g  b
//     p  [ X  X  0  0  0 ]
//     v  [ X  X  X  0  X ]        and continuousQ = blockdiag(0, Qvv, Qaa, diag, diag).
//     a  [ X  X  X  X  0 ]
//     g  [ 0  0  0  D  0 ]
//     b  [ 0  0  0  0  D ]
// With n the nine navigation states and s the six sensor states, F = [Fnn Fns; 0 Fss], Fss =
// diag(-1/tau_j), A = F dt = [Ann Ans; 0 D]. The navigation part keeps the third-order series in
// Ann (|Ann| is small: its largest entries, g dt, act along the nilpotent chain p <- v <- a); the
// Gauss-Markov part is integrated exactly. Per sensor state j, with z = -dt / tau_j and the
// exponential-integrator functions phi_k(z) = sum_m z^m / (m + k)! (phi_1 = (e^z - 1) / z, ...):
//   Phi_ss = e^z                                           (exactly exp(-dt / tau))
//   Qd_ss  = q dt phi_1(2z) = sigma^2 (1 - e^(-2 dt / tau)), q = 2 sigma^2 / tau
// since Phi_ns(dt) = int_0^dt e^(Fnn (dt - s)) Fns e^(s Fss) ds with the exponential's series in Fnn:
//   Phi_ns,j = Ans,j phi_1(z) + Ann Ans,j phi_2(z) + Ann^2 Ans,j phi_3(z)
// (Ans phi_1 = Fns tau (1 - e^(-dt/tau)): the bias integrated over its own correlation time, in place
// of Fns dt), and from Van Loan's integral with the same Phi(s):
//   Qd_ns,j = q dt [Ans,j chi_0(z) + Ann Ans,j chi_1(z)]
//   Qd_nn   = [Qn + (C + C^T)/2 + (C2 + C2^T + 2 Ann Qn Ann^T)/6] dt + sum_j 3 psi(z_j) Ans,j q_j Ans,j^T dt / 3,
//             C = Ann Qn, C2 = Ann^2 Qn,
// where, from the double integrals int_0^dt int_0^s (s - u)^k / k! e^(d (u + s)) du ds (k = 0, 1) and
// int_0^dt (s phi_1(d s))^2 ds (d = -1 / tau):
//   chi_0(z) = (phi_1(2z) - phi_1(z)) / z                              = sum (2^(m+1) - 1) z^m / (m+2)!
//   chi_1(z) = (phi_1(2z) - phi_1(z)) / z^2 - (z e^z - e^z + 1) / z^3  = sum (2^(m+2) - m - 3) z^m / (m+3)!
//   psi(z)   = (phi_1(2z) - 2 phi_1(z) + 1) / z^2                      = sum (2^(m+2) - 2) z^m / (m+3)!
// At z = 0 these are 1, 1/2, 1/6, 1/2, 1/6, 1/3: the series above term by term (so the two paths
// agree to O(z^4) for long correlation times). For dt >> tau they stay bounded: the bias acts as
// white noise of density 2 sigma^2 tau (Qd_nn ~ Fns 2 sigma^2 tau Fns^T dt), its cross covariance
// with what it drives is Fns sigma^2 tau, and Phi_ns ~ Fns tau. Every coefficient is a weighted
// integral of e^(z t) with a positive weight, so for z < 0 it lies between 0 and its value at z = 0:
// the truncation error in Ann is never larger than at tau = infinity, whatever dt / tau.
// Phi P Phi^T needs only the nine navigation rows of Phi P; the sensor blocks are diagonal scalings.
// About a quarter of the dense operation count.
//
// The one exception to diagonal sensor dynamics: the 19-state layout's slip pairs. A car's random
// slip is smooth (the IMU feels its acceleration, and the truth's spectrum has a bounded
// bandwidth: sim/vehicle_motion.hpp); a first-order Gauss-Markov velocity is not, and over a 0.1 s
// NHC interval it changes 3.4 times as much as the truth's 1 s slip does. Per axis the pair is
// the velocity x and its rate a, the output of two first-order lags in series:
//   x' = a,   a' = -p x - s a + w,   p = 1 / (tau tau_f),  s = (tau + tau_f) / (tau tau_f),
// w white of density q = 2 sigma^2 s p (stationary variances sigma^2 for x, sigma^2 p for a, no
// cross covariance). Its poles -l1, -l2 (l1 = 1 / tau_f, l2 = 1 / tau) are distinct, and it
// drives nothing (it enters by the NHC's H), so its 2 x 2 block is discretised exactly on its own
// through the eigenbasis T = [1 1; -l1 -l2] (slipPairDiscrete), and propagateCovariance treats that
// block as dense; every other sensor state keeps the diagonal path.
#pragma once

#include <limits>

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

// F (15 x 15) of the left-invariant error (ErrorModel::kInvariant, invariant_error.hpp) at the
// nominal state s, with the compensated rate and specific force in body axes: the navigation block
// depends on the IMU's measurements, and on the estimate only through the Earth rate in body axes
// and the gravity gradient; the biases drive their blocks directly (identity), not through R_lb.
// Its Qc is continuousQ(cfg, I): the sensor noises enter in body axes.
Matrix15d continuousFInvariant(const NavState& s, const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b,
                               const ImuNoiseModel& imu);

// F and Qc of the N-state layout (error_state.hpp StateLayout): the 15-state model above (its
// first nine states for N = 9) plus the optional blocks, each a first-order Gauss-Markov state:
//   GPS error:     de' = -de / tau_gps (no coupling into the navigation states; it enters by H),
//   scale factors: ds' = -ds / tau_s, and they drive what the biases drive, scaled by the motion:
//                  eps' += R_lb diag(omega_ib_b) ds_g,  dv' += R_lb diag(f_ib_b) ds_a,
// with omega_ib_b and f_ib_b the compensated rate and specific force over the interval (body).
// Their driving noise is 2 sigma^2 / tau. With ErrorModel::kInvariant the navigation core is
// continuousFInvariant and every sensor block drives its navigation block in body axes (R_lb -> I).
// f_l is used by the standard models only.
template <int N>
void layoutModel(ErrorModel model, const NavState& s, const Eigen::Vector3d& f_l, const Eigen::Vector3d& omega_ib_b,
                 const Eigen::Vector3d& f_ib_b, const FilterConfig& cfg, Eigen::Matrix<double, N, N>& F,
                 Eigen::Matrix<double, N, N>& Qc);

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

// The exact Phi and Qd over dt of one slip pair (above) from its continuous coefficients p, s
// (s^2 > 4.05 p: distinct real poles) and the density q of its driving noise [m^2/s^5];
// slipPairTransition is its Phi alone (the estimate's propagation, every IMU sample).
void slipPairDiscrete(double p, double s, double q, double dt, Eigen::Matrix2d& Phi, Eigen::Matrix2d& Qd);
Eigen::Matrix2d slipPairTransition(double p, double s, double dt);

// The density q that gives the pair (p, s) the stationary velocity variance sigma^2 [m/s].
inline double slipPairDensity(double sigma, double p, double s) { return 2.0 * sigma * sigma * s * p; }

// The Gauss-Markov coefficients above for one sensor state, z = -dt / tau: exp_z = e^z,
// phi1..phi3 = phi_k(z), phi1_2z = phi_1(2z), chi0, chi1, psi. Series below |z| = 0.25, closed
// forms (expm1) above; accurate to ~1e-14 relative for any z <= 0.
struct GaussMarkovCoefficients {
  double exp_z, phi1, phi2, phi3, phi1_2z, chi0, chi1, psi;
};
GaussMarkovCoefficients gaussMarkovCoefficients(double z);

// The coefficients of the sensor states (up to 15, the 24-state layout) for the last z = -dt / tau_j
// seen: a filter whose propagation interval and correlation times do not change (the usual case)
// computes them once.
struct GaussMarkovCache {
  static constexpr int kMaxStates = state::kComplete - 9;
  Eigen::Matrix<double, kMaxStates, 1> z =
      Eigen::Matrix<double, kMaxStates, 1>::Constant(std::numeric_limits<double>::quiet_NaN());
  GaussMarkovCoefficients c[kMaxStates] = {};
};

// Phi and Qd of the filter path above (third-order in the navigation block, exact in the
// Gauss-Markov blocks), block by block; discretise() itself when F or Qc lack the structure.
// N = 15 or 9 (the nine-state filter has no Gauss-Markov states: there the two are the same).
template <int N>
void discretiseStructured(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                          Eigen::Matrix<double, N, N>& Phi, Eigen::Matrix<double, N, N>& Qd,
                          GaussMarkovCache* cache = nullptr);

// P <- Phi P Phi^T + Qd with the Phi and Qd of discretiseStructured() over dt, then symmetrised;
// block by block when F and Qc have the structure, dense (discretise()) otherwise. N = 15 or 9. No heap, no exceptions.
template <int N>
void propagateCovariance(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                         Eigen::Matrix<double, N, N>& P, GaussMarkovCache* cache = nullptr);

}  // namespace nav
