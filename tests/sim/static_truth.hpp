// Truth trajectories with constant increments, for sensor-model tests that need no CVODE drive:
// a vehicle at rest at the paper's start point (lat 30.093283 deg, h 101.4 m), or any constant body
// rate and specific force there. Body frame right-forward-up, l = ENU, SI units.
#pragma once

#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/nav_state.hpp"
#include "sim/truth.hpp"

namespace testtruth {

inline constexpr double kLat = 0.5252232, kLon = 0.5476144, kH = 101.4;  // the paper's start point [rad, rad, m]

// n samples of dt with constant omega_ib_b [rad/s] and f_ib_b [m/s^2], attitude q_lb (only the
// increments matter to the IMU model; the state is what the GPS model and the tests read).
inline sim::Trajectory constantIncrements(double dt, std::size_t n, const Eigen::Vector3d& w_b, const Eigen::Vector3d& f_b,
                                          const Eigen::Quaterniond& q_lb = Eigen::Quaterniond::Identity()) {
  std::vector<sim::TruthSample> s(n + 1);
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    s[k].state.t = t;
    s[k].state.lat = kLat;
    s[k].state.lon = kLon;
    s[k].state.h = kH;
    s[k].state.q_lb = q_lb;
    s[k].omega_ib_b = w_b;
    s[k].f_ib_b = f_b;
    s[k].imu.t = t;
    if (k > 0) s[k].imu = nav::incrementFromRates(t, dt, w_b, f_b);
  }
  return sim::Trajectory(dt, std::move(s));
}

// At rest for `duration` [s] with attitude att: the increments are the Earth rate and the reaction
// to normal gravity, resolved in the body frame.
inline sim::Trajectory staticTrajectory(double dt, double duration, const nav::EulerAngles& att = {0.0, 0.0, 0.0}) {
  const auto n = static_cast<std::size_t>(std::llround(duration / dt));
  const Eigen::Matrix3d R_lb = nav::rotationLbFromEuler(att);
  const Eigen::Vector3d omega_ib_b = R_lb.transpose() * nav::earth::omegaIeL(kLat);
  const Eigen::Vector3d f_ib_b = R_lb.transpose() * Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(kLat, kH).g);
  return constantIncrements(dt, n, omega_ib_b, f_ib_b, Eigen::Quaterniond(R_lb));
}

}  // namespace testtruth
