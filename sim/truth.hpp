// Truth trajectory: the vehicle's motion over the WGS-84 ellipsoid with Earth rotation,
// integrated once per scenario with SUNDIALS CVODE and shared read-only by every trial.
//
// Frames: l = east-north-up at the vehicle, body = right-forward-up: the IMU's body axes (after the
// known imu.mounting_rpy), which are the vehicle frame v turned by the scenario's
// vehicle.mounting_error_deg (R_vb; identity without one). The samples are at the IMU
// rate: sample k holds the state at t_k = k * dt and the exact angle and velocity increments of
// the ideal (error-free) IMU over (t_{k-1}, t_k], in the body frame (sample 0 has zero increments).
// Specific force and angular rate are the physical ones: gravity (normal gravity), Coriolis,
// transport rate and Earth rate are all in them.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "nav/nav_state.hpp"
#include "sim/scenario.hpp"

namespace sim {

struct TruthSample {
  nav::NavState state;        // true position, velocity, attitude at t_k
  nav::ImuIncrement imu;      // exact increments over (t_{k-1}, t_k], body frame
  Eigen::Vector3d omega_ib_b = Eigen::Vector3d::Zero();  // instantaneous angular rate at t_k [rad/s]
  Eigen::Vector3d f_ib_b = Eigen::Vector3d::Zero();      // instantaneous specific force at t_k [m/s^2]
};

class Trajectory {
 public:
  Trajectory() = default;
  Trajectory(double dt, std::vector<TruthSample> samples, const Eigen::Matrix3d& R_vb = Eigen::Matrix3d::Identity())
      : dt_(dt), samples_(std::move(samples)), R_vb_(R_vb) {}
  double dt() const { return dt_; }
  double duration() const { return samples_.empty() ? 0.0 : samples_.back().state.t; }
  std::size_t size() const { return samples_.size(); }
  const TruthSample& operator[](std::size_t k) const { return samples_[k]; }
  const std::vector<TruthSample>& samples() const { return samples_; }
  // Body (IMU) to vehicle frame: v_v = R_vb v_b.
  const Eigen::Matrix3d& R_vb() const { return R_vb_; }
  // Sample k's velocity in the vehicle frame (right, forward, up) [m/s].
  Eigen::Vector3d velocityVehicle(std::size_t k) const {
    const nav::NavState& s = samples_[k].state;
    return R_vb_ * (s.q_lb.conjugate() * s.v_l);
  }

 private:
  double dt_ = 0.0;
  std::vector<TruthSample> samples_;
  Eigen::Matrix3d R_vb_ = Eigen::Matrix3d::Identity();
};

// Integrates the scenario's drive. Throws std::runtime_error naming the scenario file if CVODE fails.
Trajectory generateTruth(const Scenario& scenario);

}  // namespace sim
