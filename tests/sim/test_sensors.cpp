// Sensor synthesis (sim/imu_model, sim/gps_model), the random streams (sim/random) and the Allan
// analysis (analysis/allan). Every threshold is a statistical bound (chi-square, F, binomial at
// 99.9 % two-sided unless stated) or a stated requirement; seeds are fixed.
//
// The trajectories are built here (static, or constant increments): these tests do not depend on
// the CVODE truth generator.
#include <gtest/gtest.h>
#include <omp.h>

#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "analysis/allan.hpp"
#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "sim/gps_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/random.hpp"
#include "tests/sim/static_truth.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG0 = 9.80665;  // standard gravity, for datasheet figures in g [m/s^2]
using testtruth::kH;
using testtruth::kLat;
using testtruth::kLon;

struct Interval {
  double lo, hi;
};

// Two-sided interval of a chi-square variable with `dof` degrees of freedom.
Interval chi2Interval(double dof, double p = 0.999) {
  const boost::math::chi_squared d(dof);
  return {boost::math::quantile(d, 0.5 * (1.0 - p)), boost::math::quantile(d, 1.0 - 0.5 * (1.0 - p))};
}

Interval fInterval(double d1, double d2, double p = 0.999) {
  const boost::math::fisher_f d(d1, d2);
  return {boost::math::quantile(d, 0.5 * (1.0 - p)), boost::math::quantile(d, 1.0 - 0.5 * (1.0 - p))};
}

using testtruth::constantIncrements;
using testtruth::staticTrajectory;

// White noise densities of the MPU-6050 (PS-MPU-6000A-00 rev 3.4): rate noise spectral density
// 0.005 deg/s/sqrt(Hz), accelerometer noise power spectral density 400 ug/sqrt(Hz).
sim::ImuConfig mpu6050White(double rate_hz) {
  sim::ImuConfig c;
  c.rate_hz = rate_hz;
  c.errors.gyro_arw = Eigen::Vector3d::Constant(0.005 * kDeg);
  c.errors.accel_vrw = Eigen::Vector3d::Constant(400e-6 * kG0);
  return c;
}

// Every error source on, at MPU-6050-like sizes (PS-MPU-6000A-00 rev 3.4: scale factor +-3 %,
// cross-axis +-2 %, 0.1 deg/s/g; 250 deg/s and 2 g full scale at 131 LSB/(deg/s) and 16384 LSB/g),
// bias instability 10 deg/h (the published 4-16 deg/h range in shared/references.md).
sim::ImuConfig everythingOn() {
  sim::ImuConfig c = mpu6050White(50.0);
  c.mounting_rpy = Eigen::Vector3d(2.0, -3.0, 90.0) * kDeg;
  sim::ImuErrors& e = c.errors;
  e.gyro_turn_on = Eigen::Vector3d::Constant(1.0 * kDeg);
  e.accel_turn_on = Eigen::Vector3d::Constant(50e-3 * kG0);
  e.gyro_gm_sigma = Eigen::Vector3d::Constant(10.0 * kDeg / 3600.0);
  e.gyro_gm_tau = Eigen::Vector3d::Constant(100.0);
  e.accel_gm_sigma = Eigen::Vector3d::Constant(0.2e-3 * kG0);
  e.accel_gm_tau = Eigen::Vector3d::Constant(100.0);
  e.gyro_rrw = Eigen::Vector3d::Constant(1e-5);
  e.accel_rrw = Eigen::Vector3d::Constant(1e-4);
  e.gyro_scale_sigma = Eigen::Vector3d::Constant(0.03 / 3.0);
  e.accel_scale_sigma = Eigen::Vector3d::Constant(0.03 / 3.0);
  e.gyro_misalign_sigma = 0.02 / 3.0;
  e.accel_misalign_sigma = 0.02 / 3.0;
  e.gyro_g_sensitivity = 0.1 * kDeg / kG0 / 3.0;
  e.gyro_full_scale = 250.0 * kDeg;
  e.gyro_lsb = kDeg / 131.0;
  e.accel_full_scale = 2.0 * kG0;
  e.accel_lsb = kG0 / 16384.0;
  return c;
}

std::vector<nav::ImuIncrement> runImu(const sim::ImuConfig& c, const sim::Trajectory& tr, std::uint64_t seed,
                                      std::uint32_t trial) {
  sim::ImuSynthesizer imu(c, tr, seed, trial);
  std::vector<nav::ImuIncrement> out;
  out.reserve(tr.size());
  while (imu.hasNext()) out.push_back(imu.next());
  return out;
}

bool bitwiseEqual(const std::vector<nav::ImuIncrement>& a, const std::vector<nav::ImuIncrement>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(a[i].dtheta_b.data(), b[i].dtheta_b.data(), 3 * sizeof(double)) != 0) return false;
    if (std::memcmp(a[i].dvel_b.data(), b[i].dvel_b.data(), 3 * sizeof(double)) != 0) return false;
    if (std::memcmp(&a[i].t, &b[i].t, sizeof(double)) != 0) return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Random streams

TEST(RandomStream, DrawIsAPureFunctionOfSeedTrialSourceAndIndex) {
  // Given a stream read in order, with normals and uniforms interleaved
  sim::RandomStream s(42, 7, sim::NoiseSource::GyroWhite);
  std::vector<double> normals, uniforms;
  for (int i = 0; i < 37; ++i) {
    normals.push_back(s.normal());
    if (i % 3 == 0) uniforms.push_back(s.uniform());
  }
  // Then every draw equals the random-access definition, whatever was drawn in between
  for (std::size_t i = 0; i < normals.size(); ++i)
    EXPECT_EQ(normals[i], sim::RandomStream::normalAt(42, 7, sim::NoiseSource::GyroWhite, i)) << i;
  for (std::size_t i = 0; i < uniforms.size(); ++i)
    EXPECT_EQ(uniforms[i], sim::RandomStream::uniformAt(42, 7, sim::NoiseSource::GyroWhite, i)) << i;
  // And another seed, trial or source gives another stream
  const double d0 = sim::RandomStream::normalAt(42, 7, sim::NoiseSource::GyroWhite, 0);
  EXPECT_NE(d0, sim::RandomStream::normalAt(43, 7, sim::NoiseSource::GyroWhite, 0));
  EXPECT_NE(d0, sim::RandomStream::normalAt(42, 8, sim::NoiseSource::GyroWhite, 0));
  EXPECT_NE(d0, sim::RandomStream::normalAt(42, 7, sim::NoiseSource::AccelWhite, 0));
}

TEST(RandomStream, NormalAndUniformMomentsMatchTheirDistributions) {
  // Given 200000 draws of each kind
  sim::RandomStream s(1, 0, sim::NoiseSource::HarnessReserved0);
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0, usum = 0.0, umin = 1.0, umax = 0.0;
  for (int i = 0; i < n; ++i) {
    const double z = s.normal();
    sum += z;
    sum2 += z * z;
    const double u = s.uniform();
    usum += u;
    umin = std::min(umin, u);
    umax = std::max(umax, u);
  }
  // Then the normal mean is within 3.29 standard errors and sum z^2 is chi-square(n)
  EXPECT_LT(std::abs(sum / n), 3.29 / std::sqrt(n));
  const Interval chi = chi2Interval(n);
  EXPECT_GT(sum2, chi.lo);
  EXPECT_LT(sum2, chi.hi);
  // And the uniform mean is 1/2 within 3.29 standard errors (sd 1/sqrt(12)), inside (0, 1]
  EXPECT_LT(std::abs(usum / n - 0.5), 3.29 / std::sqrt(12.0 * n));
  EXPECT_GT(umin, 0.0);
  EXPECT_LE(umax, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Allan analysis on its own

TEST(Allan, ClosedFormGaussMarkovIsContinuousAndHasTheRightLimits) {
  // The series branch (T/T_c <= 0.1) and the direct branch meet, and the limits are q T / 3 for
  // T << T_c and 2 sigma^2 T_c / T for T >> T_c.
  const double sigma = 2.0, tc = 10.0, q = 2.0 * sigma * sigma / tc;
  const double below = analysis::avarGaussMarkov(sigma, tc, 0.1 * tc * (1.0 - 1e-9));
  const double above = analysis::avarGaussMarkov(sigma, tc, 0.1 * tc * (1.0 + 1e-9));
  EXPECT_NEAR(below / above, 1.0, 1e-7);
  EXPECT_NEAR(analysis::avarGaussMarkov(sigma, tc, 1e-4) / (q * 1e-4 / 3.0), 1.0, 1e-4);
  EXPECT_NEAR(analysis::avarGaussMarkov(sigma, tc, 1e5) / (2.0 * sigma * sigma * tc / 1e5), 1.0, 1e-3);
}

TEST(Allan, WhiteNoiseDeviationLiesInsideEveryConfidenceInterval) {
  // Given white noise of density N sampled at 100 Hz (sigma per sample N / sqrt(dt))
  const double dt = 0.01, N = 0.3;
  sim::RandomStream s(5, 0, sim::NoiseSource::HarnessReserved1);
  std::vector<double> y(100000);
  for (double& v : y) v = N / std::sqrt(dt) * s.normal();
  // When the deviation is computed with 99.99 % intervals (white-FM edf)
  analysis::AllanOptions opt;
  opt.confidence = 0.9999;
  const analysis::AllanDeviation a = analysis::overlappingAllan(y, dt, opt);
  // Then every point's interval contains N / sqrt(tau) (union bound over the ~45 points: < 0.5 %)
  ASSERT_GT(a.points.size(), 30u);
  for (const analysis::AllanPoint& p : a.points) {
    const double truth = N / std::sqrt(p.tau);
    EXPECT_LT(p.adev_lo, truth) << "tau " << p.tau;
    EXPECT_GT(p.adev_hi, truth) << "tau " << p.tau;
  }
  // And the -1/2 line read at 1 s is N; its edf-weighted mean has a standard error well under 1 %
  const analysis::SlopeFit rw = analysis::fitRandomWalk(a);
  ASSERT_TRUE(rw.valid);
  EXPECT_NEAR(rw.value / N, 1.0, 0.02);
}

namespace {
// An Allan curve with exact closed-form values (no estimation noise), at 10 points per decade.
analysis::AllanDeviation exactCurve(double N, double sigma, double tc, double K, double floor_adev = 0.0) {
  analysis::AllanDeviation a;
  a.dt = 0.01;
  a.n = 10000000;
  for (int j = 0; j <= 60; ++j) {
    analysis::AllanPoint p;
    p.m = static_cast<std::size_t>(std::llround(std::pow(10.0, j / 10.0)));
    if (!a.points.empty() && p.m == a.points.back().m) continue;
    p.tau = static_cast<double>(p.m) * a.dt;
    p.adev = std::sqrt(analysis::avarWhite(N, p.tau) + analysis::avarGaussMarkov(sigma, tc, p.tau) +
                       analysis::avarRateRandomWalk(K, p.tau) + floor_adev * floor_adev);
    p.edf = analysis::edfOverlapping(a.n + 1, p.m, analysis::EdfModel::WhiteFm);
    a.points.push_back(p);
  }
  return a;
}
}  // namespace

TEST(Allan, FitsRecoverTheParametersOfExactCurves) {
  // Given exact curves, each fit returns its parameters (only the solver's tolerance remains)
  const analysis::GaussMarkovFit gm = analysis::fitWhiteGaussMarkov(exactCurve(0.01, 0.002, 30.0, 0.0));
  ASSERT_TRUE(gm.valid);
  EXPECT_NEAR(gm.white / 0.01, 1.0, 1e-4);
  EXPECT_NEAR(gm.sigma / 0.002, 1.0, 1e-4);
  EXPECT_NEAR(gm.tau_c / 30.0, 1.0, 1e-3);
  analysis::GaussMarkovFitOptions with_rrw;
  with_rrw.include_rrw = true;
  const analysis::GaussMarkovFit gk = analysis::fitWhiteGaussMarkov(exactCurve(0.01, 0.002, 30.0, 1e-5), with_rrw);
  ASSERT_TRUE(gk.valid);
  EXPECT_NEAR(gk.sigma / 0.002, 1.0, 1e-3);
  EXPECT_NEAR(gk.rrw / 1e-5, 1.0, 1e-2);
  // The +1/2 line through a pure random-walk curve reads K at 3 s; the automatic range takes it all
  const analysis::AllanDeviation rrw_curve = exactCurve(0.0, 0.0, 1.0, 2e-4);
  const analysis::SlopeFit k = analysis::fitRateRandomWalk(rrw_curve);
  ASSERT_TRUE(k.valid);
  EXPECT_NEAR(k.value / 2e-4, 1.0, 1e-12);
  EXPECT_EQ(k.points, rrw_curve.points.size());
  // A flat floor of 0.664 B reads B
  const analysis::BiasInstability b = analysis::fitBiasInstability(exactCurve(1e-3, 0.0, 1.0, 1e-6, 0.664 * 0.01));
  ASSERT_TRUE(b.valid);
  EXPECT_NEAR(b.value / 0.01, 1.0, 0.02);
}

// ---------------------------------------------------------------------------------------------
// IMU: noise statistics

// A 2-hour static record: the Allan deviation recovers the white noise within 5 % and the
// Gauss-Markov sigma within 25 %.
//
// Why 25 % holds with T_c = 50 s: the GM variance is seen through about T / (2 T_c) = 72
// independent correlation times, so its relative standard error is about sqrt(2 / 72) = 17 % on
// sigma^2, 8 % on sigma; a Monte Carlo of this exact fit (40 seeds x 3 axes, gyro and accel)
// gave a 6.4 % / 6.7 % standard deviation and a mean error under 0.4 %, so 25 % is 3.9 standard
// deviations (two-sided p ~ 1e-4 per fit). With T_c = 100 s the same Monte Carlo gave 9.1 %, and
// 25 % would only be 2.7 standard deviations, hence 50 s here. The white-noise fit has a 0.13 %
// standard deviation (the 1-s line uses ~40000 independent clusters), so 5 % is not a statistical
// limit but the requirement.
TEST(ImuAllan, TwoHourStaticRecordRecoversRandomWalkAndGaussMarkovSigma) {
  // Given an MPU-6050-like IMU with GM bias instability of 10-14 deg/h (gyro) and 0.2-0.3 mg
  // (accel), T_c = 50 s, and a turn-on bias (invisible to Allan), at 50 Hz for 2 h
  const double dt = 0.02, tc = 50.0;
  sim::ImuConfig c = mpu6050White(50.0);
  c.errors.gyro_turn_on = Eigen::Vector3d::Constant(0.5 * kDeg);
  c.errors.accel_turn_on = Eigen::Vector3d::Constant(30e-3 * kG0);
  c.errors.gyro_gm_sigma = Eigen::Vector3d(10.0, 12.0, 14.0) * kDeg / 3600.0;
  c.errors.gyro_gm_tau = Eigen::Vector3d::Constant(tc);
  c.errors.accel_gm_sigma = Eigen::Vector3d(0.2e-3, 0.25e-3, 0.3e-3) * kG0;
  c.errors.accel_gm_tau = Eigen::Vector3d::Constant(tc);
  const sim::Trajectory tr = staticTrajectory(dt, 7200.0);

  // When the record is synthesised and analysed per axis
  sim::ImuSynthesizer imu(c, tr, 2024, 3);
  std::vector<std::vector<double>> gyro(3), accel(3);
  for (auto& v : gyro) v.reserve(tr.size());
  for (auto& v : accel) v.reserve(tr.size());
  while (imu.hasNext()) {
    const nav::ImuIncrement inc = imu.next();
    for (int i = 0; i < 3; ++i) {
      gyro[i].push_back(inc.dtheta_b[i] / dt);
      accel[i].push_back(inc.dvel_b[i] / dt);
    }
  }
  analysis::AllanOptions opt;
  opt.edf_model = analysis::EdfModel::Auto;
  for (int kind = 0; kind < 2; ++kind) {
    for (int i = 0; i < 3; ++i) {
      const auto& y = kind == 0 ? gyro[i] : accel[i];
      const double N = kind == 0 ? c.errors.gyro_arw[i] : c.errors.accel_vrw[i];
      const double sigma = kind == 0 ? c.errors.gyro_gm_sigma[i] : c.errors.accel_gm_sigma[i];
      const analysis::AllanDeviation a = analysis::overlappingAllan(y, dt, opt);
      // Then the -1/2 line over tau <= 1 s reads the configured ARW / VRW within 5 %
      const analysis::SlopeFit rw = analysis::fitRandomWalk(a, dt, 1.0);
      ASSERT_TRUE(rw.valid);
      EXPECT_NEAR(rw.value / N, 1.0, 0.05) << (kind == 0 ? "gyro" : "accel") << " axis " << i;
      // And the white + Gauss-Markov fit reads N within 5 % and sigma within 25 %
      const analysis::GaussMarkovFit gm = analysis::fitWhiteGaussMarkov(a);
      ASSERT_TRUE(gm.valid);
      EXPECT_NEAR(gm.white / N, 1.0, 0.05) << (kind == 0 ? "gyro" : "accel") << " axis " << i;
      EXPECT_NEAR(gm.sigma / sigma, 1.0, 0.25) << (kind == 0 ? "gyro" : "accel") << " axis " << i;
    }
  }
}

// The GM discretisation is exact, so its statistics do not depend on the sample rate. With
// tau = 0.05 s, h / tau = 0.4 at 50 Hz, where an Euler step (phi = 1 - h / tau) would give a
// stationary variance 2 sigma^2 / (2 - h / tau) = 1.25 sigma^2, far outside the bounds below
// (about +-6 % for 12000 values); the exact form gives sigma^2 at any rate.
TEST(ImuGaussMarkov, VarianceIsTheSameAt50And200Hz) {
  const double sigma = 1e-3, tau = 0.05, h50 = 0.02;
  const int trials = 4000;
  auto config = [&](double rate) {
    sim::ImuConfig c;
    c.rate_hz = rate;
    c.errors.gyro_gm_sigma = Eigen::Vector3d::Constant(sigma);
    c.errors.gyro_gm_tau = Eigen::Vector3d::Constant(tau);
    return c;
  };
  // For each rate: the GM state at t = 1 s (20 tau after the stationary start) and the average
  // output error over the last 50 Hz interval (0.98, 1] s, on three axes of independent trials.
  auto collect = [&](double rate, std::uint32_t first_trial, std::vector<double>& ends, std::vector<double>& avgs) {
    const double dt = 1.0 / rate;
    const sim::Trajectory tr = staticTrajectory(dt, 1.0);
    const sim::ImuConfig c = config(rate);
    const auto per50 = static_cast<std::size_t>(std::llround(h50 / dt));
    for (int j = 0; j < trials; ++j) {
      sim::ImuSynthesizer imu(c, tr, 99, first_trial + static_cast<std::uint32_t>(j));
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      while (imu.hasNext()) {
        const nav::ImuIncrement inc = imu.next();
        if (imu.index() + per50 > tr.size() - 1) acc += (inc.dtheta_b - tr[imu.index()].imu.dtheta_b) / dt;
      }
      ASSERT_NEAR(imu.errorState().t, 1.0, 1e-12);
      for (int i = 0; i < 3; ++i) {
        ends.push_back(imu.errorState().gyro_gm_s[i]);
        avgs.push_back(acc[i] / static_cast<double>(per50));
      }
    }
  };
  std::vector<double> end50, avg50, end200, avg200;
  collect(50.0, 0, end50, avg50);
  collect(200.0, static_cast<std::uint32_t>(trials), end200, avg200);

  // Variance of a T-average of the stationary GM process: 2 sigma^2 (tau/T)^2 (T/tau - 1 + e^{-T/tau}).
  const double x = h50 / tau;
  const double var_avg = 2.0 * sigma * sigma / (x * x) * (x - 1.0 + std::exp(-x));
  auto sumSq = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double e : v) s += e * e;
    return s;
  };
  const double n = static_cast<double>(end50.size());
  const Interval chi = chi2Interval(n), f = fInterval(n, n);
  // Then at each rate the end value is N(0, sigma^2) and the 50 Hz interval average has the closed-form variance
  for (const auto* v : {&end50, &end200}) {
    EXPECT_GT(sumSq(*v) / (sigma * sigma), chi.lo);
    EXPECT_LT(sumSq(*v) / (sigma * sigma), chi.hi);
  }
  for (const auto* v : {&avg50, &avg200}) {
    EXPECT_GT(sumSq(*v) / var_avg, chi.lo);
    EXPECT_LT(sumSq(*v) / var_avg, chi.hi);
  }
  // And the two rates agree by the F test (zero-mean samples: n and n degrees of freedom)
  EXPECT_GT(sumSq(end50) / sumSq(end200), f.lo);
  EXPECT_LT(sumSq(end50) / sumSq(end200), f.hi);
  EXPECT_GT(sumSq(avg50) / sumSq(avg200), f.lo);
  EXPECT_LT(sumSq(avg50) / sumSq(avg200), f.hi);
}

TEST(ImuRandomWalk, StateVarianceGrowsAsKSquaredT) {
  // Given a rate random walk only, over 10 s at 50 Hz, in 2000 independent trials
  const double K = 1e-3, T = 10.0;
  sim::ImuConfig c;
  c.errors.gyro_rrw = Eigen::Vector3d::Constant(K);
  const sim::Trajectory tr = staticTrajectory(0.02, T);
  double s = 0.0;
  const int trials = 2000;
  for (int j = 0; j < trials; ++j) {
    sim::ImuSynthesizer imu(c, tr, 3, static_cast<std::uint32_t>(j));
    while (imu.hasNext()) imu.next();
    s += imu.errorState().gyro_rw_s.squaredNorm();
  }
  // Then the end values are N(0, K^2 T): sum of squares / (K^2 T) is chi-square(3 x trials)
  const Interval chi = chi2Interval(3.0 * trials);
  EXPECT_GT(s / (K * K * T), chi.lo);
  EXPECT_LT(s / (K * K * T), chi.hi);
}

// ---------------------------------------------------------------------------------------------
// IMU: deterministic error terms

TEST(ImuQuantisation, OutputsAreLsbMultiplesWithUniformErrorWithinHalfAnLsb) {
  // Given MPU-6050 LSBs (131 LSB/(deg/s) at 250 deg/s, 16384 LSB/g at 2 g) and its white noise,
  // whose per-sample sigma (4.6 and 46 LSB) makes the rounding error uniform
  sim::ImuConfig c = mpu6050White(50.0);
  c.errors.gyro_lsb = kDeg / 131.0;
  c.errors.gyro_full_scale = 250.0 * kDeg;
  c.errors.accel_lsb = kG0 / 16384.0;
  c.errors.accel_full_scale = 2.0 * kG0;
  const double dt = 0.02;
  const sim::Trajectory tr = staticTrajectory(dt, 200.0, {0.1, -0.2, 1.0});
  sim::ImuSynthesizer imu(c, tr, 11, 0);
  constexpr int kBins = 10;
  std::vector<double> counts(kBins, 0.0);
  double n = 0.0;
  while (imu.hasNext()) {
    const nav::ImuIncrement inc = imu.next();
    for (int kind = 0; kind < 2; ++kind) {
      const double lsb = kind == 0 ? c.errors.gyro_lsb : c.errors.accel_lsb;
      const Eigen::Vector3d reported = (kind == 0 ? inc.dtheta_b : inc.dvel_b) / dt;
      const Eigen::Vector3d raw = kind == 0 ? imu.lastGyroUnquantised() : imu.lastAccelUnquantised();
      for (int i = 0; i < 3; ++i) {
        // Then each output is an integer number of LSBs
        const double q = reported[i] / lsb;
        ASSERT_NEAR(q, std::round(q), 1e-6);
        // And the error is within half an LSB (plus the rounding of the products by dt)
        const double e = (reported[i] - raw[i]) / lsb;
        ASSERT_LE(std::abs(e), 0.5 + 1e-6);
        counts[std::min(kBins - 1, static_cast<int>((e + 0.5) * kBins))] += 1.0;
        n += 1.0;
      }
    }
  }
  // And it is uniform: Pearson chi-square over 10 equal bins, 9 degrees of freedom
  double chi2 = 0.0;
  for (double k : counts) chi2 += (k - n / kBins) * (k - n / kBins) / (n / kBins);
  EXPECT_LT(chi2, chi2Interval(kBins - 1).hi);
}

TEST(ImuSaturation, ReportedValuesClampAtFullScale) {
  // Given rates of +300, -400, +100 deg/s and specific forces of +30, -25, 9.8 m/s^2 against
  // 250 deg/s and 2 g full scales, with white noise
  const double dt = 0.02;
  const Eigen::Vector3d w_b = Eigen::Vector3d(300.0, -400.0, 100.0) * kDeg;
  const Eigen::Vector3d f_b(30.0, -25.0, 9.8);
  const sim::Trajectory tr = constantIncrements(dt, 500, w_b, f_b);
  for (const bool quantised : {true, false}) {
    sim::ImuConfig c = mpu6050White(50.0);
    c.errors.gyro_full_scale = 250.0 * kDeg;
    c.errors.accel_full_scale = 2.0 * kG0;
    c.errors.gyro_lsb = quantised ? kDeg / 131.0 : 0.0;
    c.errors.accel_lsb = quantised ? kG0 / 16384.0 : 0.0;
    // The largest reportable value: full scale itself, or the largest whole number of LSBs in it
    const double gmax = quantised ? std::floor(250.0 * 131.0) * c.errors.gyro_lsb : c.errors.gyro_full_scale;
    const double amax = quantised ? std::floor(2.0 * 16384.0) * c.errors.accel_lsb : c.errors.accel_full_scale;
    sim::ImuSynthesizer imu(c, tr, 5, 0);
    while (imu.hasNext()) {
      const nav::ImuIncrement inc = imu.next();
      const Eigen::Vector3d w = inc.dtheta_b / dt, f = inc.dvel_b / dt;
      // Then out-of-range axes sit exactly at +-full scale, in-range axes are untouched by it
      ASSERT_NEAR(w.x(), gmax, 1e-12);
      ASSERT_NEAR(w.y(), -gmax, 1e-12);
      ASSERT_LT(std::abs(w.z() - w_b.z()), 6.0 * 0.005 * kDeg / std::sqrt(dt) + c.errors.gyro_lsb);
      ASSERT_NEAR(f.x(), amax, 1e-12);
      ASSERT_NEAR(f.y(), -amax, 1e-12);
      ASSERT_LT(std::abs(f.z() - f_b.z()), 6.0 * 400e-6 * kG0 / std::sqrt(dt) + c.errors.accel_lsb);
    }
  }
}

TEST(ImuScaleAndMisalignment, ApplyAsIdentityPlusSPlusMInSensorAxes) {
  // Given scale-factor, misalignment and g-sensitivity errors only, a tilted mounting and constant
  // body rate and specific force
  sim::ImuConfig c;
  c.mounting_rpy = Eigen::Vector3d(10.0, -5.0, 30.0) * kDeg;
  c.errors.gyro_scale_sigma = Eigen::Vector3d(0.01, 0.02, 0.03);
  c.errors.accel_scale_sigma = Eigen::Vector3d(0.03, 0.02, 0.01);
  c.errors.gyro_misalign_sigma = 0.02;
  c.errors.accel_misalign_sigma = 0.01;
  c.errors.gyro_g_sensitivity = 1e-3;
  const double dt = 0.02;
  const Eigen::Vector3d w_b(0.3, -0.2, 0.5), f_b(1.0, 2.0, 9.8);
  const sim::Trajectory tr = constantIncrements(dt, 20, w_b, f_b);
  sim::ImuSynthesizer imu(c, tr, 17, 4);
  const sim::ImuTrialConstants& k = imu.constants();
  // Then S is diagonal and M has a zero diagonal
  EXPECT_TRUE(k.gyro_scale.isDiagonal(0.0));
  EXPECT_TRUE(k.accel_scale.isDiagonal(0.0));
  EXPECT_TRUE(k.gyro_misalign.diagonal().isZero(0.0));
  EXPECT_TRUE(k.accel_misalign.diagonal().isZero(0.0));
  // And the outputs are (I + S + M) R_sb x + G R_sb f, sample after sample
  const Eigen::Matrix3d R_sb = imu.R_bs().transpose();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d w_expect = (I + k.gyro_scale + k.gyro_misalign) * R_sb * w_b + k.gyro_g_sensitivity * R_sb * f_b;
  const Eigen::Vector3d f_expect = (I + k.accel_scale + k.accel_misalign) * R_sb * f_b;
  while (imu.hasNext()) {
    const nav::ImuIncrement inc = imu.next();
    ASSERT_LT((inc.dtheta_b / dt - w_expect).norm(), 1e-14);
    ASSERT_LT((inc.dvel_b / dt - f_expect).norm(), 1e-13);
  }
}

TEST(ImuScaleAndMisalignment, MountingRotationFollowsTheDocumentedSequence) {
  // A +90 deg yaw (right-handed about up) puts the sensor x axis on the body forward axis; a
  // +90 deg roll about the forward axis puts the sensor z axis on the body right axis.
  const Eigen::Matrix3d yaw = sim::mountingRotation(Eigen::Vector3d(0.0, 0.0, 90.0 * kDeg));
  EXPECT_LT((yaw * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  const Eigen::Matrix3d roll = sim::mountingRotation(Eigen::Vector3d(90.0 * kDeg, 0.0, 0.0));
  EXPECT_LT((roll * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  const Eigen::Matrix3d pitch = sim::mountingRotation(Eigen::Vector3d(0.0, 90.0 * kDeg, 0.0));
  EXPECT_LT((pitch * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(ImuScaleAndMisalignment, PerTrialConstantsHaveTheConfiguredSpread) {
  // Given 2000 trials' draws
  sim::ImuConfig c = everythingOn();
  const sim::Trajectory tr = staticTrajectory(0.02, 0.02);
  const int trials = 2000;
  double s_scale = 0.0, s_mis = 0.0, s_gs = 0.0, s_bias = 0.0;
  for (int j = 0; j < trials; ++j) {
    const sim::ImuSynthesizer imu(c, tr, 8, static_cast<std::uint32_t>(j));
    const sim::ImuTrialConstants& k = imu.constants();
    s_scale += (k.gyro_scale.diagonal().array() / c.errors.gyro_scale_sigma.array()).square().sum();
    s_mis += (k.gyro_misalign / c.errors.gyro_misalign_sigma).squaredNorm();
    s_gs += (k.gyro_g_sensitivity / c.errors.gyro_g_sensitivity).squaredNorm();
    s_bias += (k.gyro_turn_on_s.array() / c.errors.gyro_turn_on.array()).square().sum();
  }
  // Then each normalised sum of squares is chi-square with (entries x trials) degrees of freedom
  const std::vector<std::pair<double, double>> cases = {{s_scale, 3.0 * trials}, {s_mis, 6.0 * trials},
                                                        {s_gs, 9.0 * trials}, {s_bias, 3.0 * trials}};
  for (const auto& [s, dof] : cases) {
    const Interval chi = chi2Interval(dof);
    EXPECT_GT(s, chi.lo) << dof;
    EXPECT_LT(s, chi.hi) << dof;
  }
}

TEST(ImuErrorState, BiasStateIsTheOutputErrorInBodyAxes) {
  // Given a turn-on bias only (so the output error equals the bias exactly) and a tilted mounting
  sim::ImuConfig c;
  c.mounting_rpy = Eigen::Vector3d(5.0, 10.0, -40.0) * kDeg;
  c.errors.gyro_turn_on = Eigen::Vector3d::Constant(0.02);
  c.errors.accel_turn_on = Eigen::Vector3d::Constant(0.3);
  const double dt = 0.02;
  const sim::Trajectory tr = staticTrajectory(dt, 1.0, {0.05, 0.1, 2.0});
  sim::ImuSynthesizer imu(c, tr, 21, 2);
  while (imu.hasNext()) {
    const nav::ImuIncrement inc = imu.next();
    // Then the exposed body-axis bias is R_bs (reported - true) in sensor axes
    const sim::TruthSample& s = tr[imu.index()];
    const Eigen::Vector3d gyro_err_b = imu.R_bs() * (inc.dtheta_b / dt) - s.imu.dtheta_b / dt;
    const Eigen::Vector3d accel_err_b = imu.R_bs() * (inc.dvel_b / dt) - s.imu.dvel_b / dt;
    ASSERT_LT((imu.errorState().gyro_bias_b - gyro_err_b).norm(), 1e-14);
    ASSERT_LT((imu.errorState().accel_bias_b - accel_err_b).norm(), 1e-12);
    ASSERT_DOUBLE_EQ(imu.errorState().t, s.state.t);
  }
}

TEST(ImuSynthesizer, RejectsAMismatchedRateAndReadingPastTheEnd) {
  const sim::Trajectory tr = staticTrajectory(0.02, 0.04);
  sim::ImuConfig c;
  c.rate_hz = 100.0;
  EXPECT_THROW(sim::ImuSynthesizer(c, tr, 1, 0), std::runtime_error);
  c.rate_hz = 50.0;
  c.errors.gyro_gm_sigma = Eigen::Vector3d::Constant(1e-4);
  c.errors.gyro_gm_tau = Eigen::Vector3d::Zero();
  EXPECT_THROW(sim::ImuSynthesizer(c, tr, 1, 0), std::runtime_error);
  c.errors.gyro_gm_tau = Eigen::Vector3d::Constant(10.0);
  sim::ImuSynthesizer imu(c, tr, 1, 0);
  imu.next();
  imu.next();
  EXPECT_FALSE(imu.hasNext());
  EXPECT_THROW(imu.next(), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// Determinism

TEST(ImuDeterminism, TrialDataDoNotDependOnOtherTrialsOrThreadCount) {
  const sim::ImuConfig c = everythingOn();
  const sim::Trajectory tr = staticTrajectory(0.02, 60.0);
  // Given trial 5 generated alone
  const std::vector<nav::ImuIncrement> alone = runImu(c, tr, 77, 5);
  // When trials 0-4 are generated first, and when another trial is interleaved sample by sample
  for (std::uint32_t j = 0; j < 5; ++j) runImu(c, tr, 77, j);
  const std::vector<nav::ImuIncrement> after = runImu(c, tr, 77, 5);
  sim::ImuSynthesizer a(c, tr, 77, 5), b(c, tr, 77, 6);
  std::vector<nav::ImuIncrement> interleaved;
  while (a.hasNext()) {
    interleaved.push_back(a.next());
    b.next();
  }
  // Then the data are bitwise identical, and another trial differs
  EXPECT_TRUE(bitwiseEqual(alone, after));
  EXPECT_TRUE(bitwiseEqual(alone, interleaved));
  EXPECT_FALSE(bitwiseEqual(alone, runImu(c, tr, 77, 6)));

  // And an OpenMP loop over 8 trials gives the same bits on one thread and on two
  const int n = 8;
  std::vector<std::vector<nav::ImuIncrement>> one(n), two(n);
  int threads_seen = 0;
  for (const int threads : {1, 2}) {
    auto& out = threads == 1 ? one : two;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (int j = 0; j < n; ++j) {
      // Trials in reverse on the second pass, so the order of generation differs too
      const int trial = threads == 1 ? j : n - 1 - j;
      out[trial] = runImu(c, tr, 77, static_cast<std::uint32_t>(trial));
#pragma omp critical
      threads_seen = std::max(threads_seen, omp_get_num_threads());
    }
  }
  EXPECT_EQ(threads_seen, 2);
  for (int j = 0; j < n; ++j) EXPECT_TRUE(bitwiseEqual(one[j], two[j])) << "trial " << j;
  EXPECT_TRUE(bitwiseEqual(one[5], alone));
}

// ---------------------------------------------------------------------------------------------
// GPS

namespace {

sim::GpsConfig quietGps() {
  sim::GpsConfig g;
  g.pos_sigma_h = 0.0;
  g.pos_sigma_v = 0.0;
  g.vel_sigma = 0.0;
  g.gm_sigma_h = 0.0;
  g.gm_sigma_v = 0.0;
  return g;
}

std::vector<sim::GpsMeasurement> runGps(const sim::GpsConfig& g, const sim::Trajectory& tr, std::uint64_t seed,
                                        std::uint32_t trial) {
  sim::GpsSynthesizer gps(g, tr, seed, trial);
  std::vector<sim::GpsMeasurement> out;
  sim::GpsMeasurement m;
  while (gps.next(m)) out.push_back(m);
  return out;
}

}  // namespace

TEST(Gps, NoFixInsideOutagesAndLatencyShiftsArrival) {
  // Given a 300 s drive, 1 Hz fixes, outages [50, 80) and [200, 210.5) s and 0.2 s latency
  sim::GpsConfig g;
  g.latency = 0.2;
  g.gm_sigma_h = 2.0;
  g.gm_sigma_v = 3.0;
  g.outages = {{50.0, 30.0}, {200.0, 10.5}};
  const sim::Trajectory tr = staticTrajectory(0.02, 300.0);
  const std::vector<sim::GpsMeasurement> fixes = runGps(g, tr, 4, 1);
  // Then fixes come at j / rate for j = 1..300, except the 30 + 11 inside the windows
  EXPECT_EQ(fixes.size(), 300u - 30u - 11u);
  double last = 0.0;
  for (const sim::GpsMeasurement& m : fixes) {
    EXPECT_FALSE(m.fix.t >= 50.0 && m.fix.t < 80.0) << m.fix.t;
    EXPECT_FALSE(m.fix.t >= 200.0 && m.fix.t < 210.5) << m.fix.t;
    EXPECT_GT(m.fix.t, last);
    EXPECT_DOUBLE_EQ(m.fix.t, std::round(m.fix.t));
    EXPECT_DOUBLE_EQ(m.t_arrival, m.fix.t + 0.2);
    last = m.fix.t;
  }
  // And the errors after an outage are those of the same trial without outages (the GM error and
  // the draws kept running through the outage)
  sim::GpsConfig no_outage = g;
  no_outage.outages.clear();
  const std::vector<sim::GpsMeasurement> all = runGps(no_outage, tr, 4, 1);
  ASSERT_EQ(all.size(), 300u);
  for (const sim::GpsMeasurement& m : fixes) {
    const auto j = static_cast<std::size_t>(std::llround(m.fix.t)) - 1;
    ASSERT_EQ(m.pos_error_enu, all[j].pos_error_enu) << m.fix.t;
  }
}

TEST(Gps, WhiteErrorsMatchTheConfiguredSigmas) {
  // Given white errors only (1.5 m, 3 m, 0.1 m/s), 4 trials of a 1 h static drive
  sim::GpsConfig g = quietGps();
  g.pos_sigma_h = 1.5;
  g.pos_sigma_v = 3.0;
  g.vel_sigma = 0.1;
  const sim::Trajectory tr = staticTrajectory(0.5, 3600.0);
  Eigen::Vector3d pos2 = Eigen::Vector3d::Zero(), vel2 = Eigen::Vector3d::Zero();
  double n = 0.0;
  for (std::uint32_t trial = 0; trial < 4; ++trial) {
    for (const sim::GpsMeasurement& m : runGps(g, tr, 12, trial)) {
      // The error measured from the fix itself, against the truth
      const Eigen::Vector3d e = nav::earth::enuOffset(kLat, kLon, kH, m.fix.lat, m.fix.lon, m.fix.h);
      ASSERT_LT((e - m.pos_error_enu).norm(), 1e-4);
      ASSERT_LT((m.fix.v_l - m.vel_error_enu).norm(), 1e-12);  // truth velocity is zero
      ASSERT_FALSE(m.outlier);
      ASSERT_EQ(m.fix.pos_std_enu, Eigen::Vector3d(1.5, 1.5, 3.0));
      ASSERT_EQ(m.fix.vel_std_enu, Eigen::Vector3d::Constant(0.1));
      pos2 += e.cwiseAbs2();
      vel2 += m.fix.v_l.cwiseAbs2();
      n += 1.0;
    }
  }
  ASSERT_EQ(n, 4.0 * 3600.0);
  // Then sum e^2 / sigma^2 per axis is chi-square(n)
  const Interval chi = chi2Interval(n);
  const Eigen::Vector3d pos_sigma(1.5, 1.5, 3.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(pos2[i] / (pos_sigma[i] * pos_sigma[i]), chi.lo) << "position axis " << i;
    EXPECT_LT(pos2[i] / (pos_sigma[i] * pos_sigma[i]), chi.hi) << "position axis " << i;
    EXPECT_GT(vel2[i] / 0.01, chi.lo) << "velocity axis " << i;
    EXPECT_LT(vel2[i] / 0.01, chi.hi) << "velocity axis " << i;
  }
}

TEST(Gps, GaussMarkovErrorIsStationaryAndReportedInQuadrature) {
  // Given a GM position error (2 m horizontal, 4 m vertical, 60 s) and white noise 1.5 / 3 m
  sim::GpsConfig g = quietGps();
  g.pos_sigma_h = 1.5;
  g.pos_sigma_v = 3.0;
  g.gm_sigma_h = 2.0;
  g.gm_sigma_v = 4.0;
  g.gm_tau = 60.0;
  const sim::Trajectory tr = staticTrajectory(1.0, 30.0);
  // Then the reported sigma is sqrt(white^2 + GM^2), unless overridden
  {
    sim::GpsSynthesizer gps(g, tr, 1, 0);
    sim::GpsMeasurement m;
    ASSERT_TRUE(gps.next(m));
    EXPECT_DOUBLE_EQ(m.fix.pos_std_enu.x(), 2.5);
    EXPECT_DOUBLE_EQ(m.fix.pos_std_enu.z(), 5.0);
    sim::GpsConfig over = g;
    over.reported_pos_sigma_h = 7.0;
    over.reported_vel_sigma = 0.3;
    sim::GpsSynthesizer gps2(over, tr, 1, 0);
    ASSERT_TRUE(gps2.next(m));
    EXPECT_EQ(m.fix.pos_std_enu, Eigen::Vector3d(7.0, 7.0, 5.0));
    EXPECT_EQ(m.fix.vel_std_enu, Eigen::Vector3d::Constant(0.3));
  }
  // And the total error at t = 30 s over 3000 trials has variance white^2 + GM^2 (GM stationary from t = 0)
  const int trials = 3000;
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (int j = 0; j < trials; ++j) s += runGps(g, tr, 2, static_cast<std::uint32_t>(j)).back().pos_error_enu.cwiseAbs2();
  const Interval chi = chi2Interval(trials);
  const Eigen::Vector3d var(2.5 * 2.5, 2.5 * 2.5, 25.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(s[i] / var[i], chi.lo) << i;
    EXPECT_LT(s[i] / var[i], chi.hi) << i;
  }
}

TEST(Gps, LeverArmMovesTheAntenna) {
  // Given a vehicle heading east (azimuth 90 deg), level, turning at 0.5 rad/s about its up
  // axis, with the antenna 0.5 m right, 1 m forward and 1.5 m up, and error-free GPS
  const double r = 0.5;
  const Eigen::Matrix3d R_lb = nav::rotationLbFromEuler({0.0, 0.0, 90.0 * kDeg});
  const Eigen::Vector3d w_b = R_lb.transpose() * nav::earth::omegaIeL(kLat) + Eigen::Vector3d(0.0, 0.0, r);
  std::vector<sim::TruthSample> s(11);
  for (std::size_t k = 0; k < s.size(); ++k) {
    s[k].state = {static_cast<double>(k) * 0.1, kLat, kLon, kH, Eigen::Vector3d::Zero(), Eigen::Quaterniond(R_lb)};
    s[k].omega_ib_b = w_b;
  }
  const sim::Trajectory tr(0.1, std::move(s));
  sim::GpsConfig g = quietGps();
  g.lever_arm_b = Eigen::Vector3d(0.5, 1.0, 1.5);
  const std::vector<sim::GpsMeasurement> fixes = runGps(g, tr, 1, 0);
  ASSERT_EQ(fixes.size(), 1u);
  const nav::GpsFix& f = fixes[0].fix;
  // Then the antenna is 1 m east (forward), 0.5 m south (right) and 1.5 m up of the reference point
  const Eigen::Vector3d d = nav::earth::enuOffset(kLat, kLon, kH, f.lat, f.lon, f.h);
  EXPECT_LT((d - Eigen::Vector3d(1.0, -0.5, 1.5)).norm(), 1e-6);
  // And it moves at omega x l: (0, 0, r) x (0.5, 1, 1.5) = (-r, 0.5 r, 0) body = (0.5 r E, r N, 0)
  EXPECT_LT((f.v_l - Eigen::Vector3d(0.5 * r, r, 0.0)).norm(), 1e-12);
}

TEST(Gps, FixTimesBetweenSamplesInterpolateTheTruth) {
  // Given a truth sampled every 0.3 s, moving north at a constant 10 m/s (latitude linear in time)
  const double dt = 0.3, v = 10.0;
  const nav::earth::Radii radii = nav::earth::radii(kLat);
  std::vector<sim::TruthSample> s(11);
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double t = static_cast<double>(k) * dt;
    s[k].state = {t, kLat + v * t / (radii.M + kH), kLon, kH, Eigen::Vector3d(0.0, v, 0.0), Eigen::Quaterniond::Identity()};
  }
  const sim::Trajectory tr(dt, std::move(s));
  // When error-free fixes come at 1, 2, 3 s (between samples)
  const std::vector<sim::GpsMeasurement> fixes = runGps(quietGps(), tr, 1, 0);
  ASSERT_EQ(fixes.size(), 3u);
  // Then each position is the linear interpolation, exact for this motion
  for (const sim::GpsMeasurement& m : fixes)
    EXPECT_NEAR((m.fix.lat - kLat) * (radii.M + kH), v * m.fix.t, 1e-6) << m.fix.t;
}

TEST(Gps, OutliersAppearAtTheConfiguredRateWithTheConfiguredSize) {
  // Given outliers only: probability 0.05 per fix, 30 m, over 4 x 3600 fixes
  sim::GpsConfig g = quietGps();
  g.outlier_rate = 0.05;
  g.outlier_size = 30.0;
  const sim::Trajectory tr = staticTrajectory(1.0, 3600.0);
  double n = 0.0, k = 0.0;
  constexpr int kSectors = 8;
  std::vector<double> sectors(kSectors, 0.0);
  for (std::uint32_t trial = 0; trial < 4; ++trial) {
    for (const sim::GpsMeasurement& m : runGps(g, tr, 31, trial)) {
      n += 1.0;
      if (!m.outlier) {
        ASSERT_EQ(m.pos_error_enu, Eigen::Vector3d::Zero());
        continue;
      }
      k += 1.0;
      // Then every outlier is a horizontal offset of the configured size
      const Eigen::Vector3d e = nav::earth::enuOffset(kLat, kLon, kH, m.fix.lat, m.fix.lon, m.fix.h);
      ASSERT_NEAR(e.head<2>().norm(), 30.0, 1e-3);
      ASSERT_NEAR(e.z(), 0.0, 1e-3);
      const double az = nav::wrapTwoPi(std::atan2(e.x(), e.y()));
      sectors[std::min(kSectors - 1, static_cast<int>(az / (2.0 * std::numbers::pi) * kSectors))] += 1.0;
    }
  }
  // And their count is inside the 99.9 % binomial interval
  const boost::math::binomial bin(n, 0.05);
  EXPECT_GE(k, boost::math::quantile(bin, 0.0005));
  EXPECT_LE(k, boost::math::quantile(boost::math::complement(bin, 0.0005)));
  // And their direction is uniform (Pearson chi-square over 8 sectors, 7 degrees of freedom)
  double chi2 = 0.0;
  for (double c : sectors) chi2 += (c - k / kSectors) * (c - k / kSectors) / (k / kSectors);
  EXPECT_LT(chi2, chi2Interval(kSectors - 1).hi);
}

TEST(Gps, TrialDataDoNotDependOnOtherTrials) {
  sim::GpsConfig g;
  g.gm_sigma_h = 1.0;
  g.outlier_rate = 0.1;
  g.outlier_size = 10.0;
  const sim::Trajectory tr = staticTrajectory(1.0, 100.0);
  const auto alone = runGps(g, tr, 9, 5);
  for (std::uint32_t j = 0; j < 5; ++j) runGps(g, tr, 9, j);
  const auto after = runGps(g, tr, 9, 5);
  ASSERT_EQ(alone.size(), after.size());
  for (std::size_t i = 0; i < alone.size(); ++i) {
    ASSERT_EQ(alone[i].fix.lat, after[i].fix.lat);
    ASSERT_EQ(alone[i].fix.lon, after[i].fix.lon);
    ASSERT_EQ(alone[i].fix.h, after[i].fix.h);
    ASSERT_EQ(alone[i].fix.v_l, after[i].fix.v_l);
  }
}
