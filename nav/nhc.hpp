// Non-holonomic constraint (NHC) for a land vehicle: a car's wheels roll and do not leave the
// road, so the velocity of a point on its rear axle has no lateral and no vertical component in
// the vehicle frame. Applied as a pseudo-measurement of zero, it bounds the velocity error across
// the car and vertically, which GPS outages otherwise leave to the IMU.
//
// Frames: b = the filter's body (IMU) frame, v = vehicle frame (right, forward, up), R_vb the
// mounting from b to v (identity when the IMU's axes are the car's), l = ENU. The constrained
// point sits at the lever arm l_b from the IMU (body frame); its velocity in v is
//   v_v = R_vb (R_lb^T v_l + omega_lb_b x l_b),   omega_lb_b = omega_ib_b - R_lb^T omega_il_l,
// and the measurement is its rows x (lateral) and z (vertical), whose truth is zero.
//
// Innovation (predicted minus measured, as the GPS update) dz = [v_v.x, v_v.z] = H dx + noise,
// dx in nav/error_state.hpp conventions (R_lb_computed = exp([eps x]) R_lb_true, residual sensor
// errors true minus estimate):
//   H_dv  = R_vb (R_lb^T + [l_b x] R_lb^T W_v)   (W_v = d omega_el_l / d v_l, the transport rate)
//   H_eps = R_vb (R_lb^T [v_l x] + [l_b x] R_lb^T [omega_il_l x])
//   H_dw  = -R_vb [l_b x]                (a residual drift dw adds dw to omega_ib_b)
//   H_sg  = -R_vb [l_b x] diag(omega_ib_b), H_G(ij) = -R_vb [l_b x] e_i f_j  (21/24/33, 27/33 states)
// The noise is a car's departure from the constraint (sideslip, suspension, road roughness: the
// truth's vehicle: model), correlated in time; NhcConfig (filter_config.hpp) states how the update
// weights it and sim::filterConfigOf where its values come from. Units SI (m/s).
// Flight code: fixed sizes, no heap, no exceptions; a failure is a Status.
#pragma once

#include <Eigen/Core>

#include "nav/ekf.hpp"

namespace nav {

// NhcConfig: nav/filter_config.hpp.

struct NhcUpdateReport {
  Status status = Status::kNotInitialised;
  Eigen::Vector2d innovation = Eigen::Vector2d::Zero();  // predicted lateral, vertical velocity [m/s]
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  double nis = 0.0;
  bool accepted = false;
};

// The velocity of the point at lever arm l_b in the vehicle frame (the formula above) and its
// Jacobian with respect to the N-state error, standard coordinates: the part the NHC and the
// wheel odometer (odometer.hpp) share.
template <int N>
void vehicleVelocityMeasurement(const Eigen::Matrix3d& R_vb, const Eigen::Vector3d& l_b, const NavState& s,
                                const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b, Eigen::Vector3d& v_v,
                                Eigen::Matrix<double, 3, N>& H);

// The variance of the second-order part of one row a (l-frame, a row of R_vb R_bl) of the
// vehicle-frame velocity a^T R_bl_computed v_computed: with R_lb_computed = exp([eps x]) R_lb and
// v_computed = v_l + dv, its quadratic part is z^T A z, z = [eps; dv] ~ N(0, S) (attitude first),
//   A = [ sym(a v^T) / 4 - (a . v) I / 2    [a x] / 2 ;  [a x]^T / 2    0 ],
// whose variance is 2 tr(A S A S) (a Gaussian second-order filter's term). updateNhc adds it to R.
double vehicleVelocitySecondOrderVariance(const Eigen::Vector3d& a, const Eigen::Vector3d& v_l,
                                          const Eigen::Matrix<double, 6, 6>& S);

// The constraint's predicted measurement and its H for the N-state layout at state s, with the
// compensated rate omega_ib_b and specific force f_ib_b [rad/s, m/s^2]. H in the standard error
// coordinates (the invariant filter maps it, updateNhc).
template <int N>
void nhcMeasurement(const NhcConfig& c, const NavState& s, const Eigen::Vector3d& omega_ib_b,
                    const Eigen::Vector3d& f_ib_b, Eigen::Vector2d& predicted, Eigen::Matrix<double, 2, N>& H);

// The due updates between applied ones for a car at rest: where a stopped car's rocking
// (IdleMotionConfig) has more than half its variance (the filter's speed below 0.87 fade_speed),
// it is the constraint's error, one error over its correlation time, and the updates are spaced
// as the ZUPT's velocity rows are (zuptVelocityEvery, zupt.hpp): every ceil(2 tau / dt_u) due
// updates, the rocking weighted for that interval. 1 in motion and without rocking in the model.
template <int N>
int nhcRestEvery(const Ekf<N>& ekf, const NhcConfig& c);

// One constraint update at the filter's current epoch: P brought up to date, the chi-square gate
// at c.gate_chi2, the Joseph update and the closed-loop feedback. Rejected or failed updates
// change nothing. spacing: the due updates since the last applied one (land_aids.hpp passes
// nhcRestEvery's), so the rocking is weighted for spacing * every_samples IMU samples (at least 1).
template <int N>
NhcUpdateReport updateNhc(Ekf<N>& ekf, const NhcConfig& c, int spacing = 1);

}  // namespace nav
