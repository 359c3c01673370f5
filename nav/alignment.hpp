// Initial alignment of a low-cost IMU, which cannot sense the Earth rate through its gyro noise
// and drift (MPU-6050: ~10 deg/h drift against a 13 deg/h horizontal Earth rate at 30 deg):
//   1. coarse levelling while stationary: the mean specific force is the reaction to gravity,
//      f_b = R_lb^T [0, 0, g], so pitch = atan2(f_y, sqrt(f_x^2 + f_z^2)), roll = atan2(-f_x, f_z)
//      (body right-forward-up). An accelerometer bias b tilts the solution by about b / g.
//   2. azimuth from the GPS velocity once the speed passes a threshold (a car moves along its forward
//      axis: azimuth = atan2(vE, vN)), or given by the user.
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

}  // namespace nav
