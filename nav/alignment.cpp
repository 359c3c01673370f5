#include "nav/alignment.hpp"

#include <cmath>

#include "nav/earth.hpp"

namespace nav {

void StaticLeveller::reset() { *this = StaticLeveller(); }

void StaticLeveller::add(const ImuIncrement& imu) {
  sum_dvel_ += imu.dvel_b;
  sum_dtheta_ += imu.dtheta_b;
  duration_ += imu.dt;
  ++n_;
}

Status StaticLeveller::level(double azimuth, EulerAngles& out) const {
  if (n_ == 0 || !(duration_ > 0.0)) return Status::kBadInput;
  const Eigen::Vector3d f = meanSpecificForceB();
  const double g = f.norm();
  // A mean far from 1 g means the vehicle was not at rest (or the units are wrong).
  if (!std::isfinite(g) || g < 0.8 * earth::kGammaE || g > 1.2 * earth::kGammaP) return Status::kBadInput;
  out.pitch = std::atan2(f.y(), std::sqrt(f.x() * f.x() + f.z() * f.z()));
  out.roll = std::atan2(-f.x(), f.z());
  out.azimuth = wrapTwoPi(azimuth);
  return Status::kOk;
}

double StaticLeveller::tiltSigma(double accel_bias_sigma, double accel_vrw) const {
  const double noise = duration_ > 0.0 ? accel_vrw / std::sqrt(duration_) : 0.0;
  return std::sqrt(accel_bias_sigma * accel_bias_sigma + noise * noise) / earth::kGammaE;
}

Status azimuthFromVelocity(const Eigen::Vector3d& v_l, double min_speed, double& azimuth) {
  const double speed = std::hypot(v_l.x(), v_l.y());
  if (!std::isfinite(speed) || speed < min_speed || speed <= 0.0) return Status::kBadInput;
  azimuth = wrapTwoPi(std::atan2(v_l.x(), v_l.y()));
  return Status::kOk;
}

double azimuthFromVelocitySigma(double speed, double vel_sigma) { return vel_sigma / speed; }

}  // namespace nav
