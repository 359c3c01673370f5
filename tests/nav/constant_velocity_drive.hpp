// A moving-vehicle truth for nav tests, built from closed-form rates: a level vehicle on a rhumb
// line at a constant east-north velocity at the paper's latitude, its position integrated with RK4
// at the IMU rate (50 Hz), and the increments of an IMU fixed to it from exact rates
// (omega_ib_b = R_bl omega_il_l, f_ib_b = R_bl ((2 omega_ie + omega_el) x v - g): no body rotation
// with respect to l, no acceleration), plus the white noise the filter is told of (fixed seeds).
// SI; l = ENU, body right-forward-up.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "nav/nav.hpp"
#include "tests/nav/mpu_filter.hpp"

namespace testdrive {

using testnav::kDeg;
inline constexpr double kImuDt = 0.02;  // 50 Hz

// The shared MPU-6050 noise model, its covariance propagated every 10 samples.
inline nav::FilterConfig mpuConfig() {
  nav::FilterConfig cfg = testnav::mpuConfig();
  cfg.covariance_decimation = 10;
  return cfg;
}

// The truth at every IMU epoch k * kImuDt, k = 0..n, and the noisy increments ending there.
struct Drive {
  std::vector<nav::NavState> truth;
  std::vector<nav::ImuIncrement> imu;  // imu[k] ends at truth[k] (imu[0] unused)
};

inline Drive constantVelocityDrive(double seconds, const Eigen::Vector3d& v_l, const nav::FilterConfig& cfg, unsigned seed) {
  nav::NavState s;
  s.lat = 30.093283 * kDeg;
  s.lon = 31.376692 * kDeg;
  s.h = 101.4;
  s.v_l = v_l;
  s.q_lb = nav::quatLbFromEuler({0.0, 0.0, std::atan2(v_l.x(), v_l.y())});
  const auto rDot = [&](double lat, double h) {
    const nav::earth::Radii r = nav::earth::radii(lat);
    return Eigen::Vector3d(v_l.y() / (r.M + h), v_l.x() / ((r.N + h) * std::cos(lat)), v_l.z());
  };
  const auto rates = [&](const nav::NavState& x, Eigen::Vector3d& w_b, Eigen::Vector3d& f_b) {
    const nav::earth::Radii r = nav::earth::radii(x.lat);
    const Eigen::Vector3d w_ie = nav::earth::omegaIeL(x.lat), w_el = nav::earth::omegaElL(x.lat, x.h, r, x.v_l);
    const Eigen::Matrix3d R_bl = x.q_lb.toRotationMatrix().transpose();
    w_b = R_bl * (w_ie + w_el);
    f_b = R_bl * ((2.0 * w_ie + w_el).cross(x.v_l) + Eigen::Vector3d(0, 0, nav::earth::normalGravity(x.lat, x.h).g));
  };
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  Drive d;
  const int n = static_cast<int>(std::lround(seconds / kImuDt));
  d.truth.push_back(s);
  d.imu.push_back({});
  for (int k = 1; k <= n; ++k) {
    // RK4 in (lat, lon, h); the attitude stays level along the velocity.
    const Eigen::Vector3d r0(s.lat, s.lon, s.h);
    const Eigen::Vector3d k1 = rDot(r0(0), r0(2));
    const Eigen::Vector3d k2 = rDot(r0(0) + 0.5 * kImuDt * k1(0), r0(2) + 0.5 * kImuDt * k1(2));
    const Eigen::Vector3d k3 = rDot(r0(0) + 0.5 * kImuDt * k2(0), r0(2) + 0.5 * kImuDt * k2(2));
    const Eigen::Vector3d k4 = rDot(r0(0) + kImuDt * k3(0), r0(2) + kImuDt * k3(2));
    nav::NavState mid = s;
    mid.lat = r0(0) + 0.5 * kImuDt * k2(0);
    mid.h = r0(2) + 0.5 * kImuDt * k2(2);
    const Eigen::Vector3d r1 = r0 + kImuDt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    s.t = k * kImuDt;
    s.lat = r1(0);
    s.lon = r1(1);
    s.h = r1(2);
    // The mean rate over the interval is the mid-interval rate to O(dt^2) of a rate that changes by
    // ~1e-10 rad/s per second here.
    Eigen::Vector3d w_b, f_b;
    rates(mid, w_b, f_b);
    nav::ImuIncrement inc = nav::incrementFromRates(s.t, kImuDt, w_b, f_b);
    for (int i = 0; i < 3; ++i) {
      inc.dtheta_b(i) += cfg.imu.gyro_arw(i) * std::sqrt(kImuDt) * nd(gen);
      inc.dvel_b(i) += cfg.imu.accel_vrw(i) * std::sqrt(kImuDt) * nd(gen);
    }
    d.truth.push_back(s);
    d.imu.push_back(inc);
  }
  return d;
}

// A fix of the antenna (no lever arm) at truth x displaced by the given east/north/up error [m].
inline nav::GpsFix fixOf(const nav::NavState& x, const Eigen::Vector3d& err_enu, const Eigen::Vector3d& pos_std,
                  bool with_velocity) {
  const nav::earth::Radii r = nav::earth::radii(x.lat);
  nav::GpsFix f;
  f.t = x.t;
  f.lat = x.lat + err_enu.y() / (r.M + x.h);
  f.lon = x.lon + err_enu.x() / ((r.N + x.h) * std::cos(x.lat));
  f.h = x.h + err_enu.z();
  f.v_l = x.v_l;
  f.pos_std_enu = pos_std;
  f.vel_std_enu = Eigen::Vector3d(0.1, 0.1, 0.1);
  f.has_velocity = with_velocity;
  return f;
}

}  // namespace testdrive
