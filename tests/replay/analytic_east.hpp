// An analytic truth for replay tests: a vehicle driving due east at constant speed and height on
// the rotating WGS-84 Earth, level, heading 90 deg. Everything is closed form, so the logs written
// from it are data the harness did not simulate:
//   position: lat and h constant, lon(t) = lon0 + v t / ((N + h) cos lat)
//   velocity: v_l = (v, 0, 0), constant in l; attitude R_lb constant (level, forward = east)
//   angular rate: the body turns with l, omega_lb = 0, so omega_ib = omega_il = omega_ie + omega_el
//   specific force: f_l = (2 omega_ie + omega_el) x v_l + (0, 0, gamma), normal gravity gamma
// Both rates are constant in the body frame, so the IMU's increments over any interval are the
// rates times dt exactly (no coning, no sculling in the sensor output; the mechanization's
// compensation terms then act on exact data). SI, l = ENU, body right-forward-up.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <Eigen/Core>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"

namespace testanalytic {

struct EastDrive {
  double lat = 30.0 * std::numbers::pi / 180.0;  // [rad]
  double lon0 = 31.0 * std::numbers::pi / 180.0;
  double h = 100.0;    // [m]
  double speed = 15.0;  // [m/s] due east
  Eigen::Matrix3d R_lb = nav::rotationLbFromEuler({0.0, 0.0, std::numbers::pi / 2.0});

  double lon(double t) const {
    const nav::earth::Radii r = nav::earth::radii(lat);
    return lon0 + speed * t / ((r.N + h) * std::cos(lat));
  }
  Eigen::Vector3d v_l() const { return {speed, 0.0, 0.0}; }
  Eigen::Vector3d omegaIlL() const {
    const nav::earth::Radii r = nav::earth::radii(lat);
    return nav::earth::omegaIeL(lat) + nav::earth::omegaElL(lat, h, r, v_l());
  }
  Eigen::Vector3d omegaIbB() const { return R_lb.transpose() * omegaIlL(); }
  Eigen::Vector3d fIbB() const {
    const nav::earth::Radii r = nav::earth::radii(lat);
    const Eigen::Vector3d w = 2.0 * nav::earth::omegaIeL(lat) + nav::earth::omegaElL(lat, h, r, v_l());
    const Eigen::Vector3d f_l = w.cross(v_l()) + Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(lat, h).g);
    return R_lb.transpose() * f_l;
  }
};

// i2Nav / KF-GINS text files of the drive, times sow0 + t: IMU increments at `imu_hz` in the
// forward-right-down axes those files use, GNSS fixes at 1 Hz (13 columns, with velocity and the
// given sigmas), and the truth as a `.nav` reference at 1 Hz. duration_s of data.
inline void writeI2navLogs(const EastDrive& d, const std::filesystem::path& dir, double sow0, double duration_s,
                           double imu_hz, double pos_sigma_m, double vel_sigma_mps) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  // Body right-forward-up to forward-right-down: (y, x, -z).
  const auto frd = [](const Eigen::Vector3d& v) { return Eigen::Vector3d(v.y(), v.x(), -v.z()); };
  const Eigen::Vector3d w = frd(d.omegaIbB()), f = frd(d.fIbB());
  const double dt = 1.0 / imu_hz;
  std::ofstream imu(dir / "imu.txt"), gnss(dir / "gnss.txt"), ref(dir / "truth.nav");
  char line[512];
  const auto n = static_cast<long>(std::llround(duration_s * imu_hz));
  for (long k = 1; k <= n; ++k) {
    std::snprintf(line, sizeof line, "%.6f %.17g %.17g %.17g %.17g %.17g %.17g\n", sow0 + static_cast<double>(k) * dt,
                  w.x() * dt, w.y() * dt, w.z() * dt, f.x() * dt, f.y() * dt, f.z() * dt);
    imu << line;
  }
  for (long s = 0; s <= static_cast<long>(duration_s); ++s) {
    const double t = static_cast<double>(s);
    std::snprintf(line, sizeof line, "%.6f %.12f %.12f %.6f %.4f %.4f %.4f %.6f %.6f %.6f %.4f %.4f %.4f\n", sow0 + t,
                  d.lat * kRadToDeg, d.lon(t) * kRadToDeg, d.h, pos_sigma_m, pos_sigma_m, pos_sigma_m, 0.0, d.speed, 0.0,
                  vel_sigma_mps, vel_sigma_mps, vel_sigma_mps);
    gnss << line;
    std::snprintf(line, sizeof line, "2000 %.6f %.12f %.12f %.6f %.6f %.6f %.6f 0 0 90\n", sow0 + t, d.lat * kRadToDeg,
                  d.lon(t) * kRadToDeg, d.h, 0.0, d.speed, 0.0);
    ref << line;
  }
}

}  // namespace testanalytic
