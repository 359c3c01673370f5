// Loosely coupled GPS aiding (paper equation 10): the receiver's position (lat, lon, h) and E/N/U
// velocity, at the antenna, compared with the INS prediction of the same antenna point.
//
// Antenna model with the lever arm l_b (body frame, from the IMU to the antenna):
//   r_ant = r + D^-1 R_lb l_b,        D^-1 = diag(1/(M+h), 1/((N+h) cos lat), 1) on (N, E, U)
//   v_ant = v_l + R_lb (omega_lb_b x l_b)
// Innovation dz = predicted - measured (INS minus GPS, as the paper writes it) = H dx + noise,
// with dx in the conventions of error_state.hpp. R is diagonal, from the standard deviations the
// receiver reports (scaled by the tuning multipliers).
#pragma once

#include <Eigen/Core>

#include "nav/filter_config.hpp"
#include "nav/nav_state.hpp"

namespace nav {

struct GpsMeasurementModel {
  Eigen::Matrix<double, 6, 1> innovation;  // [rad, rad, m, m/s, m/s, m/s]
  Eigen::Matrix<double, 6, 15> H;          // d(innovation)/d(dx), full state set
  Eigen::Matrix<double, 6, 6> R;           // measurement noise covariance (filter units)
  Eigen::Vector3d metres_per_unit;         // metres per unit of the position rows (M+h, (N+h)cos lat, 1)
};

// omega_ib_b: the compensated angular rate at the fix [rad/s].
GpsMeasurementModel gpsMeasurementModel(const FilterConfig& cfg, const NavState& s, const Eigen::Vector3d& omega_ib_b,
                                        const GpsFix& fix);

// H of the N-state layout (error_state.hpp): the 15-state columns of m.H, then the optional blocks.
//   GPS error (18, 24, 27, 33): the predicted fix is the antenna plus the estimated receiver error
//     gps_error_enu [m], so the innovation gains D^-1 e and H its D^-1 columns; R keeps the white
//     part only, per axis max(reported^2 - sigma_gps^2, gps_min_pos_sigma^2) (filter_config.hpp).
//   Scale factors (21, 24, 33): a residual ds_g leaves ds_g * omega_ib_b in the compensated rate,
//     so d(v_ant) = R_lb ((ds_g * omega) x l_b): H_v,sg = -R_lb [l_b x] diag(omega_ib_b).
//   G-sensitivity (27, 33): a residual dG leaves dG f_ib_b in it: column G_ij of H_v is
//     -R_lb [l_b x] e_i f_j.
// m.innovation and m.R are updated in place; f_ib_b is the compensated specific force at the fix.
template <int N>
void layoutMeasurement(const FilterConfig& cfg, const NavState& s, const Eigen::Vector3d& omega_ib_b,
                       const Eigen::Vector3d& f_ib_b, const Eigen::Vector3d& gps_error_enu, const GpsFix& fix,
                       GpsMeasurementModel& m, Eigen::Matrix<double, 6, N>& H);

}  // namespace nav
