// The nominal navigation state and the inputs of the flight code.
//
// NavState is the whole-state (not error-state) solution: geodetic position (lat, lon [rad],
// ellipsoidal h [m]), velocity v_l (east, north, up [m/s]) and attitude q_lb (body right-forward-up
// into l = ENU). ImuIncrement is one IMU sample as the flight code consumes it: the angle and
// velocity increments over the sample interval [t - dt, t], in the body frame. GpsFix is one
// receiver solution at the antenna, with the standard deviations the receiver reports.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace nav {

struct NavState {
  double t = 0.0;    // time of validity [s]
  double lat = 0.0;  // geodetic latitude [rad]
  double lon = 0.0;  // longitude [rad]
  double h = 0.0;    // ellipsoidal height [m]
  Eigen::Vector3d v_l = Eigen::Vector3d::Zero();                // velocity wrt Earth in l (E, N, U) [m/s]
  Eigen::Quaterniond q_lb = Eigen::Quaterniond::Identity();     // body -> l
};

struct ImuIncrement {
  double t = 0.0;   // end of the sample interval [s]
  double dt = 0.0;  // sample interval [s]
  Eigen::Vector3d dtheta_b = Eigen::Vector3d::Zero();  // integral of omega_ib_b over the interval [rad]
  Eigen::Vector3d dvel_b = Eigen::Vector3d::Zero();    // integral of f_ib_b over the interval [m/s]
};

// Helper for sensors that report rates: the sample is taken as the average rate over the
// interval, so the increments are exact for that definition (the MPU-6050's digital low-pass
// filter output read at a fixed rate is close to it).
inline ImuIncrement incrementFromRates(double t, double dt, const Eigen::Vector3d& omega_ib_b,
                                       const Eigen::Vector3d& f_ib_b) {
  return {t, dt, omega_ib_b * dt, f_ib_b * dt};
}

struct GpsFix {
  double t = 0.0;    // time of validity [s]
  double lat = 0.0;  // antenna latitude [rad]
  double lon = 0.0;  // antenna longitude [rad]
  double h = 0.0;    // antenna ellipsoidal height [m]
  Eigen::Vector3d v_l = Eigen::Vector3d::Zero();          // antenna velocity E, N, U [m/s]
  Eigen::Vector3d pos_std_enu = Eigen::Vector3d::Ones();  // 1-sigma E, N, U position [m]
  Eigen::Vector3d vel_std_enu = Eigen::Vector3d::Ones();  // 1-sigma E, N, U velocity [m/s]
  bool has_velocity = true;
};

}  // namespace nav
