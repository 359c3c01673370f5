// Attitude helpers: skew matrices, rotation vectors, quaternions and the Euler angles of the
// paper's reference [1] (Noureldin et al. 2013) for l = ENU and body b = right-forward-up.
//
// R_lb maps body vectors into l. With pitch p (nose up positive), roll r (right side down
// positive) and azimuth A (clockwise from north, yaw y = -A):
//   R_lb = Rz(y) * Rx(p) * Ry(r),
// so the body forward axis in l is [sin A cos p, cos A cos p, sin p].
// Quaternions are Eigen's Hamilton quaternions; q_lb rotates b vectors into l.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace nav {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(),
       w.z(), 0.0, -w.x(),
       -w.y(), w.x(), 0.0;
  return S;
}

// Quaternion of the rotation vector phi [rad] (axis * angle), exact for any angle. The series
// branch keeps full precision for the micro-radian increments of one IMU sample.
inline Eigen::Quaterniond quatFromRotationVector(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  double c, s;  // cos(a/2), sin(a/2)/a
  if (a2 < 1e-8) {
    c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0;
    s = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0;
  } else {
    const double a = std::sqrt(a2);
    c = std::cos(0.5 * a);
    s = std::sin(0.5 * a) / a;
  }
  return Eigen::Quaterniond(c, s * phi.x(), s * phi.y(), s * phi.z());
}

// Rotation vector [rad] of a unit quaternion (inverse of quatFromRotationVector), angle in [0, pi].
inline Eigen::Vector3d rotationVectorFromQuat(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double sn = v.norm();
  if (sn < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(sn, q.w());
  return v * (angle / sn);
}

struct EulerAngles {
  double pitch;    // [rad], nose up positive, in [-pi/2, pi/2]
  double roll;     // [rad], right side down positive, in (-pi, pi]
  double azimuth;  // [rad], clockwise from north, in [0, 2 pi)
};

inline Eigen::Matrix3d rotationLbFromEuler(const EulerAngles& e) {
  const double y = -e.azimuth;
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

inline Eigen::Quaterniond quatLbFromEuler(const EulerAngles& e) {
  return Eigen::Quaterniond(rotationLbFromEuler(e)).normalized();
}

inline double wrapTwoPi(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

inline double wrapPi(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - std::numbers::pi;
}

inline EulerAngles eulerFromRotationLb(const Eigen::Matrix3d& R_lb) {
  EulerAngles e;
  e.pitch = std::asin(std::clamp(R_lb(2, 1), -1.0, 1.0));
  e.roll = std::atan2(-R_lb(2, 0), R_lb(2, 2));
  e.azimuth = wrapTwoPi(-std::atan2(-R_lb(0, 1), R_lb(1, 1)));
  return e;
}

// l-frame misalignment of an estimated attitude against the true one: the small rotation eps with
// R_lb_est = exp([eps x]) * R_lb_true. This is the attitude error state of the filter
// (error_state.hpp); its components are the east, north and up tilt errors the paper labels
// pitch, roll and azimuth errors.
inline Eigen::Vector3d attitudeErrorL(const Eigen::Quaterniond& q_lb_est, const Eigen::Quaterniond& q_lb_true) {
  return rotationVectorFromQuat(q_lb_est * q_lb_true.conjugate());
}

}  // namespace nav
