// Shared fixtures of the nav tests: the MPU-6050 filter noise model (datasheet ARW and VRW, the
// profile's bias instability as Gauss-Markov sigmas) and a tilted vehicle at rest at the paper's
// position. SI units; l = ENU, body right-forward-up.
#pragma once

#include <numbers>

#include "nav/nav.hpp"

namespace testnav {

inline constexpr double kDeg = std::numbers::pi / 180.0;

inline nav::FilterConfig mpuConfig() {
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(0.005 * kDeg);       // 0.005 deg/s/sqrt(Hz), MPU-6050 datasheet
  cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);  // 400 ug/sqrt(Hz)
  cfg.imu.gyro_drift.sigma.setConstant(10.0 * kDeg / 3600.0);
  cfg.imu.gyro_drift.tau.setConstant(300.0);
  cfg.imu.accel_bias.sigma.setConstant(5e-3 * 9.80665);
  cfg.imu.accel_bias.tau.setConstant(1000.0);
  return cfg;
}

// The fix as valid at the filter's current time (test fixes built from a fixed state carry t = 0).
template <class Filter>
nav::GpsFix validNow(nav::GpsFix f, const Filter& ekf) {
  f.t = ekf.state().t;
  return f;
}

inline nav::NavState restState() {
  nav::NavState s;
  s.lat = 30.093283 * kDeg;
  s.lon = 31.376692 * kDeg;
  s.h = 101.4;
  s.q_lb = nav::quatLbFromEuler({1.0 * kDeg, -2.0 * kDeg, 30.0 * kDeg});
  return s;
}

}  // namespace testnav
