// Counter-based random streams for the Monte Carlo (Random123 Philox4x64-10).
//
// Every noise source of every trial has its own stream, keyed by (scenario seed, trial index,
// noise source). Draw i of a stream is a pure function of (seed, trial, source, i): the Philox
// counter is the block index, so no state is shared between streams. Trial k's data are therefore
// the same whatever the thread count, whatever other trials run and in whatever order, and a source
// that is switched off (its sigma is zero, so it draws nothing) leaves every other source unchanged.
//
// One Philox4x64 call gives four 64-bit words. Normal deviates use r123::boxmuller on the two word
// pairs (four deviates per block); uniform deviates use r123::u01 on each word (four per block).
// Normals and uniforms live in two separate counter spaces (counter word 1 = 0 or 1), so normal
// draw i and uniform draw j are each pure functions of their own index. Dimensionless.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Random123/boxmuller.hpp>
#include <Random123/philox.h>
#include <Random123/uniform.hpp>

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

  void fillNormals(std::uint64_t block) {
    const Rng::ctr_type r = rng_(Rng::ctr_type{{block, kNormalSpace, 0, 0}}, key_);
    const r123::double2 a = r123::boxmuller(r.v[0], r.v[1]);
    const r123::double2 b = r123::boxmuller(r.v[2], r.v[3]);
    normal_buf_ = {a.x, a.y, b.x, b.y};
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
