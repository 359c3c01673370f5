// Configuration of the navigation filter: IMU noise model, tuning, GPS gating, lever arm and the
// initial covariance. SI throughout; the YAML loaders of the harness convert units at load.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

#include "nav/covariance_health.hpp"
#include "nav/error_state.hpp"
#include "nav/nav_state.hpp"

namespace nav {

// First-order Gauss-Markov sensor error per axis (paper equations 4-5):
//   x' = -beta x + sqrt(2 beta sigma^2) w,  beta = 1 / tau.
struct GaussMarkov3 {
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();          // steady-state 1-sigma
  Eigen::Vector3d tau = Eigen::Vector3d::Constant(3600.0);  // correlation time [s] (> 0)
};

struct ImuNoiseModel {
  Eigen::Vector3d gyro_arw = Eigen::Vector3d::Zero();   // angle random walk [rad/sqrt(s)] (= rad/s/sqrt(Hz))
  Eigen::Vector3d accel_vrw = Eigen::Vector3d::Zero();  // velocity random walk [m/s/sqrt(s)]
  GaussMarkov3 gyro_drift;  // [rad/s]
  GaussMarkov3 accel_bias;  // [m/s^2]
  // Scale-factor states of the 21- and 24-state layouts, per body axis [-] (a large tau makes
  // them random constants). Unused by the other layouts.
  GaussMarkov3 gyro_scale{Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1e12)};
  GaussMarkov3 accel_scale{Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1e12)};
  // Gyro g-sensitivity states of the 27- and 33-state layouts: 1-sigma of each element G_ij (body
  // gyro axis i, body force axis j) [rad/s per m/s^2] and one correlation time [s]. Unused elsewhere.
  Eigen::Matrix3d gyro_g_sensitivity_sigma = Eigen::Matrix3d::Zero();
  double gyro_g_sensitivity_tau = 1e12;
  // Misalignment states of the 48-state layout: 1-sigma of each off-diagonal element [-] (rad of
  // cross-axis coupling), random constants. Unused elsewhere.
  double gyro_misalign_sigma = 0.0;
  double accel_misalign_sigma = 0.0;
  // The gyro's in-run drift (bias instability) as its own Gauss-Markov state, 48-state layout
  // [rad/s]; gyro_drift then holds the turn-on constant and the rate random walk. Unused elsewhere.
  GaussMarkov3 gyro_wander{Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(100.0)};
};

struct InitialUncertainty {
  Eigen::Vector3d pos_enu = Eigen::Vector3d::Constant(3.0);   // 1-sigma E, N, U [m]
  Eigen::Vector3d vel_enu = Eigen::Vector3d::Constant(0.1);   // 1-sigma [m/s]
  Eigen::Vector3d att_enu = Eigen::Vector3d::Constant(0.02);  // 1-sigma misalignment E, N, U [rad]
  Eigen::Vector3d gyro_drift = Eigen::Vector3d::Zero();       // 1-sigma [rad/s]; zero: use the GM sigma
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();       // 1-sigma [m/s^2]; zero: use the GM sigma
  // Optional layout blocks (error_state.hpp); zero: their Gauss-Markov sigma.
  Eigen::Vector3d gps_error = Eigen::Vector3d::Zero();   // 1-sigma E, N, U [m]
  Eigen::Vector3d gyro_scale = Eigen::Vector3d::Zero();  // 1-sigma [-]
  Eigen::Vector3d accel_scale = Eigen::Vector3d::Zero(); // 1-sigma [-]
  Eigen::Matrix3d gyro_g_sensitivity = Eigen::Matrix3d::Zero();  // 1-sigma per element [rad/s per m/s^2]
};

// The heading-hypothesis bank for a start whose heading is unknown (yaw_bank.hpp); models = 0 is
// off. The harness's *_gsf estimators set models = 8: 45 deg sectors, so each hypothesis starts
// within 22.5 deg of its sector's every heading, where a linearised update of sin and cos is
// still within 2.6 % (1 - sin(x)/x at 22.5 deg). When the bank's composite sigma falls below
// converged_sigma the filter compares: if its own heading sigma is larger than the bank's, or
// the two differ by more than 3 sigma of both (chi-square, 1 dof, 99.7 %: a filter settled in the
// wrong basin), it is reset to the bank's heading with the bank's variance (Ekf::resetHeading),
// and its position and velocity to the fix (Ekf::resetToFix); either way the bank stops. converged_sigma 10 deg: inside the range where the EKF's own
// linearisation holds (sin 10 deg / 10 deg = 0.995), so the filter converges on from there.
struct YawBankConfig {
  int models = 0;                                    // hypotheses, 2..YawBank::kMaxModels; 0 off
  double converged_sigma = 10.0 * std::numbers::pi / 180.0;  // [rad]
  int min_fixes = 3;                                 // velocity fixes before it may resolve
  double max_duration = 600.0;                       // [s] after the start it gives up (reported)
};

// How a car's random slip fades at walking speed (the truth's vehicle model, sim/vehicle_motion.hpp,
// and the filter's noise that follows it): s^2 / (s^2 + s0^2) at speed s; 1 for s0 <= 0 (no fade).
inline double slipFade(double speed, double fade_speed) {
  if (!(fade_speed > 0.0)) return 1.0;
  return speed * speed / (speed * speed + fade_speed * fade_speed);
}

// A car standing at a light with its engine running is not still: it rocks on its suspension
// (sim/scenario.hpp VehicleConfig idle_*). Modelled as a velocity of sigma per vehicle axis,
// correlated over tau (first-order Gauss-Markov), that grows in as the car slows, scaled by
// (1 - slipFade(s))^2 = (s0^2 / (s^2 + s0^2))^2 with the filter's own forward speed s and
// s0 = fade_speed (0: none at any speed): at speed the slip and roughness are the car's departure
// from the constraints, at rest this. (Squared so that it is gone at speed: the complement alone
// leaves 2.7 % of it at 12 m/s, which the slip layouts' tight R felt.) The NHC and the ZUPT see
// it as a measurement error: each adds it to its R, weighted for the interval between applied
// updates as white noise of the same low-frequency power, as the NHC does its slip (NhcConfig);
// at rest the updates are spaced by two correlation times (restSpacing). The wheels turn with its forward part,
// so the odometer measures it. Without it (sigma 0) a stopped car's constraints are exact,
// and no R > 0 is then consistent: an update of a measurement without error leaves the error
// r / (x + r) of its prior (x the prior variance, r the assumed R) and a NEES of that ratio.
struct IdleMotionConfig {
  double sigma = 0.0;       // [m/s] per vehicle axis (0: a stopped car stands still)
  double tau = 1.0;         // [s] (> 0)
  double fade_speed = 0.0;  // [m/s]
  // The variance of its velocity at forward speed s [m^2/s^2].
  double variance(double speed) const {
    if (!(fade_speed > 0.0) || !(sigma > 0.0)) return 0.0;
    const double c = 1.0 - slipFade(speed, fade_speed), a = sigma * c * c;
    return a * a;
  }
  // The white variance an update dt_u [s] after the last one weights it with: its variance times
  // max(1, 2 tau / dt_u), the process's zero-frequency power over dt_u (as NhcConfig's slip).
  double updateVariance(double speed, double dt_u) const {
    return variance(speed) * std::max(1.0, dt_u > 0.0 ? 2.0 * tau / dt_u : 1.0);
  }
  // At rest for the aids: the rocking holds more than half its variance (speed below 0.87
  // fade_speed), so it, not the slip, is the constraints' error.
  bool atRest(double speed) const { return sigma > 0.0 && variance(speed) > 0.5 * sigma * sigma; }
  // The updates dt_u [s] apart between applied ones at rest: ceil(2 tau / dt_u), two correlation
  // times, so that the applied ones see nearly independent rocking (the ZUPT's velocity rows, the
  // NHC's and the odometer's updates alike). Rounded with a relative tolerance: a log's rounded
  // stamps made 2 tau / dt_u = 20 into 21. 1 without rocking; at most 10^6.
  int restSpacing(double dt_u) const {
    if (!(sigma > 0.0) || !(tau > 0.0) || !(dt_u > 0.0)) return 1;
    const double n = std::ceil(2.0 * tau / dt_u * (1.0 - 1e-6));
    return n < 1.0 ? 1 : (n > 1e6 ? 1000000 : static_cast<int>(n));
  }
};

// The non-holonomic constraint (nhc.hpp: its frames and model). A car departs from it by the
// cornering slip slip_per_lateral_accel s a_lat (with the filter's own forward speed s and lateral
// acceleration a_lat = s omega_z), which every layout takes off the measurement as its known mean,
// and by random lateral and vertical velocities of sigma_lateral and sigma_vertical, each
// correlated over its tau, which are the noise.
// Updates every_samples apart (interval dt_u) then carry correlated errors; the update weights them
// as white noise of equal low-frequency power, R_u = sigma^2 max(1, 2 tau / dt_u) (a first-order
// Gauss-Markov process has PSD 2 sigma^2 tau at zero frequency, white samples dt_u apart R_u dt_u),
// so that ten updates a second carry no more information than the car's motion allows. The gate
// and the reported NIS use the marginal sigma^2, the innovation's own variance: a consistent filter
// gives E[NIS] = 2 at any update rate. Both fade with the filter's own forward speed as the
// truth's random slip does (fade_speed, slipFade below: a car at rest obeys the constraint
// exactly), down to residual_sigma^2.
struct NhcConfig {
  bool on = false;              // the harness's *_nhc estimators turn it on
  int every_samples = 5;        // IMU samples between updates (>= 1)
  double sigma_lateral = 0.1;   // 1-sigma lateral velocity of the constrained point [m/s]
  double sigma_vertical = 0.1;  // [m/s]
  double tau_lateral = 0.0;     // their correlation times [s] (0: white)
  double tau_vertical = 0.0;
  double slip_per_lateral_accel = 0.0;  // slip angle per lateral acceleration [rad per m/s^2]
  Eigen::Matrix3d R_vb = Eigen::Matrix3d::Identity();      // body to vehicle
  Eigen::Vector3d lever_arm_b = Eigen::Vector3d::Zero();   // IMU to the constrained point, body [m]
  double gate_chi2 = 18.4207;   // 0.9999 quantile of chi-square with 2 dof
  // The 17-state layout carries the random lateral and vertical velocity as Gauss-Markov states
  // (sigma_* above, correlation times state_tau_*): the process before its fade at walking speed,
  // stationary whatever the speed; the car's velocity carries it times s^2 / (s^2 + fade_speed^2),
  // s the filter's forward speed (0: no fade), as the truth's (sim/vehicle_motion.hpp), so the
  // NHC's H is -fade on those columns. The constraint is then exact for the modelled motion: the
  // cornering slip is taken off the measurement as its mean (with its Jacobian, nhc.cpp), and the
  // update's R is residual_sigma^2 plus the rate sample's noise through the cornering term.
  double state_tau_lateral = 1.0;   // [s] (> 0)
  double state_tau_vertical = 0.2;  // [s] (> 0)
  // The 19-state layout's second-order pairs: each velocity the output of two first-order lags in
  // series, 1 / ((1 + s tau_slow) (1 + s tau_fast)) (error_model.hpp), smooth as a car's slip is,
  // with the stationary sigma_* above; {tau_slow, tau_fast} [s], 0 < tau_fast < tau_slow / 1.05.
  Eigen::Vector2d pair_tau_lateral{0.87, 0.2};
  Eigen::Vector2d pair_tau_vertical{0.17, 0.04};
  // The pair's p = 1 / (tau_slow tau_fast) and s = (tau_slow + tau_fast) p of axis i (0 lateral, 1 vertical).
  double pairP(int i) const {
    const Eigen::Vector2d& t = i == 0 ? pair_tau_lateral : pair_tau_vertical;
    return 1.0 / (t(0) * t(1));
  }
  double pairS(int i) const {
    const Eigen::Vector2d& t = i == 0 ? pair_tau_lateral : pair_tau_vertical;
    return (t(0) + t(1)) * pairP(i);
  }
  // The stationary sigma of the pair's rate [m/s^2]: sigma sqrt(p).
  double pairRateSigma(int i) const { return (i == 0 ? sigma_lateral : sigma_vertical) * std::sqrt(pairP(i)); }
  double fade_speed = 0.0;       // [m/s]
  // The floor of R in both treatments [m/s]: the truth has no noise left there (a car at rest, or
  // the slip states' exact model), so it only keeps S conditioned. sim::filterConfigOf sets a tenth
  // of the velocity noise the accelerometer's white noise adds over one update interval (1 % of its
  // variance), small against what the filter's own velocity uncertainty grows between updates.
  double residual_sigma = 1e-3;
};

// Zero-velocity and zero-angular-rate updates at stops (zupt.hpp: the detector and the updates).
struct ZuptConfig {
  bool on = false;             // the harness's *_zupt estimators turn it on
  int window_samples = 25;     // the detector's window W (<= StopDetector::kMaxWindow); one verdict per window
  double threshold = 0.0;      // the SHOE statistic's threshold (zupt.hpp); 0: the chi-square rule there
  double false_alarm = 0.01;   // the rule's probability of calling a stationary window moving [-]
  double max_speed = 1.0;      // no update when the filter's own speed exceeds this [m/s] (see zupt.hpp)
  double sigma_velocity = 0.0; // ZUPT 1-sigma per axis [m/s]; 0: VRW sqrt(W dt), what the window's noise allows
};

// The wheel odometer (odometer.hpp: its frames and model): forward speed of the constrained point
// (the same vehicle frame and point as the NHC: nhc.R_vb, nhc.lever_arm_b) from the distance a
// wheel-pulse counter rolled over an interval, with the scale-factor state of the 16-state layout.
// The noise of a mean speed over an interval T is white: sigma_speed^2 T_nominal / T (the sensor's
// own speed noise, given for the nominal interval, faded at low speed as below) plus the counter's quantisation: the distance
// is counted in whole pulses at both ends, an error of quantum (u1 - u0), u uniform, whose
// variance quantum^2 / 6 over T^2 is the speed's. Adjacent intervals share an end and are
// negatively correlated (their sum telescopes); the windows below keep the updates apart so that
// this white R is exact (without them, window 0, the filter is conservative about averages).
struct OdometerConfig {
  bool on = false;              // the harness's ekf16_odo* estimators turn it on
  double sigma_speed = 0.02;    // white speed noise over nominal_interval [m/s], at speeds well above slip_fade_speed
  // The speed noise is tyre slip, which a car at rest does not have: scaled by s^2 / (s^2 + s0^2)
  // with the filter's own mean forward speed s over the interval and s0 this [m/s] (0: not scaled).
  double slip_fade_speed = 0.0;
  double nominal_interval = 0.1;  // [s]
  // Readings summed into one update over at least this span [s] (land_aids.hpp), the reading
  // after each window left out: adjacent updates then share no counted end, and the rounding is
  // white and exact. 0: each reading its own update, the rounding treated as white (conservative).
  double window = 0.0;
  double quantum = 0.0;         // distance per pulse [m] (0: no quantisation)
  double scale_sigma = 0.01;    // 1-sigma of the scale factor k [-] (a tyre's radius against its nominal)
  double scale_tau = 1e12;      // its correlation time [s] (large: a random constant)
  double min_interval = 1e-3;   // shorter intervals are refused [s]
  double max_interval = 2.0;    // longer ones too (a log's gap: the mean speed tells little) [s]
  double gate_chi2 = 15.1367;   // 0.9999 quantile of chi-square with 1 dof
};

struct FilterConfig {
  ErrorModel model = ErrorModel::kFull;
  ImuNoiseModel imu;
  // Multipliers of the process noise per group (tuning; 1 = the physical model).
  double q_scale_velocity = 1.0;
  double q_scale_attitude = 1.0;
  double q_scale_gyro = 1.0;
  double q_scale_accel = 1.0;
  // Multipliers of the receiver's reported variances.
  double r_scale_position = 1.0;
  double r_scale_velocity = 1.0;
  // Chi-square gates on the normalised innovation squared. Defaults are the 0.9999 quantiles
  // for 6 (position + velocity) and 3 (position only) degrees of freedom.
  double gate_chi2_pos_vel = 27.8563;
  double gate_chi2_pos = 21.1075;
  // A filter that has drifted outside its own covariance rejects every fix and never comes back.
  // When every fix for this long [s] has been rejected by the gate, the next rejected fix resets
  // the filter to it instead (PX4 ekf2 does the same after its no-aiding timeout): what the fix
  // observes is set from it, what it does not is inflated (the rule: Ekf::resetToFix in ekf.hpp).
  // 0 never resets.
  double gps_reset_after = 10.0;
  // Floors of the receiver's reported sigmas, applied before R is formed [m, m/s]; 0 disables.
  // Derivation: the filter compares a fix with its state at the current filter time, an IMU epoch
  // (updateGps), so it resolves a fix's time of validity to one IMU interval; unless the caller
  // splits the interval at the fix (replay/ does), the fix is valid anywhere within +-dt_imu / 2
  // of the epoch it is applied at: a uniform time error of sigma dt_imu / sqrt(12). Over it the
  // antenna moves v dt and its velocity changes a dt. With the paper's MEMS IMU at 50 Hz
  // (dt_imu = 20 ms, sigma 5.8 ms) and the land vehicles this filter is for (up to 30 m/s, the
  // highway scenario, and 0.5 g = 4.9 m/s^2 of braking or cornering):
  //   position 30 m/s x 5.8 ms = 0.17 m,   velocity 4.9 m/s^2 x 5.8 ms = 0.028 m/s.
  // The MEMS sensors add less over a 1 s fix interval (MPU-6050: VRW 400 ug/sqrt(Hz) gives
  // 3.9 mm/s and 2.3 mm), so these are the filter's own resolution: a fix that claims more (a
  // receiver's 2 cm RTK sigma) makes the gate reject disagreements the filter cannot resolve, and
  // the filter loses lock (tests/nav/test_lock_loss.cpp). A caller that splits IMU intervals at
  // the fix, or runs the IMU faster, may lower them.
  double gps_min_pos_sigma = 0.17;
  double gps_min_vel_sigma = 0.028;
  // The receiver's coloured position error, E, N, U [m] as a first-order Gauss-Markov process: the
  // state of the 18-, 24-, 27- and 33-state layouts. Those layouts take it out of R: each position variance
  // is the reported one minus sigma^2 (the white part), floored at gps_min_pos_sigma^2.
  GaussMarkov3 gps_pos_error{Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(60.0)};
  Eigen::Vector3d lever_arm_b = Eigen::Vector3d::Zero();  // GPS antenna from the IMU, body frame [m]
  InitialUncertainty p0;
  // Observability-constrained heading (0: off) [m/s^2]. On a straight at constant speed heading is
  // not observable: the only horizontal specific force is Coriolis and transport rate (2.2e-3 m/s^2
  // at 30 m/s and 30 deg N). The filter's own horizontal specific force R_lb f_b carries its tilt
  // and accelerometer-bias estimate errors, which GPS noise keeps at ~1e-2 m/s^2, and through the
  // heading column of -[f_l x] in F they make heading look observable where it is not (measured:
  // README, highway_1h). With this set, that column is used only where the horizontal specific force
  // exceeds three sigma of the error of R_lb f_b over the covariance interval dt (Ekf::propagatePending):
  //   min_accel^2 = heading_coupling_min_accel^2 + 9 (g^2 (P_EE + P_NN) + (VRW_x^2 + VRW_y^2) / dt),
  // this value being the accelerometer-bias part; the harness's ekf*_oc estimators set it to three
  // times the root-sum-square of the horizontal accelerometer-bias sigmas, the size of the error
  // levelling leaves in R_lb f_b. The tilt part is the filter's own tilt sigma: it is small with
  // GPS and grows without bound in an outage, where the bias part alone let a tilted R_lb f_b
  // switch the column on (tests/nav/test_heading_coupling.cpp). The invariant filter compares the
  // body-frame measurement, which no tilt error enters, with the first two parts.
  double heading_coupling_min_accel = 0.0;
  YawBankConfig yaw_bank;
  // The non-holonomic constraint (nhc.hpp) the harness's *_nhc estimators apply; off by default.
  NhcConfig nhc;
  // A stopped car's rocking on its suspension, which the NHC, ZUPT and odometer updates see (above).
  IdleMotionConfig idle;
  // Zero-velocity and zero-rate updates at stops (zupt.hpp) of the *_zupt estimators; off by default.
  ZuptConfig zupt;
  // The wheel odometer (odometer.hpp) of the ekf16_odo* estimators; off by default.
  OdometerConfig odometer;
  // The second-order term of the specific force in l (the velocity part of a truncated
  // second-order filter's mean correction, Gelb 1974 sec. 6.1; the harness's ekf*_so estimators).
  // With the attitude error eps (R_lb_hat = exp([eps x]) R_lb) and the accelerometer-bias residual
  // db (true minus estimate, db_l = R_lb db), the computed specific force R_lb_hat (f_b + db) is off
  // by [eps x] f_l + db_l (first order, in F) plus
  //   [eps x]^2 f_l / 2 + eps x db_l,
  // whose mean E = ((P_ee - tr(P_ee) I) f_l) / 2 + (the axial vector of P_e,db_l's antisymmetric
  // part) the first-order filter does not carry. Level, the first part is -g (P_EE + P_NN) / 2 up:
  // a tilt error alone leaks gravity and the vertical velocity drifts low (MPU-6050 gyro wander,
  // about 1 deg of tilt in a 60 s outage: -0.064 m/s; README). A tilt that levelling balanced with
  // the accelerometer bias (db_l = (-g eps_N, g eps_E)) gives the second part +g |eps|^2 with the
  // same P, so the two cancel to +g |eps|^2 / 2: the sign depends on what the tilt error is made
  // of, which only P's cross-covariance tells. With this on, the nominal velocity loses E dt at
  // every sample. The spread about the mean is not added to Q. Standard error models only
  // (initialise() refuses it with ErrorModel::kInvariant).
  bool second_order_tilt = false;
  // Covariance propagation interval in IMU samples: 1 propagates at every sample; n > 1 integrates
  // the mechanization at every sample but propagates P over n samples at once with the averaged
  // specific force (P is always brought up to date before a measurement update).
  int covariance_decimation = 1;
  // Covariance health (covariance_health.hpp): the ceiling of each state's sigma, and how many
  // steps (propagations and updates) apart the full check (symmetry, Cholesky) runs when the
  // cheap one (finiteness, diagonal) finds nothing.
  CovarianceCeilings covariance_ceilings;
  int covariance_full_check_interval = 50;
};

}  // namespace nav
