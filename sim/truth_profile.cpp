#include "sim/truth_profile.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sim::detail {

namespace {

// Breakpoints closer than this are one event: CVODE cannot integrate over a vanishing interval,
// and the commands are continuous (C1) across a boundary, so a 1 ns shift is immaterial.
constexpr double kTimeEps = 1e-9;  // [s]

const char* kindName(Segment::Kind k) {
  switch (k) {
    case Segment::Kind::Accelerate: return "accelerate";
    case Segment::Kind::Cruise: return "cruise";
    case Segment::Kind::Turn: return "turn";
    case Segment::Kind::Climb: return "climb";
    case Segment::Kind::Brake: return "brake";
    case Segment::Kind::Wait: return "wait";
  }
  return "?";
}

// A trapezoidal pulse of the channel's level from 0 to +-peak and back, with raised-cosine
// ramps of ramp_time, whose integral is `area` (a speed change or a heading change). If the
// area is too small to reach `peak`, the pulse is two ramps with a lower peak. Returns its duration.
double appendPulse(RampChannel& ch, double area, double peak, double ramp_time) {
  const double sign = area > 0.0 ? 1.0 : -1.0;
  double hold = std::abs(area) / peak - ramp_time;  // each raised-cosine ramp contributes peak * ramp_time / 2
  if (hold < kTimeEps) {
    hold = 0.0;
    peak = std::abs(area) / ramp_time;
  }
  ch.append(ramp_time, sign * peak);
  if (hold > 0.0) ch.append(hold, sign * peak);
  ch.append(ramp_time, 0.0);
  return 2.0 * ramp_time + hold;
}

}  // namespace

// The vehicle's axes in l for R_lv = Rz(-A) Rx(p): forward u, right r, up n, and their partial
// derivatives in A and p (r does not depend on p).
Eigen::Vector3d Kinematics::velocityL() const {
  const double sa = std::sin(azimuth), ca = std::cos(azimuth), sp = std::sin(pitch), cp = std::cos(pitch);
  const Eigen::Vector3d u(sa * cp, ca * cp, sp), r(ca, -sa, 0.0), n(-sa * sp, -ca * sp, cp);
  return speed * u + lateral * r + vertical * n;
}

Eigen::Vector3d Kinematics::accelerationL() const {
  const double sa = std::sin(azimuth), ca = std::cos(azimuth), sp = std::sin(pitch), cp = std::cos(pitch);
  const Eigen::Vector3d u(sa * cp, ca * cp, sp);
  const Eigen::Vector3d du_dA(ca * cp, -sa * cp, 0.0);
  const Eigen::Vector3d du_dp(-sa * sp, -ca * sp, cp);
  const Eigen::Vector3d r(ca, -sa, 0.0), dr_dA(-sa, -ca, 0.0);
  const Eigen::Vector3d n(-sa * sp, -ca * sp, cp), dn_dA(-ca * sp, sa * sp, 0.0), dn_dp(-sa * cp, -ca * cp, -sp);
  return accel * u + speed * (azimuth_rate * du_dA + pitch_rate * du_dp) + lateral_rate * r +
         lateral * azimuth_rate * dr_dA + vertical_rate * n + vertical * (azimuth_rate * dn_dA + pitch_rate * dn_dp);
}

Eigen::Vector3d Kinematics::omegaLbB() const {
  // R_lb = Rz(-A) Rx(p) (zero roll): R_lb^T R_lb' = [ex x] p' - [(Rx(p)^T ez) x] A'.
  return {pitch_rate, -azimuth_rate * std::sin(pitch), -azimuth_rate * std::cos(pitch)};
}

void RampChannel::append(double duration, double level) {
  pieces_.push_back({t_end_, t_end_ + duration, level_end_, level, integral_end_});
  // Each raised-cosine transition integrates to the mean of its two levels times its duration.
  integral_end_ += 0.5 * (level_end_ + level) * duration;
  t_end_ += duration;
  level_end_ = level;
}

void RampChannel::appendBoundaries(std::vector<double>& out) const {
  for (const Piece& p : pieces_) out.push_back(p.t0);
  out.push_back(t_end_);
}

RampChannel::Value RampChannel::at(double t) const {
  if (pieces_.empty() || t >= t_end_) return {level_end_, 0.0, integral_end_ + level_end_ * (t - t_end_)};
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), t, [](double x, const Piece& p) { return x < p.t0; });
  const Piece& p = it == pieces_.begin() ? pieces_.front() : *(it - 1);
  const double dt = t - p.t0;
  const double dr = p.r1 - p.r0;
  if (dr == 0.0) return {p.r0, 0.0, p.base + p.r0 * dt};
  const double T = p.t1 - p.t0;
  const double x = std::numbers::pi * dt / T;
  const double S = 0.5 * (1.0 - std::cos(x));
  const double dS = 0.5 * std::numbers::pi * std::sin(x) / T;
  const double intS = 0.5 * dt - 0.5 * T * std::sin(x) / std::numbers::pi;
  return {p.r0 + dr * S, dr * dS, p.base + p.r0 * dt + dr * intS};
}

MotionProfile::MotionProfile(const Scenario& sc) : slip_per_lateral_accel_(sc.vehicle.slip_per_lateral_accel) {
  const std::string where = sc.source_path.empty() ? "scenario '" + sc.name + "'" : sc.source_path;
  auto failKey = [&](const std::string& key, const std::string& msg) {
    throw std::runtime_error(where + ": " + key + ": " + msg);
  };
  auto fail = [&](const Segment& seg, const std::string& msg) {
    throw std::runtime_error(where + ":" + std::to_string(seg.yaml_line) + ": " + kindName(seg.kind) +
                             " segment: " + msg);
  };

  if (!std::isfinite(sc.alignment_duration) || sc.alignment_duration < 0.0)
    failKey("alignment_duration", "must be a finite duration >= 0");
  if (!std::isfinite(sc.start.azimuth)) failKey("start.azimuth", "must be finite");
  azimuth0_ = sc.start.azimuth;

  auto holdAll = [&](double d) {
    accel_.append(d, 0.0);
    azimuth_rate_.append(d, 0.0);
    pitch_.append(d, 0.0);
  };
  if (sc.alignment_duration > 0.0) holdAll(sc.alignment_duration);

  // Speeds below this count as standing still [m/s].
  constexpr double kSpeedEps = 1e-9;
  double speed = speed0_;
  double azimuth = azimuth0_;
  for (const Segment& seg : sc.segments) {
    const double t0 = accel_.endTime();
    const double jt = seg.jerk_time;
    if (!std::isfinite(jt) || jt <= 0.0) fail(seg, "jerk_time must be > 0 (a step command has unbounded jerk)");
    const bool moving = speed > kSpeedEps;
    switch (seg.kind) {
      case Segment::Kind::Accelerate: {
        if (!std::isfinite(seg.speed) || seg.speed < 0.0) fail(seg, "speed must be finite and >= 0");
        if (!std::isfinite(seg.accel) || seg.accel <= 0.0) fail(seg, "accel must be > 0");
        if (std::abs(seg.speed - speed) <= kSpeedEps)
          fail(seg, "accelerate to the current speed (" + std::to_string(speed) + " m/s)");
        const double d = appendPulse(accel_, seg.speed - speed, seg.accel, jt);
        azimuth_rate_.append(d, 0.0);
        pitch_.append(d, 0.0);
        speed = seg.speed;
        accel_.snapIntegral(speed - speed0_);
        break;
      }
      case Segment::Kind::Brake: {
        if (!moving) fail(seg, "brake when stopped");
        if (!std::isfinite(seg.accel) || seg.accel <= 0.0) fail(seg, "accel must be > 0");
        const double d = appendPulse(accel_, -speed, seg.accel, jt);
        azimuth_rate_.append(d, 0.0);
        pitch_.append(d, 0.0);
        speed = 0.0;
        accel_.snapIntegral(speed - speed0_);
        break;
      }
      case Segment::Kind::Cruise:
        if (!std::isfinite(seg.duration) || seg.duration <= 0.0) fail(seg, "duration must be > 0");
        holdAll(seg.duration);
        break;
      case Segment::Kind::Wait:
        if (!std::isfinite(seg.duration) || seg.duration <= 0.0) fail(seg, "duration must be > 0");
        if (moving) fail(seg, "wait while moving at " + std::to_string(speed) + " m/s (brake first)");
        holdAll(seg.duration);
        break;
      case Segment::Kind::Turn: {
        if (!moving) fail(seg, "turn with zero speed (a car without sideslip cannot turn in place)");
        if (!std::isfinite(seg.turn_angle) || seg.turn_angle == 0.0) fail(seg, "turn angle must be finite and non-zero");
        const bool has_rate = seg.turn_rate != 0.0, has_radius = seg.turn_radius != 0.0;
        if (has_rate == has_radius) fail(seg, "give exactly one of turn rate and turn radius");
        if (has_rate && !(std::isfinite(seg.turn_rate) && seg.turn_rate > 0.0)) fail(seg, "turn rate must be > 0");
        if (has_radius && !(std::isfinite(seg.turn_radius) && seg.turn_radius > 0.0))
          fail(seg, "turn radius must be > 0");
        const double rate = has_rate ? seg.turn_rate : speed / seg.turn_radius;
        const double d = appendPulse(azimuth_rate_, seg.turn_angle, rate, jt);
        accel_.append(d, 0.0);
        pitch_.append(d, 0.0);
        azimuth += seg.turn_angle;
        azimuth_rate_.snapIntegral(azimuth - azimuth0_);
        break;
      }
      case Segment::Kind::Climb: {
        if (!moving) fail(seg, "climb at rest");
        if (!std::isfinite(seg.grade)) fail(seg, "grade must be finite");
        if (!std::isfinite(seg.duration) || seg.duration < 2.0 * jt)
          fail(seg, "duration must be at least 2 * jerk_time to ramp the grade in and out");
        const double p = std::atan(seg.grade);
        pitch_.append(jt, p);
        if (seg.duration - 2.0 * jt > kTimeEps) pitch_.append(seg.duration - 2.0 * jt, p);
        pitch_.append(jt, 0.0);
        accel_.append(seg.duration, 0.0);
        azimuth_rate_.append(seg.duration, 0.0);
        break;
      }
    }
    spans_.push_back({t0, accel_.endTime()});
  }
  t_end_ = accel_.endTime();

  breakpoints_.clear();
  for (const RampChannel* ch : {&accel_, &azimuth_rate_, &pitch_}) ch->appendBoundaries(breakpoints_);
  std::sort(breakpoints_.begin(), breakpoints_.end());
  breakpoints_.erase(std::unique(breakpoints_.begin(), breakpoints_.end(),
                                 [](double a, double b) { return b - a < kTimeEps; }),
                     breakpoints_.end());
}

Kinematics MotionProfile::at(double t) const {
  const RampChannel::Value a = accel_.at(t), w = azimuth_rate_.at(t), p = pitch_.at(t);
  Kinematics k;
  k.speed = speed0_ + a.integral;
  k.accel = a.value;
  k.azimuth = azimuth0_ + w.integral;
  k.azimuth_rate = w.value;
  k.pitch = p.value;
  k.pitch_rate = p.rate;
  // The cornering slip (sim/scenario.hpp): slip angle -K a_lat with a_lat = s A', so
  // v_lat = -K s^2 A'. The random slip and roughness differ per trial (sim/vehicle_motion.hpp).
  const double K = slip_per_lateral_accel_;
  k.lateral = -K * k.speed * k.speed * w.value;
  k.lateral_rate = -K * (2.0 * k.speed * k.accel * w.value + k.speed * k.speed * w.rate);
  return k;
}

}  // namespace sim::detail
