// The error state of the loosely coupled filter, in the paper's order (equation 7):
//   [dlat, dlon, dh | dvE, dvN, dvU | eps_E, eps_N, eps_U | dw_x, dw_y, dw_z | df_x, df_y, df_z]
// Sign conventions (every block is "what the filter uses minus the truth"):
//   dlat, dlon [rad], dh [m]:   computed position minus true position;
//   dv [m/s] (l-frame):          computed minus true velocity;
//   eps [rad] (l-frame):         misalignment with R_lb_computed = exp([eps x]) R_lb_true; the paper
//                                labels its components pitch, roll and azimuth errors (for a level
//                                vehicle heading north eps_E = dpitch, eps_N = droll, eps_U = -dazimuth);
//   dw [rad/s], df [m/s^2] (b):  residual gyro drift and accelerometer bias, i.e. the error left in the
//                                compensated measurement = true sensor error minus its estimate. The
//                                true sensor error is the whole error the measurement carries at that
//                                epoch, bias plus scale factor, misalignment and g-sensitivity at the
//                                true rate and specific force (the harness's truth of these states:
//                                sim/effective_error.hpp).
// The ekf9 state set is the first nine entries: the paper's real-time filter, which leaves the
// sensor errors to the calibration.
#pragma once

namespace nav {

struct StateBlock {
  int index;
  int dof;
};

namespace state {
inline constexpr StateBlock kPos{0, 3};
inline constexpr StateBlock kVel{3, 3};
inline constexpr StateBlock kAtt{6, 3};
inline constexpr StateBlock kGyroDrift{9, 3};
inline constexpr StateBlock kAccelBias{12, 3};
inline constexpr int kFull = 15;  // ekf15
inline constexpr int kNav = 9;    // ekf9
}  // namespace state

// Which continuous error dynamics the filter linearises.
enum class ErrorModel {
  kPaper,  // F exactly as the paper's equations 1-9 write it
  kFull,   // the exact Jacobian of the mechanization: adds Earth-rate, transport-rate, Coriolis and
           // gravity/height couplings, and the radius derivatives the paper leaves out
};

}  // namespace nav
