// The random part of a car's departure from the rolling-wheel constraints, per trial: a lateral
// velocity (random sideslip) and a vertical velocity (road roughness) in the vehicle frame, added
// to the scenario's shared truth (sim/scenario.hpp, VehicleConfig).
//
// Why per trial: the truth trajectory is integrated once and shared, so anything in it is one
// realisation seen by every trial. A random slip that every trial shares makes the constraint's
// error at a given epoch the same in all of them, and no across-trial statistic (NIS, NEES per
// epoch) can then test a filter that models it as noise. Here each trial draws its own, from
// streams keyed by (seed, trial, VehicleSlip / VehicleRoughness).
//
// Model: dv_v(t) = fade(s) [slip_noise_sigma x_lat(t), 0, roughness_sigma x_up(t)], x a smooth
// stationary signal of unit variance whose autocorrelation approximates exp(-|dt| / tau) (a sum of
// cosines with frequencies drawn from the Gauss-Markov process's Lorentzian spectrum, truncated at
// 10 / tau: 94 % of its variance, a bounded derivative), fade(s) = s^2 / (s^2 + (2 m/s)^2) with the
// shared truth's forward speed s, so a stopped car does not slip. A stopped car rocks instead:
// dv_v += (1 - fade(s))^2 idle_sigma [x_1(t), x_2(t), x_3(t)], three more such signals correlated over
// idle_tau (IdleMotion); its position then moves by their integral, a few millimetres.
// The perturbed truth: v_l += R_lv dv_v, position += its trapezoidal integral, and each velocity
// increment += R_bv (dv_v(t_k) - dv_v(t_k-1) + omega_ib_v x dv_v dt) (the rotating vehicle frame,
// midpoint values) plus the change of the Coriolis, transport-rate and gravity terms between the
// perturbed and the shared state (trapezoidal); attitude and angle increments are unchanged (slip
// does not turn the car). The mechanization on the perturbed increments reproduces the perturbed
// truth within the closure gate of the shared one (tests/sim/test_truth.cpp); without the Coriolis
// term, 7e-6 m/s^2 of random sign, it drifted 0.13-0.43 m over a 16 minute drive.
// Frames: b = the IMU's body frame of the samples, v = vehicle (R_vb: Trajectory::R_vb()), l = ENU.
#pragma once

#include <cstdint>

#include "sim/random.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace sim {

// The speed s0 [m/s] below which the car's random slip and roughness, and its tyre slip, fade:
// nav::slipFade(s, s0) = s^2 / (s^2 + s0^2).
inline constexpr double kSlipFadeSpeed = 2.0;

// Unit-variance smooth noise as described above; deterministic in (seed, trial, source).
class SmoothNoise {
 public:
  static constexpr int kTerms = 48;
  static constexpr double kBandwidth = 10.0;  // the spectrum's edge times tau [-]
  SmoothNoise(double tau, std::uint64_t seed, std::uint32_t trial, NoiseSource source);
  double at(double t) const;

 private:
  double omega_[kTerms] = {}, phase_[kTerms] = {};
};

// The filter's second-order model of SmoothNoise with correlation time tau (the 19-state layout's
// slip pair, nav/error_model.hpp): the two lags {tau_slow, tau_fast} [s] whose process has the same
// variance, the same zero-frequency power (the long-run average the constraint integrates) and the
// same variance of its rate (the acceleration the IMU feels) as the truth's truncated Lorentzian:
//   tau_slow + tau_fast = tau (pi / 2) / atan(B),   tau_slow tau_fast = tau^2 atan(B) / (B - atan(B)),
// B = kBandwidth: {0.869, 0.198} tau. A first-order model matches only the first two.
Eigen::Vector2d slipPairLags(double tau);

// The car's random lateral and vertical velocity before the fade, [slip_noise_sigma x_lat(t),
// roughness_sigma x_up(t)] [m/s], and its rate [m/s^2] (central difference over 1e-5 s: exact to
// (omega h)^2 / 6 < 2e-9 at the spectrum's edge for tau >= 0.05 s): the truth of the filter's slip
// states (nav/error_state.hpp). The car's velocity carries it times fade(s) (above).
class RandomSlip {
 public:
  RandomSlip(const VehicleConfig& v, std::uint64_t seed, std::uint32_t trial);
  Eigen::Vector2d velocity(double t) const;
  Eigen::Vector2d rate(double t) const;

 private:
  double sigma_lat_, sigma_up_;
  SmoothNoise lat_, up_;
};

// The stopped car's rocking before its fade-in at walking speed, idle_sigma [x_1, x_2, x_3](t)
// [m/s] in the vehicle frame (zero without idle_sigma).
class IdleMotion {
 public:
  IdleMotion(const VehicleConfig& v, std::uint64_t seed, std::uint32_t trial);
  Eigen::Vector3d velocity(double t) const;

 private:
  double sigma_;
  SmoothNoise x_, y_, z_;
};

// Whether the vehicle block has a random part (a trial then runs on its own perturbed copy).
bool hasRandomVehicleMotion(const VehicleConfig& v);

// The shared truth with trial `trial`'s random slip and roughness.
Trajectory vehicleTruthOfTrial(const Trajectory& shared, const VehicleConfig& v, std::uint64_t seed, std::uint32_t trial);

}  // namespace sim
