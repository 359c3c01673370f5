// Commanded car motion of a scenario (private to the truth generator; tests read it too).
//
// Models a car with zero roll: speed s along the vehicle's forward axis, azimuth A (clockwise from
// local north) and pitch p (road grade angle), so without slip v_l = s [sinA cosp, cosA cosp, sinp].
// The scenario's cornering slip adds a lateral velocity in the vehicle frame (sim/scenario.hpp),
// v_l = R_lv [v_lat, s, v_up] (v_up here zero; the random slip and roughness of each trial come on
// top, sim/vehicle_motion.hpp); it does not turn the vehicle, whose attitude stays (A, p, 0).
// The scenario's segments become three command channels: longitudinal acceleration a(t) = s',
// azimuth rate A'(t) and pitch p(t). Every change of a command is a raised-cosine transition over
// the segment's jerk_time, so the commands are C1 and the jerk (a', A'', p'') stays bounded.
// Frames: l = east-north-up, body = right-forward-up. Units SI; t in seconds from the scenario start.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sim/scenario.hpp"

namespace sim::detail {

// Commanded kinematics at one instant.
struct Kinematics {
  double speed = 0.0;         // s [m/s]
  double accel = 0.0;         // s' [m/s^2]
  double azimuth = 0.0;       // A [rad], not wrapped
  double azimuth_rate = 0.0;  // A' [rad/s]
  double pitch = 0.0;         // p [rad]
  double pitch_rate = 0.0;    // p' [rad/s]
  double lateral = 0.0;       // v_lat, vehicle-frame right [m/s]
  double lateral_rate = 0.0;  // v_lat' [m/s^2]
  double vertical = 0.0;      // v_up, vehicle-frame up [m/s]
  double vertical_rate = 0.0; // v_up' [m/s^2]

  Eigen::Vector3d velocityL() const;      // v_l [m/s]
  Eigen::Vector3d accelerationL() const;  // dv_l/dt [m/s^2] (the l-frame derivative, Earth terms excluded)
  Eigen::Vector3d omegaLbB() const;       // body rate with respect to l from the Euler rates [rad/s]
};

// One command: a sequence of pieces, each a constant or a raised-cosine transition between two
// levels, with its running integral in closed form.
class RampChannel {
 public:
  struct Value {
    double value;     // r(t)
    double rate;      // r'(t)
    double integral;  // integral of r from 0 to t
  };

  // Appends [end, end + duration]: a raised-cosine transition from the current level to `level`
  // (a constant if they are equal).
  void append(double duration, double level);
  // Overrides the running integral at the current end (removes the rounding of the summed pieces,
  // so a car that braked to a stop has exactly zero speed).
  void snapIntegral(double value) { integral_end_ = value; }
  Value at(double t) const;
  double endTime() const { return t_end_; }
  double level() const { return level_end_; }
  // Appends the start of every piece and the end of the last one.
  void appendBoundaries(std::vector<double>& out) const;

 private:
  struct Piece {
    double t0, t1, r0, r1, base;
  };
  std::vector<Piece> pieces_;
  double t_end_ = 0.0, level_end_ = 0.0, integral_end_ = 0.0;
};

class MotionProfile {
 public:
  struct Span {
    double t0, t1;  // [s]
  };

  // Validates the segments; throws std::runtime_error naming scenario.source_path and the
  // segment's yaml_line for an impossible one (turn or climb at rest, brake when stopped, ...).
  explicit MotionProfile(const Scenario& scenario);

  Kinematics at(double t) const;
  double endTime() const { return t_end_; }
  // Sorted, distinct times where a command's derivative of some order jumps (piece boundaries).
  const std::vector<double>& breakpoints() const { return breakpoints_; }
  // Time span of each scenario segment, in the order of scenario.segments.
  const std::vector<Span>& segmentSpans() const { return spans_; }

 private:
  RampChannel accel_, azimuth_rate_, pitch_;
  double slip_per_lateral_accel_ = 0.0;  // VehicleConfig::slip_per_lateral_accel [rad per m/s^2]
  double speed0_ = 0.0, azimuth0_ = 0.0;
  double t_end_ = 0.0;
  std::vector<double> breakpoints_;
  std::vector<Span> spans_;
};

}  // namespace sim::detail
