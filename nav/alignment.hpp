// Initial alignment of a low-cost IMU, which cannot sense the Earth rate through its gyro noise
// and drift (MPU-6050: ~10 deg/h drift against a 13 deg/h horizontal Earth rate at 30 deg):
//   1. coarse levelling while stationary: the mean specific force is the reaction to gravity,
//      f_b = R_lb^T [0, 0, g], so pitch = atan2(f_y, sqrt(f_x^2 + f_z^2)), roll = atan2(-f_x, f_z)
//      (body right-forward-up). An accelerometer bias b tilts the solution by about b / g. Or roll
//      and pitch given (level_s = 0), with their stated sigma.
//   2. between the end of levelling and the start, the gyros carry the attitude; the rotation is
//      integrated against the local frame, not inertial space: at rest the gyros measure the
//      Earth's rate, which does not rotate the body against l. Either the static mean rate (Earth
//      rate + bias) is taken out as it goes (gyro_bias_from_static), or, since the azimuth and so
//      the Earth rate's direction in the levelled frame are unknown until the start, the rotation
//      of l over the wait, exp(-[omega_il x] dt) with omega_il = omega_ie + omega_el at the start
//      fix, is applied once the azimuth is known (iterated: it is a rotation of ~1e-4 rad).
//   3. azimuth from the GPS velocity once the speed passes a threshold (a car moves along its forward
//      axis: the course atan2(vE, vN) is the azimuth of the vehicle's forward axis, which is the
//      IMU's turned by the filter's mounting nhc.R_vb; a filter with the vehicle model (nhc.on)
//      adds the car's random lateral velocity at that speed to the heading's start variance,
//      startCovariance), or given by
//      the user (the IMU's own azimuth); then the start state at the fix (the
//      IMU at the antenna minus the lever arm, the fix carried to the current IMU time with its
//      velocity) and an initial covariance that describes the alignment's real error
//      (alignmentCovariance).
// Flight code: no heap, no exceptions.
#pragma once

#include <Eigen/Core>

#include "nav/attitude.hpp"
#include "nav/ekf.hpp"
#include "nav/nav_state.hpp"

namespace nav {

class StaticLeveller {
 public:
  void reset();
  void add(const ImuIncrement& imu);
  int samples() const { return n_; }
  double duration() const { return duration_; }
  Eigen::Vector3d meanSpecificForceB() const { return duration_ > 0.0 ? Eigen::Vector3d(sum_dvel_ / duration_) : Eigen::Vector3d::Zero(); }
  Eigen::Vector3d meanAngularRateB() const { return duration_ > 0.0 ? Eigen::Vector3d(sum_dtheta_ / duration_) : Eigen::Vector3d::Zero(); }

  // Pitch and roll from the mean specific force; the azimuth is left at `azimuth`.
  // kBadInput when nothing was accumulated or the mean specific force is not near 1 g.
  Status level(double azimuth, EulerAngles& out) const;

  // 1-sigma tilt error of level() [rad] for a residual accelerometer bias of accel_bias_sigma
  // [m/s^2] and white accelerometer noise accel_vrw [m/s/sqrt(s)] averaged over the period.
  double tiltSigma(double accel_bias_sigma, double accel_vrw) const;

 private:
  Eigen::Vector3d sum_dvel_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dtheta_ = Eigen::Vector3d::Zero();
  double duration_ = 0.0;
  int n_ = 0;
};

// Azimuth [rad] of a horizontal velocity; kBadInput below min_speed [m/s].
Status azimuthFromVelocity(const Eigen::Vector3d& v_l, double min_speed, double& azimuth);

// 1-sigma azimuth error [rad] of azimuthFromVelocity for a velocity noise of vel_sigma [m/s] per
// axis at the given horizontal speed [m/s].
double azimuthFromVelocitySigma(double speed, double vel_sigma);

// How the filter is started (SI; the harness fills it from its scenario or replay keys).
struct AlignmentSettings {
  double level_s = 60.0;         // static levelling period [s]; 0: roll and pitch given below
  double roll = 0.0, pitch = 0.0;  // [rad] given attitude at the log's start, used when level_s == 0
  double tilt_sigma = 0.0;       // 1-sigma of the given roll and pitch [rad]
  bool azimuth_given = false;    // false: the GPS course once faster than alignment_speed
  double azimuth_sigma = 0.0;    // 1-sigma of a given azimuth [rad]
  double alignment_speed = 2.0;  // [m/s]
  // Take the static mean rate minus the Earth's rate as the initial gyro-drift estimate, and the
  // whole static mean rate out of the attitude during the wait (levelling only).
  bool gyro_bias_from_static = false;
  // A fix without velocity: the start velocity. Unset (has_start_velocity false): such a fix
  // starts the filter only at rest, within 1 s of the end of the static levelling (velocity zero,
  // sigma start_velocity_sigma); a moving start needs it (or a fix with velocity).
  bool has_start_velocity = false;
  Eigen::Vector3d start_velocity_l = Eigen::Vector3d::Zero();  // [m/s] E, N, U
  Eigen::Vector3d start_velocity_sigma = Eigen::Vector3d::Constant(0.1);  // [m/s]
  // Initial 1-sigmas the user sets in place of what the alignment derives (E, N, U; zero: derived).
  Eigen::Vector3d p0_pos_enu = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d p0_vel_enu = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d p0_att_enu = Eigen::Vector3d::Zero();  // misalignment [rad]
};

// Why tryStart did not start.
enum class AlignWait {
  kNone = 0,        // started
  kLevelling,       // the levelling period is not over
  kNoVelocity,      // the fix has no velocity: no course, or no start velocity while moving
  kTooSlow,         // the fix's horizontal speed is below alignment_speed
  kBadFix,          // a non-finite fix
  kBadLevel,        // levelling failed (mean specific force not near 1 g: not at rest, or wrong units)
};
const char* toString(AlignWait w);

struct AlignedStart {
  NavState state;                            // the IMU at the start time
  Eigen::Matrix<double, 15, 15> P0;          // alignmentCovariance; ekf9 takes its top-left 9 x 9
  Eigen::Vector3d gyro_drift0_b = Eigen::Vector3d::Zero();  // initial gyro-drift estimate [rad/s]
  EulerAngles levelled{0.0, 0.0, 0.0};      // roll/pitch of the levelling (azimuth 0)
  double azimuth_sigma = 0.0;                // [rad] the given one, or the course's from the GPS error
  double course_speed = 0.0;                 // horizontal speed of the course's fix [m/s]; 0: azimuth given
  double wait_s = 0.0;                       // from the end of levelling to the start [s]
  // What the layouts with scale-factor or g-sensitivity states need to correlate those states with
  // the start (startCovariance): the errors that scale with the motion moved the attitude during
  // the wait and entered the levelling and the static mean rate too.
  Eigen::Matrix3d R_lb_level = Eigen::Matrix3d::Identity();  // the levelled attitude turned to the azimuth
  Eigen::Vector3d wait_dtheta_b = Eigen::Vector3d::Zero();   // sum of the rate increments over the wait [rad]
  Eigen::Vector3d wait_dvel_b = Eigen::Vector3d::Zero();     // sum of the velocity increments over the wait [m/s]
  Eigen::Vector3d f_static_b = Eigen::Vector3d::Zero();      // levelling's mean specific force [m/s^2]; 0: given
  Eigen::Vector3d omega_static_b = Eigen::Vector3d::Zero();  // static mean rate taken out [rad/s]; 0: none
  bool tilt_from_levelling = false;
};

// The initial covariance of an N-state filter (error_state.hpp layouts) from an aligned start: the
// alignment's covariance of the core (its top-left 9 x 9 for ekf9), the optional blocks from
// their configured sigmas (initialCovariance), and, for the layouts with the GPS-error block, the
// correlation the start fix gives them. The start position is the fix's, so its error holds the
// receiver's coloured error e at that time, while the GPS-error state (estimate 0 minus e) is -e:
// cov(position, GPS error) = -sigma_gps^2 per axis. Without it the filter takes the start offset
// for an error of its own and spends minutes (several times tau) unlearning it (position NEES 5
// against 3 for the first 200 s of paper_drive). Clamped to the position variance when a p0_pos
// smaller than sigma_gps was given, so P stays positive semidefinite.
// The layouts with gyro g-sensitivity G or scale-factor states: the start's errors also hold those
// errors, which the alignment's 15-state covariance leaves to the bias sigmas. Over the wait the
// gyros turned the attitude by R_lb (G int f dt + diag(int w dt) s_g) (R_lb held at its start value,
// as for the drift; the tilt only: the azimuth, given or the course, is the start's); a static mean rate
// taken as the drift holds G f_s + diag(w_s) s_g, which the drift state then carries with the
// opposite sign and the wait no longer sees; the levelling took the horizontal part of
// diag(f_s) s_a for gravity like the accelerometer bias. x_start = T x with T = I plus those
// columns, P0 -> T P0 T^T. Without it the tilt of the wait told the filter the drift alone
// (urban_outages_full_errors: x/y drift sigma 87-96 deg/h against an error of 330-380, the
// g-sensitivity's own 360 deg/h it never learnt). A user's p0_att rescales the alignment's part only.
template <int N>
Eigen::Matrix<double, N, N> startCovariance(const FilterConfig& cfg, const AlignedStart& st);

// The alignment as one small state machine the Monte Carlo and the replay share: IMU samples in
// (body frame, after the mounting), fixes offered, the start state and its covariance out.
class Aligner {
 public:
  // kBadInput for a negative or non-finite setting, or gyro_bias_from_static without levelling.
  // The filter configuration gives the levelling's noise, the lever arm and the sensor sigmas.
  Status configure(const AlignmentSettings& settings, const FilterConfig& filter);

  // One IMU sample before the start: levelling, then the attitude carried by the gyros.
  void addImu(const ImuIncrement& imu);

  bool levelled() const { return levelled_; }
  bool levellingFailed() const { return level_failed_; }
  const StaticLeveller& leveller() const { return leveller_; }
  double levelTime() const { return t_level_; }
  const EulerAngles& tilt() const { return tilt_; }

  // Offers a fix (at most one IMU sample old) at the current IMU time t_now. given_azimuth [rad]:
  // the forward axis' azimuth now, used when settings.azimuth_given. Returns kNone and fills
  // `start` when the filter can start from it, else why not.
  AlignWait tryStart(const GpsFix& fix, double t_now, double given_azimuth, AlignedStart& start) const;

 private:
  AlignmentSettings s_;
  FilterConfig cfg_;
  StaticLeveller leveller_;
  bool levelled_ = false, level_failed_ = false;
  EulerAngles tilt_{0.0, 0.0, 0.0};
  double t_level_ = 0.0, t_last_ = 0.0;
  double tilt_noise_sigma_ = 0.0;
  Eigen::Vector3d static_rate_b_ = Eigen::Vector3d::Zero();  // taken out during the wait
  Eigen::Quaterniond q_b0b_ = Eigen::Quaterniond::Identity();  // body rotation since levelling
  Eigen::Vector3d wait_dtheta_b_ = Eigen::Vector3d::Zero();     // increments summed since levelling
  Eigen::Vector3d wait_dvel_b_ = Eigen::Vector3d::Zero();
};

// The levelled attitude `tilt` followed by the body rotation since levelling q_b0b, turned about
// the vertical so that the body-frame direction forward_b (unit; the body's forward axis, or the
// vehicle's, R_vb^T e_y, for a course) points along `azimuth` [rad]; the local frame's own
// rotation omega_il_l over wait_s is taken out as well (see the file comment).
struct AzimuthAlignment {
  Eigen::Matrix3d R_lb_level;  // the levelled attitude turned to the azimuth
  Eigen::Quaterniond q_lb;     // the attitude now
};
AzimuthAlignment alignToAzimuth(const EulerAngles& tilt, const Eigen::Quaterniond& q_b0b, double azimuth,
                                const Eigen::Vector3d& forward_b,
                                const Eigen::Vector3d& omega_il_l = Eigen::Vector3d::Zero(), double wait_s = 0.0);

// The IMU's state at time t from a fix at the antenna: position minus the lever arm (body frame,
// rotated with q_lb), velocity v_l, attitude q_lb.
NavState imuStateAtFix(const GpsFix& fix, double t, const Eigen::Quaterniond& q_lb, const Eigen::Vector3d& lever_arm_b,
                       const Eigen::Vector3d& v_l);

// Initial 15-state covariance that describes the alignment's real error: position from the fix's
// reported sigmas, velocity from the fix's (or the given start velocity's) sigmas; tilt from
// levelling (the horizontal accelerometer bias seen as gravity, correlated with the
// accelerometer-bias state) plus the averaged accelerometer noise (tilt_noise_sigma [rad]), or the
// given roll/pitch sigma; azimuth_sigma [rad] of the given or GPS-course azimuth; and the attitude
// the gyros integrated over wait_s [s] between levelling and the start (correlated with the
// gyro-drift state). s is the start state, R_lb_at_levelling the levelled attitude.
Eigen::Matrix<double, 15, 15> alignmentCovariance(const FilterConfig& cfg, const NavState& s,
                                                  const Eigen::Matrix3d& R_lb_at_levelling, const GpsFix& fix,
                                                  const Eigen::Vector3d& vel_std_enu, double tilt_noise_sigma,
                                                  bool tilt_from_levelling, double azimuth_sigma, double wait_s,
                                                  bool azimuth_from_velocity);

}  // namespace nav
