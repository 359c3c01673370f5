// Counter-based random streams for the Monte Carlo (Random123 Philox4x64-10).
//
// Every noise source of every trial has its own stream, keyed by (scenario seed, trial index,
// noise source). Draw i of a stream is a pure function of (seed, trial, source, i): the Philox
// counter is the block index, so no state is shared between streams. Trial k's data are therefore
// the same whatever the thread count, whatever other trials run and in whatever order, and a source
// that is switched off (its sigma is zero, so it draws nothing) leaves every other source unchanged.
//
// One Philox4x64 call gives four 64-bit words. Uniform deviates use r123::u01 on each word (four
// per block). Normal deviates use the ziggurat of Boost.Random (boost::random::normal_distribution:
// 128 layers, exact rejection in the wedges and the tail), which is several times cheaper than a
// Box-Muller transform's log, sqrt and sincos: normal draw i takes word i mod 4 of block i / 4, and
// in the ~1.2 % of draws the ziggurat rejects, its further words come from a counter space of its
// own, {i, 2, j, 0} for j = 0, 1, ..., so no draw's retries move any other draw. Counter word 1
// separates the spaces (0 normals, 1 uniforms, 2 normal retries), so normal draw i and uniform draw
// j are each pure functions of (seed, trial, source, index). Dimensionless.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Random123/philox.h>
#include <Random123/uniform.hpp>
#include <boost/random/normal_distribution.hpp>

namespace sim {

// The noise sources. The numeric values are part of the key, so they are fixed: changing one
// changes every trial's data for that source. Append new sources, never renumber.
enum class NoiseSource : std::uint32_t {
  GyroWhite = 0,
  AccelWhite = 1,
  GyroTurnOnBias = 2,
  AccelTurnOnBias = 3,
  GyroGaussMarkov = 4,
  AccelGaussMarkov = 5,
  GyroRateRandomWalk = 6,
  AccelRandomWalk = 7,
  GyroScaleFactor = 8,
  AccelScaleFactor = 9,
  GyroMisalignment = 10,
  AccelMisalignment = 11,
  GyroGSensitivity = 12,
  GpsWhitePosition = 13,
  GpsWhiteVelocity = 14,
  GpsGaussMarkov = 15,
  GpsOutlier = 16,
  // The vehicle's random sideslip and road roughness (per trial: sim/vehicle_motion.hpp).
  VehicleSlip = 17,
  VehicleRoughness = 18,
  // The wheel odometer (sim/odometer_model.hpp): scale factor, tyre slip, the counter's phase, lost readings.
  OdometerScale = 19,
  OdometerSlip = 20,
  OdometerPhase = 21,
  OdometerDropout = 22,
  // A stopped car's rocking on its suspension, per vehicle axis (sim/vehicle_motion.hpp).
  VehicleIdleLateral = 23,
  VehicleIdleForward = 24,
  VehicleIdleUp = 25,
  // The filter's initial-error draws (the harness perturbs the filter's initial state).
  FilterInitialPosition = 32,
  FilterInitialVelocity = 33,
  FilterInitialAttitude = 34,
  FilterInitialGyroBias = 35,
  FilterInitialAccelBias = 36,
  // Free for the harness (e.g. randomised outage placement).
  HarnessReserved0 = 48,
  HarnessReserved1 = 49,
  HarnessReserved2 = 50,
  HarnessReserved3 = 51,
};

// The trial index of the draws that belong to the scenario rather than to one trial.
inline constexpr std::uint32_t kScenarioTrial = 0xFFFFFFFFu;

class RandomStream {
 public:
  using Rng = r123::Philox4x64;

  RandomStream(std::uint64_t seed, std::uint32_t trial, NoiseSource source) {
    key_ = {{seed, (static_cast<std::uint64_t>(trial) << 32) | static_cast<std::uint64_t>(source)}};
  }

  // Next standard normal deviate N(0, 1).
  double normal() {
    const std::uint64_t block = normal_next_ >> 2;
    if (block != normal_block_) fillNormals(block);
    return normal_buf_[normal_next_++ & 3u];
  }

  // Next uniform deviate in (0, 1] (r123::u01 never returns 0, so log(u) is always finite).
  double uniform() {
    const std::uint64_t block = uniform_next_ >> 2;
    if (block != uniform_block_) fillUniforms(block);
    return uniform_buf_[uniform_next_++ & 3u];
  }

  Eigen::Vector3d normal3() {
    const double x = normal();
    const double y = normal();
    const double z = normal();
    return {x, y, z};
  }

  // Index of the next normal / uniform draw, and random access to any draw.
  std::uint64_t normalIndex() const { return normal_next_; }
  std::uint64_t uniformIndex() const { return uniform_next_; }
  void seekNormal(std::uint64_t i) { normal_next_ = i; }
  void seekUniform(std::uint64_t i) { uniform_next_ = i; }

  // Draw i of the stream, without a stream object (the definition the class implements).
  static double normalAt(std::uint64_t seed, std::uint32_t trial, NoiseSource source, std::uint64_t i) {
    RandomStream s(seed, trial, source);
    s.seekNormal(i);
    return s.normal();
  }
  static double uniformAt(std::uint64_t seed, std::uint32_t trial, NoiseSource source, std::uint64_t i) {
    RandomStream s(seed, trial, source);
    s.seekUniform(i);
    return s.uniform();
  }

 private:
  static constexpr std::uint64_t kNoBlock = ~std::uint64_t{0};
  static constexpr std::uint64_t kNormalSpace = 0;
  static constexpr std::uint64_t kUniformSpace = 1;
  static constexpr std::uint64_t kNormalRetrySpace = 2;

  // The 64-bit words one normal draw consumes, as a Boost uniform random number generator: first
  // the draw's own word of its block, then (only after a rejection) words of its private space.
  class DrawWords {
   public:
    using result_type = std::uint64_t;
    static constexpr result_type min() { return 0; }
    static constexpr result_type max() { return ~result_type{0}; }
    DrawWords(const Rng& rng, const Rng::key_type& key, std::uint64_t draw, std::uint64_t first)
        : rng_(rng), key_(key), draw_(draw), first_(first) {}
    result_type operator()() {
      if (used_ == 0) {
        ++used_;
        return first_;
      }
      const std::uint64_t j = used_++ - 1;
      if ((j & 3u) == 0) retry_ = rng_(Rng::ctr_type{{draw_, kNormalRetrySpace, j >> 2, 0}}, key_);
      return retry_.v[j & 3u];
    }

   private:
    const Rng& rng_;
    const Rng::key_type& key_;
    std::uint64_t draw_, first_;
    std::uint64_t used_ = 0;
    Rng::ctr_type retry_{};
  };

  void fillNormals(std::uint64_t block) {
    const Rng::ctr_type r = rng_(Rng::ctr_type{{block, kNormalSpace, 0, 0}}, key_);
    boost::random::normal_distribution<double> unit;
    for (std::uint64_t j = 0; j < 4; ++j) {
      DrawWords words(rng_, key_, 4 * block + j, r.v[j]);
      normal_buf_[j] = unit(words);
    }
    normal_block_ = block;
  }

  void fillUniforms(std::uint64_t block) {
    const Rng::ctr_type r = rng_(Rng::ctr_type{{block, kUniformSpace, 0, 0}}, key_);
    for (int j = 0; j < 4; ++j) uniform_buf_[j] = r123::u01<double>(r.v[j]);
    uniform_block_ = block;
  }

  Rng rng_;
  Rng::key_type key_;
  std::uint64_t normal_next_ = 0;
  std::uint64_t normal_block_ = kNoBlock;
  std::array<double, 4> normal_buf_{};
  std::uint64_t uniform_next_ = 0;
  std::uint64_t uniform_block_ = kNoBlock;
  std::array<double, 4> uniform_buf_{};
};

}  // namespace sim
