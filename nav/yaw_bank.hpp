// A bank of heading hypotheses for a start whose heading is unknown: a Gaussian sum over the
// azimuth, in the spirit of PX4's EKF-GSF yaw estimator, written in this filter's frames.
//
// Why. With a heading 150-180 deg off, the EKF's velocity residual depends on the heading error
// psi as 2 sin(psi / 2): its slope vanishes at 180 deg, so no linearised update leaves the flipped
// basin, and the filter shrinks its heading sigma there (measured on unknown_heading: 36-40 of 200
// trials never converge, for the standard and the invariant EKF alike; README). A single Gaussian
// cannot represent "anywhere on the circle"; a sum of K Gaussians, one per sector, can.
//
// Model. K hypotheses k = 0..K-1, each a 3-state EKF x_k = [v_E, v_N, beta_k] (l frame, ENU): the
// horizontal velocity and a heading offset beta_k from one shared attitude R_lb_s, so that
// hypothesis k's attitude is Rz(-beta_k) R_lb_s (Rz about l's up axis; heading clockwise from
// north, so its heading is psi_s + beta_k). The shared attitude is a strapdown solution started at
// the filter's levelled start and driven by the IMU increments compensated with the filter's
// current sensor estimates (as PX4 feeds its yaw estimator); its tilt is free-inertial over the
// bank's life (minutes), which the process noise carries. Tilt does not depend on heading, so one attitude serves every hypothesis. Per IMU sample
// the horizontal velocity increment of the shared solution, u = (R_lb_s dv_b)_h, rotated into
// hypothesis k, u_k = Rz(-beta_k) u, is added to its velocity:
//   v_k += u_k,   F = [[1, 0, u_k,N], [0, 1, -u_k,E], [0, 0, 1]]   (d(Rz(-beta) u)/d beta = (u_N, -u_E)).
// Per GPS velocity fix (antenna E, N) each hypothesis updates with the residual of its velocity
// plus the lever arm's velocity Rz(-beta_k) (R_lb_s (omega_ib_b x l_b))_h, and its weight is
// multiplied by the Gaussian likelihood of that residual, N(nu; 0, S_k). The composite heading is
// the weighted circular mean; its variance sum_k w_k (P_k,beta + wrap(psi_k - psi)^2) includes the
// spread of the hypotheses, so it is small only when the weight has gathered on agreeing ones.
//
// Process noise, per unit time, the documented rule (FilterConfig::yaw_bank):
//   velocity: VRW^2 + (g^2 sigma_tilt(t)^2 + sigma_ba,h^2) tau, with
//             sigma_tilt(t)^2 = sigma_tilt,0^2 + ARW_h^2 t + sigma_bg,h^2 t^2 the free-inertial tilt's
//             growth, and tau = 1 s: a constant acceleration error over the 1 s between velocity
//             fixes builds the velocity error (g sigma_tilt) tau, whose variance this matches;
//   beta:     ARW_z^2 + sigma_bg,z^2 tau, the shared heading's drift between fixes the same way;
// the sensor-bias sigmas are the filter's current ones (its P), so an uncalibrated gyro whose
// bias the filter has not yet learnt makes the hypotheses spread instead of resolve falsely.
// Horizontal Coriolis and transport rate are left out of the velocity (2 omega_ie v: 1e-3 m/s^2 at
// 10 m/s, 1 mm/s per fix interval against the receiver's 0.1 m/s).
//
// The bank is resolved when its composite sigma falls below converged_sigma after min_fixes
// velocity fixes; it gives up (timed out) after max_duration. Fixed size (kMaxModels), no heap, no
// exceptions, no I/O: flight code, run by Ekf (ekf.hpp) when FilterConfig::yaw_bank.models > 0.
#pragma once

#include <array>

#include <Eigen/Core>

#include "nav/filter_config.hpp"
#include "nav/mechanization.hpp"
#include "nav/nav_state.hpp"

namespace nav {

class YawBank {
 public:
  static constexpr int kMaxModels = 16;
  enum class State { kOff, kRunning, kResolved, kTimedOut };

  // Starts the bank at the filter's start s0 (its attitude gives the shared tilt and the first
  // hypothesis' heading; the others are spread evenly around the circle, each with the sector's
  // half width as its sigma) with the start velocity's E, N covariance and the start tilt's
  // variance [rad^2]. c.models outside [2, kMaxModels]: off.
  void start(const FilterConfig& c, const NavState& s0, const Eigen::Matrix2d& P_vel_en, double tilt_var);
  void stop() { state_ = State::kOff; }

  // One IMU sample, compensated with the filter's sensor estimates, and the variances of the
  // filter's gyro- and accelerometer-bias residuals per body axis [rad^2/s^2, m^2/s^4].
  void predict(const ImuIncrement& compensated, const Eigen::Vector3d& gyro_bias_var_b,
               const Eigen::Vector3d& accel_bias_var_b);

  // One GPS velocity fix: the antenna's E, N velocity and its covariance, referred to the current
  // IMU epoch by the caller, and the filter's current position and velocity (the shared solution
  // takes them: only its attitude is its own). Returns true when this fix resolves the bank.
  bool update(const Eigen::Vector2d& v_en, const Eigen::Matrix2d& R, const NavState& filter_now);

  State state() const { return state_; }
  bool running() const { return state_ == State::kRunning; }
  int models() const { return models_; }
  int fixes() const { return fixes_; }
  double resolvedTime() const { return t_end_; }  // [s]: when it was resolved or gave up
  // Composite heading, clockwise from north [rad, 0..2 pi), and its variance [rad^2].
  double heading() const;
  double headingVariance() const;
  // Hypothesis k: heading [rad], heading variance [rad^2], weight.
  double modelHeading(int k) const;
  double modelHeadingVariance(int k) const { return P_[k](2, 2); }
  double weight(int k) const;

 private:
  using Vec3 = Eigen::Vector3d;
  using Mat3 = Eigen::Matrix3d;
  double sharedHeading() const;

  State state_ = State::kOff;
  int models_ = 0;
  int min_fixes_ = 0;
  double converged_var_ = 0.0, max_duration_ = 0.0;
  Strapdown shared_;
  Vec3 lever_arm_b_ = Vec3::Zero();
  Vec3 omega_ib_b_ = Vec3::Zero();
  double tilt_var0_ = 0.0, arw_h2_ = 0.0, arw_z2_ = 0.0, q_vel_white_ = 0.0;
  double t0_ = 0.0, t_end_ = 0.0;
  int fixes_ = 0;
  std::array<Vec3, kMaxModels> x_{};       // [v_E m/s, v_N m/s, beta rad]
  std::array<Mat3, kMaxModels> P_{};
  std::array<double, kMaxModels> log_w_{};  // normalised: log sum exp = 0
};

}  // namespace nav
