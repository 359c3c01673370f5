#include "sim/vehicle_motion.hpp"

#include <cmath>
#include <numbers>

#include "nav/earth.hpp"
#include "nav/filter_config.hpp"

namespace sim {

SmoothNoise::SmoothNoise(double tau, std::uint64_t seed, std::uint32_t trial, NoiseSource source) {
  const double a_max = std::atan(kBandwidth);  // the Lorentzian's CDF at its edge
  for (int i = 0; i < kTerms; ++i) {
    const double u = RandomStream::uniformAt(seed, trial, source, 2 * static_cast<std::uint64_t>(i));
    const double v = RandomStream::uniformAt(seed, trial, source, 2 * static_cast<std::uint64_t>(i) + 1);
    omega_[i] = std::tan(u * a_max) / tau;  // inverse CDF of the truncated Lorentzian [rad/s]
    phase_[i] = 2.0 * std::numbers::pi * v;
  }
}

double SmoothNoise::at(double t) const {
  double x = 0.0;
  for (int i = 0; i < kTerms; ++i) x += std::cos(omega_[i] * t + phase_[i]);
  return x * std::sqrt(2.0 / kTerms);  // each cosine has variance 1/2
}

Eigen::Vector2d slipPairLags(double tau) {
  const double B = SmoothNoise::kBandwidth, at = std::atan(B);
  const double sum = tau * 0.5 * std::numbers::pi / at, product = tau * tau * at / (B - at);
  const double slow = 0.5 * (sum + std::sqrt(sum * sum - 4.0 * product));
  return {slow, product / slow};
}

RandomSlip::RandomSlip(const VehicleConfig& v, std::uint64_t seed, std::uint32_t trial)
    : sigma_lat_(v.slip_noise_sigma > 0.0 ? v.slip_noise_sigma : 0.0),
      sigma_up_(v.roughness_sigma > 0.0 ? v.roughness_sigma : 0.0),
      lat_(sigma_lat_ > 0.0 ? v.slip_noise_tau : 1.0, seed, trial, NoiseSource::VehicleSlip),
      up_(sigma_up_ > 0.0 ? v.roughness_tau : 1.0, seed, trial, NoiseSource::VehicleRoughness) {}

Eigen::Vector2d RandomSlip::velocity(double t) const {
  return {sigma_lat_ > 0.0 ? sigma_lat_ * lat_.at(t) : 0.0, sigma_up_ > 0.0 ? sigma_up_ * up_.at(t) : 0.0};
}

Eigen::Vector2d RandomSlip::rate(double t) const {
  constexpr double h = 1e-5;
  return (velocity(t + h) - velocity(t - h)) / (2.0 * h);
}

IdleMotion::IdleMotion(const VehicleConfig& v, std::uint64_t seed, std::uint32_t trial)
    : sigma_(v.idle_sigma > 0.0 ? v.idle_sigma : 0.0),
      x_(sigma_ > 0.0 ? v.idle_tau : 1.0, seed, trial, NoiseSource::VehicleIdleLateral),
      y_(sigma_ > 0.0 ? v.idle_tau : 1.0, seed, trial, NoiseSource::VehicleIdleForward),
      z_(sigma_ > 0.0 ? v.idle_tau : 1.0, seed, trial, NoiseSource::VehicleIdleUp) {}

Eigen::Vector3d IdleMotion::velocity(double t) const {
  if (!(sigma_ > 0.0)) return Eigen::Vector3d::Zero();
  return sigma_ * Eigen::Vector3d(x_.at(t), y_.at(t), z_.at(t));
}

bool hasRandomVehicleMotion(const VehicleConfig& v) {
  return v.slip_noise_sigma > 0.0 || v.roughness_sigma > 0.0 || v.idle_sigma > 0.0;
}

Trajectory vehicleTruthOfTrial(const Trajectory& shared, const VehicleConfig& v, std::uint64_t seed, std::uint32_t trial) {
  const RandomSlip random(v, seed, trial);
  const IdleMotion idle(v, seed, trial);
  const Eigen::Matrix3d& R_vb = shared.R_vb();
  const Eigen::Matrix3d R_bv = R_vb.transpose();
  std::vector<TruthSample> out = shared.samples();
  const auto dvVehicle = [&](std::size_t k) {
    const double s = shared.velocityVehicle(k).y();
    const double fade = nav::slipFade(s, kSlipFadeSpeed);
    const double t = shared[k].state.t;
    const Eigen::Vector2d u = fade * random.velocity(t);
    const double rest = (1.0 - fade) * (1.0 - fade);  // nav::IdleMotionConfig: gone at speed
    return (Eigen::Vector3d(u(0), 0.0, u(1)) + rest * idle.velocity(t)).eval();
  };
  const auto toL = [&](std::size_t k, const Eigen::Vector3d& dv_v) {
    return (shared[k].state.q_lb * (R_bv * dv_v)).eval();
  };
  // The l-frame terms of the velocity equation that depend on the state, -(2 omega_ie + omega_el) x v
  // + g, for the perturbed state minus the shared one, resolved in b: what the perturbed specific
  // force must add besides the rate of change of the perturbation.
  const auto earthTerms = [](const nav::NavState& st) {
    const nav::earth::Radii r = nav::earth::radii(st.lat);
    const Eigen::Vector3d w = 2.0 * nav::earth::omegaIeL(st.lat) + nav::earth::omegaElL(st.lat, st.h, r, st.v_l);
    return (w.cross(st.v_l) + Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(st.lat, st.h).g)).eval();
  };
  const auto extra_b = [&](std::size_t k, const nav::NavState& perturbed) {
    return (shared[k].state.q_lb.conjugate() * (earthTerms(perturbed) - earthTerms(shared[k].state))).eval();
  };
  Eigen::Vector3d dv_prev_v = dvVehicle(0), dv_prev_l = toL(0, dv_prev_v);
  Eigen::Vector3d dr_enu = Eigen::Vector3d::Zero();
  out[0].state.v_l += dv_prev_l;
  Eigen::Vector3d extra_prev_b = extra_b(0, out[0].state);
  for (std::size_t k = 1; k < out.size(); ++k) {
    TruthSample& s = out[k];
    const double dt = s.imu.dt;
    const Eigen::Vector3d dv_v = dvVehicle(k), dv_l = toL(k, dv_v);
    dr_enu += 0.5 * (dv_prev_l + dv_l) * dt;
    const nav::earth::Radii r = nav::earth::radii(s.state.lat);
    const Eigen::Vector3d mpu = nav::earth::metresPerPositionUnit(s.state.lat, s.state.h, r);  // N, E, U
    s.state.lat += dr_enu.y() / mpu(0);
    s.state.lon += dr_enu.x() / mpu(1);
    s.state.h += dr_enu.z();
    s.state.v_l += dv_l;
    // The vehicle's rate with respect to l (the frame dv_v is resolved in turns with it): the
    // interval's mean inertial rate minus the l frame's own, Earth rate and transport rate.
    const nav::NavState& sh = shared[k].state;
    const Eigen::Vector3d w_il = nav::earth::omegaIeL(sh.lat) + nav::earth::omegaElL(sh.lat, sh.h, r, sh.v_l);
    const Eigen::Vector3d omega_v =
        dt > 0.0 ? (R_vb * (s.imu.dtheta_b / dt - sh.q_lb.conjugate() * w_il)).eval() : Eigen::Vector3d::Zero();
    const Eigen::Vector3d ddv_v = dv_v - dv_prev_v + omega_v.cross(0.5 * (dv_prev_v + dv_v)) * dt;
    const Eigen::Vector3d extra_now_b = extra_b(k, s.state);
    const Eigen::Vector3d ddv_b = R_bv * ddv_v + 0.5 * (extra_prev_b + extra_now_b) * dt;
    s.imu.dvel_b += ddv_b;
    if (dt > 0.0) s.f_ib_b += ddv_b / dt;
    extra_prev_b = extra_now_b;
    dv_prev_v = dv_v;
    dv_prev_l = dv_l;
  }
  return Trajectory(shared.dt(), std::move(out), R_vb);
}

}  // namespace sim
