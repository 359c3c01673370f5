// Stops: a stance detector from the IMU alone, and the zero-velocity (ZUPT) and zero-angular-rate
// (ZARU) updates it triggers. A car at a light stands still: its velocity is zero, and its body
// turns only with the Earth, so the gyros then measure their own drift. ZUPT bounds the velocity
// error; ZARU makes the z-gyro drift observable, which no GPS fix does at rest, so the heading
// stops drifting with it.
//
// Detector (the SHOE statistic of Skog, Handel, Nilsson and Rantakokko 2010): over a window of W
// samples of compensated specific force f_k and rate w_k (body frame),
//   T = (1 / W) sum_k ( |f_k - g u|^2 / sigma_f^2 + |w_k|^2 / sigma_w^2 ),  u = mean(f) / |mean(f)|,
// g the normal gravity at the filter's position, sigma_f^2 = VRW^2 / dt per axis (the white noise of
// one sample), sigma_w^2 = ARW^2 / dt + sigma_drift^2 (the noise and the drift sigma the filter
// assumes: the compensated rate still carries that much at rest). A stationary window gives about
// chi-square(6 W) / W (the mean direction removes little), so the rule's threshold is its
// (1 - false_alarm) quantile over W, written in by the harness (sim::filterConfigOf). Windows do not
// overlap: one verdict per W samples.
// An IMU cannot tell standing still from cruising on a perfectly smooth straight (constant f = g,
// w = 0): a real car's motion vibrates, and the truth's road roughness (sim/scenario.hpp) does; the
// update is also refused while the filter's own speed exceeds max_speed, so a detector fooled at
// speed cannot zero a velocity the filter knows is not zero.
// Updates, when a window is stationary (innovations predicted minus measured, H in
// nav/error_state.hpp conventions):
//   ZUPT  dz = v_l,                                  H_dv = I,  R = sigma_velocity^2 I
//   ZARU  dz = mean(w_k) - R_lb^T omega_ie_l,        H_dw = I (+ H_eps = -R_lb^T [omega_ie_l x]),
//         R = ARW^2 / (W dt) I (the window mean's white noise); with scale-factor or g-sensitivity
//         states their columns diag(mean w) and e_i mean(f)_j, as for the drift. That noise is
//         the one the mechanization integrated over the window into the attitude error, so the
//         update carries their cross-covariance (zupt.cpp, nav::updateCorrelatedInnovation).
// Units SI. Flight code: fixed sizes, no heap, no exceptions.
#pragma once

#include <array>

#include <Eigen/Core>

#include "nav/ekf.hpp"

namespace nav {

class StopDetector {
 public:
  static constexpr int kMaxWindow = 100;
  // Adds the sample Ekf::predict has just taken (its compensated rate and specific force, from the
  // filter's history). Returns true when it closes a window; then stationary() and statistic() hold
  // that window's verdict. The rates are referred to the drift estimate at the window's end, so a
  // feedback inside the window does not bias its mean.
  template <int N>
  bool add(const Ekf<N>& ekf);
  bool stationary() const { return stationary_; }
  double statistic() const { return statistic_; }
  // The window's mean compensated rate and specific force (body) [rad/s, m/s^2] and its length [s].
  const Eigen::Vector3d& meanRate() const { return mean_w_; }
  const Eigen::Vector3d& meanForce() const { return mean_f_; }
  double duration() const { return window_duration_; }

 private:
  std::array<Eigen::Vector3d, kMaxWindow> f_{}, w_{};  // w_: compensated rate plus the drift estimate of its time
  int n_ = 0;
  double duration_ = 0.0;         // of the window being filled
  double window_duration_ = 0.0;  // of the last closed window
  bool stationary_ = false;
  double statistic_ = 0.0;
  Eigen::Vector3d mean_w_ = Eigen::Vector3d::Zero(), mean_f_ = Eigen::Vector3d::Zero();
};

struct ZuptUpdateReport {
  Status status = Status::kNotInitialised;
  double nis = 0.0;  // of the 6-row ZUPT + ZARU measurement, or the 3-row ZARU alone
  int dof = 0;
  bool accepted = false;
};

// The windows between zero-velocity rows at a stop: a stopped car's rocking (IdleMotionConfig) is
// one error over its correlation time, so a velocity row carries new information only about once
// per 2 tau. Applied every ceil(2 tau / T) windows of T seconds with the rocking's own variance as
// R, the rows' errors are nearly independent (correlation e^-2 = 0.14 or less) and the filter
// takes the information the process has; applied every window with R inflated to the same
// low-frequency power (the NHC's treatment of its slip) it takes the same information, but its
// velocity sits on errors it has already seen, and is pessimistic (README, land-vehicle aiding).
// 1 without rocking in the model. The zero-rate rows (white ARW) go with every window.
int zuptVelocityEvery(const IdleMotionConfig& idle, double window_duration);

// The ZUPT and ZARU of one stationary window (StopDetector), at the filter's current epoch; the
// zero-rate rows alone when velocity is false. The velocity rows' R is the rocking's variance,
// weighted for updates velocity_interval [s] apart (IdleMotionConfig::updateVariance), plus
// sigma_velocity. Refused (kRejectedByGate) when the filter's speed exceeds c.max_speed or the NIS
// its chi-square gate (gate_chi2_pos_vel, 6 dof; the zero-rate rows alone gate_chi2_pos, 3 dof).
template <int N>
ZuptUpdateReport updateZupt(Ekf<N>& ekf, const StopDetector& window, bool velocity = true, double velocity_interval = 0.0);

}  // namespace nav
