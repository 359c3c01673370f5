// The test point several nav tests linearise at: a moving, tilted vehicle at the paper's latitude
// (so that every term of the full error model is non-zero), with its body rate and specific
// force, and Gauss-Markov correlation times that differ per axis.
#pragma once

#include <numbers>

#include "nav/attitude.hpp"
#include "nav/filter_config.hpp"
#include "nav/nav_state.hpp"

namespace testdata {

struct MovingVehicle {
  nav::NavState s;
  Eigen::Vector3d omega_ib_b{0.02, -0.05, 0.3};  // [rad/s]
  Eigen::Vector3d f_ib_b{0.7, 1.9, 9.6};         // [m/s^2]
  nav::ImuNoiseModel imu;                        // correlation times only; sigmas left to the test
};

inline MovingVehicle movingVehicle() {
  constexpr double kDeg = std::numbers::pi / 180.0;
  MovingVehicle p;
  p.s.lat = 30.09 * kDeg;
  p.s.lon = 31.37 * kDeg;
  p.s.h = 350.0;
  p.s.v_l = {12.0, -17.0, 0.8};
  p.s.q_lb = nav::quatLbFromEuler({4.0 * kDeg, -7.0 * kDeg, 215.0 * kDeg});
  p.imu.gyro_drift.tau = {300.0, 600.0, 900.0};
  p.imu.accel_bias.tau = {1000.0, 2000.0, 3000.0};
  return p;
}

}  // namespace testdata
