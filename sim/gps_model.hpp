// GPS receiver synthesis: position and velocity fixes of the antenna, one at a time.
//
// Fix j (j = 1, 2, ...) is valid at t_j = j / rate_hz and delivered at t_j + latency. Fixes whose
// time of validity falls in an outage window [start, start + duration) are not delivered, but the
// error processes (and the random streams, one draw set per epoch) advance through the outage, so
// fix j's errors do not depend on the outage list. The antenna is at the lever arm l_b (body):
//   position = truth + R_lb l_b (an ENU offset applied through nav::earth),
//   velocity = v_l + R_lb (omega_lb_b x l_b),   omega_lb_b = omega_ib_b - R_lb^T omega_il_l.
// Errors, in ENU [m, m/s]: white position (sigma_h, sigma_h, sigma_v), white velocity (vel_sigma per
// axis), a first-order Gauss-Markov position error (gm_sigma_h, gm_sigma_h, gm_sigma_v; gm_tau)
// discretised exactly over the GPS interval and started from its stationary distribution, and
// outliers: with probability outlier_rate per fix a horizontal offset of outlier_size in a
// uniformly random direction. Each fix reports the white and GM sigmas combined in quadrature,
// unless GpsConfig::reported_* override them. If t_j is not a trajectory sample time the truth is
// interpolated (linear in position, velocity and rate; slerp in attitude).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "nav/nav_state.hpp"
#include "sim/random.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace sim {

struct GpsMeasurement {
  nav::GpsFix fix;           // fix.t = time of validity
  double t_arrival = 0.0;    // fix.t + latency [s]
  bool outlier = false;
  Eigen::Vector3d pos_error_enu = Eigen::Vector3d::Zero();  // true antenna position error E, N, U [m]
  Eigen::Vector3d vel_error_enu = Eigen::Vector3d::Zero();  // true antenna velocity error [m/s]
};

class GpsSynthesizer {
 public:
  // The trajectory must outlive the synthesizer. Throws std::runtime_error for an invalid config.
  GpsSynthesizer(const GpsConfig& config, const Trajectory& trajectory, std::uint64_t seed, std::uint32_t trial);

  // The next delivered fix in time order; false once the drive is over.
  bool next(GpsMeasurement& out);

  // True antenna position (geodetic) and velocity at time t, error-free.
  struct Antenna {
    double lat, lon, h;
    Eigen::Vector3d v_l;
  };
  Antenna antennaTruth(double t) const;

  // The receiver's Gauss-Markov position error E, N, U [m] (the truth of a filter's GPS-error
  // states, nav::StateLayout<18>, <24>, <27>, <33>) at the last GPS epoch at or before t: the process is
  // defined at the epochs, delivered or in an outage. Valid for t up to the epoch of the last
  // fix next() returned (the synthesizer is always ahead of the filter that reads it).
  Eigen::Vector3d gaussMarkovErrorAt(double t) const;

 private:
  bool inOutage(double t) const;

  GpsConfig config_;
  const Trajectory* trajectory_;
  double interval_;
  std::uint64_t epoch_ = 0;   // last epoch processed
  std::uint64_t last_epoch_;  // last epoch within the drive
  double phi_;                // GM transition over one GPS interval
  Eigen::Array3d gm_sigma_, gm_drive_;
  Eigen::Array3d gm_ = Eigen::Array3d::Zero();
  std::vector<Eigen::Vector3d> gm_history_;  // gm_ at epochs 0 .. epoch_
  Eigen::Vector3d pos_std_, vel_std_;
  RandomStream white_pos_, white_vel_, gm_stream_, outlier_stream_;
};

}  // namespace sim
