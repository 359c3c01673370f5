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
//
// Optional blocks after the fifteen (StateLayout below), same sign rule:
//   de_gps [m] (E, N, U):        the estimated GPS position error minus the receiver's true
//                                coloured (Gauss-Markov) error; the measurement is then the fix
//                                minus the estimated error, and R carries only the white part;
//   ds_g, ds_a [-] (IMU axes):   residual gyro and accelerometer scale factor, true minus estimate,
//                                like the biases: the compensated rate is (w_meas - b) / (1 + s),
//                                so a residual ds leaves ds * w in it (ds * f for the accelerometer);
//   dG [rad/s per m/s^2] (body): residual gyro g-sensitivity, true minus estimate, the 3 x 3 matrix
//                                row by row (state 3 i + j is G_ij: gyro axis i, force axis j); the
//                                compensated rate is then w - G f, so a residual dG leaves dG f in it;
//   dM_g, dM_a [-] (body):      residual gyro and accelerometer misalignment (cross-axis coupling), true
//                                minus estimate, the off-diagonal elements of the 3 x 3 matrix M in
//                                the order (0,1), (0,2), (1,0), (1,2), (2,0), (2,1) (axis i, input axis
//                                j); the compensated rate is w - M w (force f - M f) after the scale,
//                                so a residual dM leaves dM w (dM f) in it;
//   dd_g [rad/s] (body):         the gyro's in-run drift (bias instability) as a first-order Gauss-Markov
//                                state of its own, true minus estimate, beside the drift state, which
//                                then holds only the turn-on constant and the rate random walk: one
//                                state cannot be both a random constant and a bounded wander (README);
//   dk_odo [-]:                  residual wheel-odometer scale factor, true minus estimate: the
//                                odometer reads (1 + k) times the distance rolled, the filter divides
//                                by (1 + k_est), so a residual dk leaves dk * v_forward in its speed;
//   ds_v [m/s] (vehicle x, z):   the estimated random lateral and vertical velocity of the NHC's
//                                constrained point (the car's sideslip and road roughness, first-order
//                                Gauss-Markov, nav/nhc.hpp) minus the true one, like the GPS error;
//   ds_v, ds_a [m/s, m/s^2]:     in the 19-state layout the same velocities as a second-order process,
//                                each with its rate of change (vehicle x, z: [dv_x, dv_z, da_x, da_z]),
//                                estimate minus truth (error_model.hpp: why, and the pair's dynamics).
// A filter is an instantiation of one layout, named by its size: 9 (nav core), 15 (+ biases),
// 18 (+ GPS error), 21 (+ scale factors), 24 (+ GPS error and scale factors), 27 (+ GPS error and
// g-sensitivity), 33 (all), 48 (all, the misalignments and the gyro's in-run drift), 16 (+ odometer scale factor: the land-vehicle filter of nav/odometer.hpp),
// 17 (+ the car's random slip and roughness, for the NHC: nav/nhc.hpp), 19 (the same slip and
// roughness as second-order processes: their velocities and rates). Every block has a constexpr {index, dof}; an absent block has dof 0, so
// per-block code is written once with `if constexpr (L::kX.dof)`.
#pragma once

namespace nav {

struct StateBlock {
  int index;
  int dof;
  constexpr int end() const { return index + dof; }
};

namespace state {
inline constexpr StateBlock kPos{0, 3};
inline constexpr StateBlock kVel{3, 3};
inline constexpr StateBlock kAtt{6, 3};
inline constexpr StateBlock kGyroDrift{9, 3};
inline constexpr StateBlock kAccelBias{12, 3};
inline constexpr int kFull = 15;  // ekf15
inline constexpr int kNav = 9;    // ekf9
inline constexpr int kGps = 18;   // ekf18_gps: + GPS position error
inline constexpr int kScale = 21;  // ekf21_sf: + gyro and accelerometer scale factors
inline constexpr int kAll = 24;   // ekf24: + both
inline constexpr int kGpsGSens = 27;  // ekf27_gs: + GPS error and gyro g-sensitivity
inline constexpr int kEvery = 33;     // ekf33: + GPS error, scale factors and g-sensitivity
inline constexpr int kOdo = 16;       // ekf16_odo: + wheel-odometer scale factor
inline constexpr int kSlip = 17;      // ekf17_nhc: + the car's lateral and vertical slip velocity
inline constexpr int kSlip2 = 19;     // ekf19_nhc: + the same slip velocity and its rate (second order)
inline constexpr int kComplete = 48;  // ekf48: ekf33 + gyro and accelerometer misalignment + the gyro's in-run drift
// The off-diagonal element k (0..5) of a misalignment block: row i, column j (error_state.hpp).
inline constexpr int kMisalignRow[6] = {0, 0, 1, 1, 2, 2};
inline constexpr int kMisalignCol[6] = {1, 2, 0, 2, 0, 1};
// The position rows are lat, lon, h; the ENU axis each stands for (lat <- N, lon <- E, h <- U),
// to pair them with the blocks kept in E, N, U (velocity, GPS error).
inline constexpr int kPosRowAxis[3] = {1, 0, 2};
}  // namespace state

// The state layout of an N-state filter (N one of the sizes above).
template <int N>
struct StateLayout {
  static_assert(N == state::kNav || N == state::kFull || N == state::kGps || N == state::kScale || N == state::kAll ||
                    N == state::kGpsGSens || N == state::kEvery || N == state::kOdo || N == state::kSlip ||
                    N == state::kSlip2 || N == state::kComplete,
                "a filter's size names its layout: 9, 15, 16, 17, 18, 19, 21, 24, 27, 33 or 48 states");
  static constexpr bool kHasBias = N >= state::kFull;
  static constexpr bool kHasGpsError =
      N == state::kGps || N == state::kAll || N == state::kGpsGSens || N == state::kEvery || N == state::kComplete;
  static constexpr bool kHasScale = N == state::kScale || N == state::kAll || N == state::kEvery || N == state::kComplete;
  static constexpr bool kHasGSens = N == state::kGpsGSens || N == state::kEvery || N == state::kComplete;
  static constexpr bool kHasMisalign = N == state::kComplete;
  static constexpr bool kHasGyroWander = N == state::kComplete;
  static constexpr bool kHasOdoScale = N == state::kOdo;
  static constexpr bool kHasSlip = N == state::kSlip || N == state::kSlip2;
  // 1: the slip velocities are first-order Gauss-Markov; 2: a second-order pair with their rates
  // (kSlip's last two states), 0: no slip states.
  static constexpr int kSlipOrder = N == state::kSlip2 ? 2 : kHasSlip ? 1 : 0;
  static constexpr StateBlock kPos = state::kPos;
  static constexpr StateBlock kVel = state::kVel;
  static constexpr StateBlock kAtt = state::kAtt;
  static constexpr StateBlock kGyroDrift{9, kHasBias ? 3 : 0};
  static constexpr StateBlock kAccelBias{kGyroDrift.end(), kHasBias ? 3 : 0};
  static constexpr StateBlock kGpsError{kAccelBias.end(), kHasGpsError ? 3 : 0};
  static constexpr StateBlock kGyroScale{kGpsError.end(), kHasScale ? 3 : 0};
  static constexpr StateBlock kAccelScale{kGyroScale.end(), kHasScale ? 3 : 0};
  static constexpr StateBlock kGyroGSens{kAccelScale.end(), kHasGSens ? 9 : 0};
  static constexpr StateBlock kGyroMisalign{kGyroGSens.end(), kHasMisalign ? 6 : 0};
  static constexpr StateBlock kAccelMisalign{kGyroMisalign.end(), kHasMisalign ? 6 : 0};
  static constexpr StateBlock kGyroWander{kAccelMisalign.end(), kHasGyroWander ? 3 : 0};
  static constexpr StateBlock kOdoScale{kGyroWander.end(), kHasOdoScale ? 1 : 0};
  static constexpr StateBlock kSlip{kOdoScale.end(), 2 * kSlipOrder};
  static constexpr int kSize = kSlip.end();
  static constexpr int kSensor = kSize - 9;  // the states after the navigation core
  static_assert(kSize == N);
};

// The blocks of layout n at run time (harness code that handles every layout through one path:
// statistics, output); {0, 0} for a block the layout does not have, all zero for an unknown n.
struct LayoutBlocks {
  StateBlock gyro_drift, accel_bias, gps_error, gyro_scale, accel_scale, gyro_g_sensitivity, odometer_scale, slip,
      gyro_misalign, accel_misalign, gyro_wander;
};
template <int N>
constexpr LayoutBlocks layoutBlocksOf() {
  using L = StateLayout<N>;
  const auto present = [](StateBlock b) { return b.dof ? b : StateBlock{0, 0}; };
  return {present(L::kGyroDrift), present(L::kAccelBias), present(L::kGpsError), present(L::kGyroScale),
          present(L::kAccelScale), present(L::kGyroGSens), present(L::kOdoScale), present(L::kSlip),
          present(L::kGyroMisalign), present(L::kAccelMisalign), present(L::kGyroWander)};
}
constexpr LayoutBlocks layoutBlocks(int n) {
  switch (n) {
    case state::kNav: return layoutBlocksOf<state::kNav>();
    case state::kFull: return layoutBlocksOf<state::kFull>();
    case state::kGps: return layoutBlocksOf<state::kGps>();
    case state::kScale: return layoutBlocksOf<state::kScale>();
    case state::kAll: return layoutBlocksOf<state::kAll>();
    case state::kGpsGSens: return layoutBlocksOf<state::kGpsGSens>();
    case state::kEvery: return layoutBlocksOf<state::kEvery>();
    case state::kComplete: return layoutBlocksOf<state::kComplete>();
    case state::kOdo: return layoutBlocksOf<state::kOdo>();
    case state::kSlip: return layoutBlocksOf<state::kSlip>();
    case state::kSlip2: return layoutBlocksOf<state::kSlip2>();
    default: return {};
  }
}

// Which continuous error dynamics the filter linearises.
enum class ErrorModel {
  kPaper,  // F exactly as the paper's equations 1-9 write it
  kFull,   // the exact Jacobian of the mechanization: adds Earth-rate, transport-rate, Coriolis and
           // gravity/height couplings, and the radius derivatives the paper leaves out
  kInvariant,  // the invariant EKF: the navigation blocks are the left-invariant error on SE_2(3)
               // (invariant_error.hpp), position, velocity and attitude error in body axes, with the
               // same slots; the sensor blocks are the additive states above. Its F depends on the
               // IMU's measurements, not on the estimate (up to the Earth rate and gravity gradient),
               // and its feedback and covariance reset act on the group. Ekf::covariance() is then
               // in these coordinates; currentCovariance() maps it to the standard ones.
};

}  // namespace nav
