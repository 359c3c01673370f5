#include "sim/gps_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <source_location>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "nav/earth.hpp"

namespace sim {
namespace {

[[noreturn]] void fail(const std::string& msg, std::source_location loc = std::source_location::current()) {
  throw std::runtime_error(std::string(loc.file_name()) + ":" + std::to_string(loc.line()) + ": " + msg);
}

void requireNonNegative(double v, const char* field, std::source_location loc = std::source_location::current()) {
  if (!(v >= 0.0)) fail(std::string("gps.") + field + " must be >= 0 (is " + std::to_string(v) + ")", loc);
}

}  // namespace

GpsSynthesizer::GpsSynthesizer(const GpsConfig& config, const Trajectory& trajectory, std::uint64_t seed,
                               std::uint32_t trial)
    : config_(config),
      trajectory_(&trajectory),
      white_pos_(seed, trial, NoiseSource::GpsWhitePosition),
      white_vel_(seed, trial, NoiseSource::GpsWhiteVelocity),
      gm_stream_(seed, trial, NoiseSource::GpsGaussMarkov),
      outlier_stream_(seed, trial, NoiseSource::GpsOutlier) {
  if (!(config.rate_hz > 0.0)) fail("gps.rate_hz must be > 0");
  requireNonNegative(config.pos_sigma_h, "pos_sigma_h");
  requireNonNegative(config.pos_sigma_v, "pos_sigma_v");
  requireNonNegative(config.vel_sigma, "vel_sigma");
  requireNonNegative(config.gm_sigma_h, "gm_sigma_h");
  requireNonNegative(config.gm_sigma_v, "gm_sigma_v");
  requireNonNegative(config.latency, "latency");
  requireNonNegative(config.outlier_size, "outlier_size");
  if (!(config.outlier_rate >= 0.0 && config.outlier_rate <= 1.0)) fail("gps.outlier_rate must be in [0, 1]");
  if ((config.gm_sigma_h > 0.0 || config.gm_sigma_v > 0.0) && !(config.gm_tau > 0.0))
    fail("gps.gm_tau must be > 0 when a GM sigma is > 0");
  for (std::size_t i = 0; i < config.outages.size(); ++i)
    if (!(config.outages[i].duration >= 0.0)) fail("gps.outages[" + std::to_string(i) + "].duration must be >= 0");

  interval_ = 1.0 / config.rate_hz;
  // The 1e-9 guards a drive whose duration is a whole number of GPS intervals against rounding.
  last_epoch_ = static_cast<std::uint64_t>(std::floor(trajectory.duration() * config.rate_hz + 1e-9));

  gm_sigma_ = Eigen::Array3d(config.gm_sigma_h, config.gm_sigma_h, config.gm_sigma_v);
  phi_ = config.gm_tau > 0.0 ? std::exp(-interval_ / config.gm_tau) : 0.0;
  gm_drive_ = gm_sigma_ * std::sqrt(-std::expm1(-2.0 * interval_ / (config.gm_tau > 0.0 ? config.gm_tau : 1.0)));
  gm_ = gm_sigma_ * gm_stream_.normal3().array();  // stationary at t = 0
  gm_history_.reserve(static_cast<std::size_t>(last_epoch_) + 1);
  gm_history_.push_back(gm_.matrix());

  const double sh = std::hypot(config.pos_sigma_h, config.gm_sigma_h);
  const double sv = std::hypot(config.pos_sigma_v, config.gm_sigma_v);
  pos_std_ = Eigen::Vector3d(config.reported_pos_sigma_h.value_or(sh), config.reported_pos_sigma_h.value_or(sh),
                             config.reported_pos_sigma_v.value_or(sv));
  vel_std_ = Eigen::Vector3d::Constant(config.reported_vel_sigma.value_or(config.vel_sigma));
}

bool GpsSynthesizer::inOutage(double t) const {
  for (const OutageWindow& w : config_.outages)
    if (t >= w.start && t < w.start + w.duration) return true;
  return false;
}

GpsSynthesizer::Antenna GpsSynthesizer::antennaTruth(double t) const {
  const Trajectory& tr = *trajectory_;
  if (tr.size() == 0) fail("GpsSynthesizer: empty trajectory");
  const double u = t / tr.dt();
  double k0 = std::floor(u);
  double frac = u - k0;
  if (frac > 1.0 - 1e-9) {  // t is a sample time up to rounding
    k0 += 1.0;
    frac = 0.0;
  } else if (frac < 1e-9) {
    frac = 0.0;
  }
  std::size_t i0 = static_cast<std::size_t>(std::max(0.0, k0));
  if (i0 >= tr.size() - 1) {
    i0 = tr.size() - 1;
    frac = 0.0;
  }
  const TruthSample& a = tr[i0];
  nav::NavState s = a.state;
  Eigen::Vector3d omega_ib_b = a.omega_ib_b;
  if (frac > 0.0) {
    const TruthSample& b = tr[i0 + 1];
    s.lat += frac * (b.state.lat - a.state.lat);
    s.lon += frac * (b.state.lon - a.state.lon);
    s.h += frac * (b.state.h - a.state.h);
    s.v_l += frac * (b.state.v_l - a.state.v_l);
    s.q_lb = a.state.q_lb.slerp(frac, b.state.q_lb);
    omega_ib_b += frac * (b.omega_ib_b - a.omega_ib_b);
  }
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const nav::earth::Radii r = nav::earth::radii(s.lat);
  const Eigen::Vector3d omega_il_l = nav::earth::omegaIeL(s.lat) + nav::earth::omegaElL(s.lat, s.h, r, s.v_l);
  const Eigen::Vector3d omega_lb_b = omega_ib_b - R_lb.transpose() * omega_il_l;
  const Eigen::Vector3d& l_b = config_.lever_arm_b;
  const Eigen::Vector3d d = nav::earth::enuToGeodeticDelta(s.lat, s.h, r, R_lb * l_b);
  return {s.lat + d.x(), s.lon + d.y(), s.h + d.z(), s.v_l + R_lb * omega_lb_b.cross(l_b)};
}

Eigen::Vector3d GpsSynthesizer::gaussMarkovErrorAt(double t) const {
  const double k = std::floor(t * config_.rate_hz + 1e-9);
  const std::size_t j = k <= 0.0 ? 0 : std::min(static_cast<std::size_t>(k), gm_history_.size() - 1);
  return gm_history_[j];
}

bool GpsSynthesizer::next(GpsMeasurement& out) {
  while (epoch_ < last_epoch_) {
    ++epoch_;
    const double t = static_cast<double>(epoch_) / config_.rate_hz;
    // Every epoch takes its draws, delivered or not, so draw indices are tied to the epoch.
    const Eigen::Vector3d z_pos = white_pos_.normal3();
    const Eigen::Vector3d z_vel = white_vel_.normal3();
    const Eigen::Array3d z_gm = gm_stream_.normal3().array();
    const double u_outlier = outlier_stream_.uniform();
    const double u_direction = outlier_stream_.uniform();
    gm_ = phi_ * gm_ + gm_drive_ * z_gm;
    gm_history_.push_back(gm_.matrix());
    if (inOutage(t)) continue;

    Eigen::Vector3d e_pos = Eigen::Vector3d(config_.pos_sigma_h, config_.pos_sigma_h, config_.pos_sigma_v)
                                .cwiseProduct(z_pos) + gm_.matrix();
    out.outlier = u_outlier <= config_.outlier_rate;
    if (out.outlier) {
      const double a = 2.0 * std::numbers::pi * u_direction;
      e_pos += config_.outlier_size * Eigen::Vector3d(std::sin(a), std::cos(a), 0.0);
    }
    const Eigen::Vector3d e_vel = config_.vel_sigma * z_vel;

    const Antenna ant = antennaTruth(t);
    const Eigen::Vector3d d = nav::earth::enuToGeodeticDelta(ant.lat, ant.h, nav::earth::radii(ant.lat), e_pos);
    out.fix.t = t;
    out.fix.lat = ant.lat + d.x();
    out.fix.lon = ant.lon + d.y();
    out.fix.h = ant.h + d.z();
    out.fix.v_l = ant.v_l + e_vel;
    out.fix.pos_std_enu = pos_std_;
    out.fix.vel_std_enu = vel_std_;
    out.fix.has_velocity = true;
    out.t_arrival = t + config_.latency;
    out.pos_error_enu = e_pos;
    out.vel_error_enu = e_vel;
    return true;
  }
  return false;
}

}  // namespace sim
