// Monte Carlo statistics (analysis/consistency): chi-square bounds, NEES, the per-epoch and the
// outage accumulators. Thresholds are statistical bounds (binomial at 99.9 % two-sided, or 5 sigma
// of a sample mean), published table values at their printed precision, or exact arithmetic on
// hand-checked examples. Seeds are fixed.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "analysis/consistency.hpp"

namespace {

using analysis::Channel;
using analysis::EpochRecord;
using analysis::NeesGroup;
using analysis::index;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLat = 30.093283 * kDeg, kH = 101.4;  // the paper's start point (references.md)

// ---------------------------------------------------------------------------------------------
// Chi-square bounds.

TEST(ChiSquareBounds, GivenOneRunOfThreeDof_ThenMatchesTheTableValues) {
  // chi2inv(0.025, 3) = 0.2158, chi2inv(0.975, 3) = 9.3484 (standard tables, 4 decimals).
  const auto b = analysis::chiSquareBounds(3.0, 1);
  EXPECT_NEAR(b.lower, 0.2158, 5e-5);
  EXPECT_NEAR(b.upper, 9.3484, 5e-5);
}

TEST(ChiSquareBounds, GivenFiftyRunsOfTwoDof_ThenIsTheTableIntervalOfOneHundredDofOverFifty) {
  // chi2inv(0.025, 100) = 74.222, chi2inv(0.975, 100) = 129.561 (tables, 3 decimals); the
  // Bar-Shalom et al. sec. 5.4 example of N = 50 runs of a 2-state filter.
  const auto b = analysis::chiSquareBounds(2.0, 50);
  EXPECT_NEAR(b.lower, 74.222 / 50.0, 5e-4 / 50.0);
  EXPECT_NEAR(b.upper, 129.561 / 50.0, 5e-4 / 50.0);
}

TEST(ChiSquareBounds, GivenHundredRunsOfFifteenDof_ThenAgreesWithWilsonHilferty) {
  // Wilson-Hilferty: chi2inv(p, k) ~ k (1 - 2/(9k) + z_p sqrt(2/(9k)))^3. Against the tables at
  // k = 100 its error at the 2.5 % points is 8e-5 (lower) and 2.3e-5 (upper) relative, and it
  // shrinks as k grows, so 1e-4 relative is a safe bound at k = 1500.
  const double k = 1500.0, a = 2.0 / (9.0 * k);
  const double z = 1.959963984540054;  // standard normal 97.5 % point
  const double lo = k * std::pow(1.0 - a - z * std::sqrt(a), 3) / 100.0;
  const double hi = k * std::pow(1.0 - a + z * std::sqrt(a), 3) / 100.0;
  const auto b = analysis::chiSquareBounds(15.0, 100);
  EXPECT_NEAR(b.lower / lo, 1.0, 1e-4);
  EXPECT_NEAR(b.upper / hi, 1.0, 1e-4);
  // And the other confidence levels go the right way.
  const auto b99 = analysis::chiSquareBounds(15.0, 100, 0.99);
  EXPECT_LT(b99.lower, b.lower);
  EXPECT_GT(b99.upper, b.upper);
}

TEST(ChiSquareBounds, GivenMixedDof_ThenTheTotalDofFormMatchesTheEqualDofForm) {
  const auto a = analysis::chiSquareBounds(6.0, 40);
  const auto b = analysis::chiSquareBoundsTotalDof(240.0, 40);
  EXPECT_DOUBLE_EQ(a.lower, b.lower);
  EXPECT_DOUBLE_EQ(a.upper, b.upper);
}

TEST(ChiSquareBounds, GivenInvalidArguments_ThenThrows) {
  EXPECT_THROW(analysis::chiSquareBounds(0.0, 10), std::runtime_error);
  EXPECT_THROW(analysis::chiSquareBounds(3.0, 0), std::runtime_error);
  EXPECT_THROW(analysis::chiSquareBounds(3.0, 10, 1.0), std::runtime_error);
  EXPECT_THROW(analysis::chiSquareBounds(3.0, 10, 0.0), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// NEES.

TEST(Nees, GivenDiagonalCovariance_ThenIsTheSumOfSquaredNormalisedErrors) {
  Eigen::Vector2d e(1.0, 2.0);
  Eigen::Matrix2d P = Eigen::Vector2d(4.0, 1.0).asDiagonal();
  const auto r = analysis::nees(e, P);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value, 0.25 + 4.0, 1e-14);
}

TEST(Nees, GivenCorrelatedCovariance_ThenMatchesTheHandInverse) {
  // P = [2 1; 1 2], P^-1 = [2 -1; -1 2] / 3, e = (1, 1): e' P^-1 e = 2/3.
  Eigen::Vector2d e(1.0, 1.0);
  Eigen::Matrix2d P;
  P << 2.0, 1.0, 1.0, 2.0;
  const auto r = analysis::nees(e, P);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value, 2.0 / 3.0, 1e-15);
}

// A 15-state covariance in the filter's native units (rad, m, m/s, rad, rad/s, m/s^2) with
// strong correlations, as P = L L' with L = S Lc (S: the sigmas, Lc: a Cholesky factor of a
// random correlation matrix).
// n = 15, or 24 with the GPS-error (metres) and scale-factor blocks after the fifteen.
Eigen::MatrixXd filterLikeCholesky(std::mt19937_64& rng, int n = 15) {
  Eigen::VectorXd s(n);
  s.head(15) << 1e-6, 1.2e-6, 3.0, 0.1, 0.1, 0.2, 5e-3, 5e-3, 2e-2, 1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 2e-2;
  if (n == 24) s.tail(9) << 1.5, 1.5, 3.0, 1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 2e-3;
  std::normal_distribution<double> gauss;
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = gauss(rng);
  Eigen::MatrixXd C = A * A.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd d = C.diagonal().cwiseSqrt().cwiseInverse();
  C = d.asDiagonal() * C * d.asDiagonal();
  const Eigen::MatrixXd Lc = C.llt().matrixL();
  return s.asDiagonal() * Lc;
}

TEST(Nees, GivenErrorLwAndCovarianceLLt_ThenIsTheSquaredNormOfW) {
  // e = L w, P = L L'  =>  e' P^-1 e = w' w exactly, whatever the units of the rows of L.
  std::mt19937_64 rng(11);
  const Eigen::MatrixXd L = filterLikeCholesky(rng);
  Eigen::VectorXd w(15);
  std::normal_distribution<double> gauss;
  for (int i = 0; i < 15; ++i) w(i) = gauss(rng);
  const Eigen::VectorXd e = L * w;
  const Eigen::MatrixXd P = L * L.transpose();
  const auto r = analysis::nees(e, P);
  ASSERT_TRUE(r.ok()) << analysis::toString(r.status);
  EXPECT_NEAR(r.value / w.squaredNorm(), 1.0, 1e-9);

  // Converting lat/lon to metres changes nothing (NEES is invariant to D e, D P D).
  const Eigen::VectorXd D = analysis::errorStateToMetresScale(15, kLat, kH);
  const auto rm = analysis::nees(D.cwiseProduct(e), D.asDiagonal() * P * D.asDiagonal());
  ASSERT_TRUE(rm.ok());
  EXPECT_NEAR(rm.value / r.value, 1.0, 1e-12);
}

TEST(Nees, GivenBadCovariances_ThenReportsFailureNotAValue) {
  const Eigen::Vector2d e(1.0, -1.0);
  Eigen::Matrix2d singular;
  singular << 1.0, 1.0, 1.0, 1.0;
  const auto rs = analysis::nees(e, singular);
  EXPECT_FALSE(rs.ok());
  EXPECT_TRUE(std::isnan(rs.value));

  Eigen::Matrix2d indefinite;
  indefinite << 1.0, 2.0, 2.0, 1.0;
  EXPECT_EQ(analysis::nees(e, indefinite).status, analysis::NeesStatus::kNotPositiveDefinite);

  Eigen::Matrix2d zero_var;
  zero_var << 1.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(analysis::nees(e, zero_var).status, analysis::NeesStatus::kBadInput);

  Eigen::Matrix2d nan_cov = Eigen::Matrix2d::Identity();
  nan_cov(1, 0) = std::nan("");
  EXPECT_EQ(analysis::nees(e, nan_cov).status, analysis::NeesStatus::kBadInput);

  // Correlation 1 - 1e-14: condition number ~ 2e14, rejected.
  Eigen::Matrix2d near_singular;
  near_singular << 1.0, 1.0 - 1e-14, 1.0 - 1e-14, 1.0;
  EXPECT_FALSE(analysis::nees(e, near_singular).ok());

  // Correlation 0.999999 is still well enough conditioned (cond ~ 2e6): e' P^-1 e by hand:
  // with P = [1 r; r 1], e = (1, -1): 2 / (1 - r).
  Eigen::Matrix2d strong;
  strong << 1.0, 0.999999, 0.999999, 1.0;
  const auto r = analysis::nees(e, strong);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value / (2.0 / (1.0 - 0.999999)), 1.0, 1e-8);

  EXPECT_THROW(analysis::nees(Eigen::Vector3d::Ones(), Eigen::Matrix2d::Identity()), std::runtime_error);
}

TEST(SetErrorsFromState, GivenALatitudeError_ThenTheNorthErrorIsItTimesTheMeridianRadius) {
  Eigen::VectorXd e = Eigen::VectorXd::Zero(9);
  e(0) = 1e-6;              // dlat [rad]
  e(2) = -2.0;              // dh [m]
  e(3) = 0.5;               // dvE
  e(8) = 0.01;              // eps_U [rad]
  EpochRecord r;
  analysis::setErrorsFromState(r, e, kLat, kH);
  // The WGS-84 meridian radius lies between 6335 km (equator) and 6400 km (pole).
  EXPECT_GT(r.pos_err_enu_m[1], 6.335);
  EXPECT_LT(r.pos_err_enu_m[1], 6.400);
  EXPECT_EQ(r.pos_err_enu_m[0], 0.0);
  EXPECT_EQ(r.pos_err_enu_m[2], -2.0);
  EXPECT_EQ(r.vel_err_enu_mps[0], 0.5);
  EXPECT_NEAR(r.att_err_enu_deg[2], 0.01 / kDeg, 1e-12);
  EXPECT_FALSE(r.nees[0].present());
  EXPECT_TRUE(std::isnan(r.pos_sigma_enu_m[0]));
}

// ---------------------------------------------------------------------------------------------
// EpochStatistics on hand-checked data.

EpochRecord blank(std::int64_t trial, double t) {
  EpochRecord r;
  r.trial = trial;
  r.t = t;
  return r;
}

TEST(EpochStatistics, GivenThreeTrials_ThenMeanRmsSigmaAndAneesAreTheHandValues) {
  analysis::EpochStatistics stats;
  const std::array<std::array<double, 3>, 3> pos = {{{3, 4, -1}, {0, 0, 2}, {6, 8, 2}}};
  const double nees3[3] = {1.0, 2.0, 6.0};
  for (int i = 0; i < 3; ++i) {
    EpochRecord r = blank(i, 0.0);
    r.pos_err_enu_m = pos[i];
    r.pos_sigma_enu_m = {3.0, 4.0, 1.0};
    r.nees[index(NeesGroup::kPosition)] = {nees3[i], 3};
    r.nees[index(NeesGroup::kState)] = {i == 2 ? analysis::kNaN : 10.0, 15};  // trial 2: failed solve
    if (i == 0) r.nis = {4.0, 6};
    if (i == 1) r.nis = {2.0, 3};
    stats.add(r);
  }
  const auto s = stats.summary();
  ASSERT_EQ(s.epochs.size(), 1u);
  const auto& e = s.epochs[0];
  EXPECT_EQ(e.records, 3);
  const auto& h = e.channels[index(Channel::kPosHorizontal)];  // 5, 0, 10
  EXPECT_EQ(h.count, 3);
  EXPECT_DOUBLE_EQ(h.mean, 5.0);
  EXPECT_DOUBLE_EQ(h.rms, std::sqrt(125.0 / 3.0));
  EXPECT_DOUBLE_EQ(h.sigma_mean, 5.0);  // hypot(3, 4)
  const auto& u = e.channels[index(Channel::kPosU)];  // -1, 2, 2
  EXPECT_DOUBLE_EQ(u.mean, 1.0);
  EXPECT_DOUBLE_EQ(u.rms, std::sqrt(3.0));
  EXPECT_EQ(e.channels[index(Channel::kVelNorm)].count, 0);  // never given
  EXPECT_TRUE(std::isnan(e.channels[index(Channel::kVelNorm)].mean));

  const auto& p = e.nees[index(NeesGroup::kPosition)];
  EXPECT_EQ(p.count, 3);
  EXPECT_EQ(p.dof, 9);
  EXPECT_DOUBLE_EQ(p.average, 3.0);
  const auto b = analysis::chiSquareBounds(3.0, 3);
  EXPECT_EQ(p.lower, b.lower);
  EXPECT_EQ(p.upper, b.upper);
  EXPECT_TRUE(p.inside());

  const auto& st = e.nees[index(NeesGroup::kState)];
  EXPECT_EQ(st.count, 2);
  EXPECT_EQ(st.failed, 1);
  EXPECT_DOUBLE_EQ(st.average, 10.0);

  // NIS of a 6-row and a 3-row update: (4 + 2) / 2, bounds of chi-square(9) / 2.
  EXPECT_EQ(e.nis.count, 2);
  EXPECT_EQ(e.nis.dof, 9);
  EXPECT_DOUBLE_EQ(e.nis.average, 3.0);
  EXPECT_EQ(e.nis.lower, analysis::chiSquareBoundsTotalDof(9.0, 2).lower);
  EXPECT_EQ(s.anees[index(NeesGroup::kPosition)].all.epochs, 1);
  EXPECT_EQ(s.anees[index(NeesGroup::kPosition)].all.inside, 1);
  EXPECT_EQ(s.anees[index(NeesGroup::kVelocity)].all.epochs, 0);
}

TEST(EpochStatistics, GivenTrialsOfDifferentLengths_ThenEachEpochUsesItsOwnCountAndBounds) {
  // trial 0: epochs 0-4; trial 1: epochs 0-2 (stopped); trial 2: epochs 1-4 (missed epoch 0).
  analysis::EpochStatistics stats({0.0, 1.0});
  const std::vector<std::vector<int>> epochs = {{0, 1, 2, 3, 4}, {0, 1, 2}, {1, 2, 3, 4}};
  for (int i = 0; i < 3; ++i)
    for (int k : epochs[i]) {
      EpochRecord r = blank(i, k);
      r.nees[index(NeesGroup::kPosition)] = {3.0, 3};
      r.in_outage = k >= 3;
      stats.add(r);
    }
  const auto s = stats.summary();
  ASSERT_EQ(s.epochs.size(), 5u);
  const std::int64_t expected[5] = {2, 3, 3, 2, 2};
  for (std::size_t k = 0; k < 5; ++k) {
    const auto& p = s.epochs[k].nees[index(NeesGroup::kPosition)];
    EXPECT_EQ(p.count, expected[k]);
    EXPECT_EQ(p.lower, analysis::chiSquareBounds(3.0, static_cast<int>(expected[k])).lower);
  }
  EXPECT_EQ(s.trials, 3);
  const auto& f = s.anees[index(NeesGroup::kPosition)];
  EXPECT_EQ(f.all.epochs, 5);
  EXPECT_EQ(f.in_outage.epochs, 2);
  EXPECT_EQ(f.gps_available.epochs, 3);
}

TEST(EpochStatistics, GivenRecordsOutOfOrderOrOffTheGrid_ThenThrows) {
  analysis::EpochStatistics stats({0.0, 1.0});
  stats.add(blank(1, 0.0));
  stats.add(blank(1, 1.0));
  EXPECT_THROW(stats.add(blank(1, 1.0)), std::runtime_error);  // same epoch twice
  EXPECT_THROW(stats.add(blank(0, 2.0)), std::runtime_error);  // an earlier trial
  EXPECT_THROW(stats.add(blank(2, 0.5)), std::runtime_error);  // between grid points
  EXPECT_THROW(stats.add(blank(2, -1.0)), std::runtime_error); // before t0
  EXPECT_THROW(stats.add(blank(2, analysis::kNaN)), std::runtime_error);
  stats.add(blank(2, 0.0));
  stats.add(blank(3, 0.0));
  EXPECT_THROW(stats.add(blank(2, 1.0)), std::runtime_error);  // epoch-major order breaks the contract
}

// ---------------------------------------------------------------------------------------------
// EpochStatistics on a consistent (and an overconfident) Gaussian model.

struct GaussianModel {
  int trials = 200, epochs = 600;
  int outage_first = 200, outage_end = 260;  // in-outage epochs [first, end)
  double inflation = 1.0;                    // true errors = inflation x what P says
  int states = 15;                           // 15, or 24 (every optional layout block)
};

// One record per trial and epoch: e ~ N(0, inflation^2 P_k) with P_k = c_k P0, and at GPS epochs an
// innovation ~ N(0, inflation^2 S) of 6 rows, or of 3 (position only) for one trial-epoch in five.
analysis::EpochStatisticsSummary runGaussian(const GaussianModel& m) {
  std::mt19937_64 rng(20240611);
  const Eigen::MatrixXd L0 = filterLikeCholesky(rng, m.states);
  Eigen::MatrixXd S(6, 6);
  {
    Eigen::VectorXd s(6);
    s << 3.0, 3.0, 5.0, 0.1, 0.1, 0.2;
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(6, 6, [&]() { return std::normal_distribution<double>()(rng); });
    Eigen::MatrixXd C = A * A.transpose() + Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd d = C.diagonal().cwiseSqrt().cwiseInverse();
    S = s.asDiagonal() * (d.asDiagonal() * C * d.asDiagonal()) * s.asDiagonal();
  }
  const Eigen::MatrixXd LS6 = S.llt().matrixL();
  const Eigen::MatrixXd S3 = S.topLeftCorner(3, 3);
  const Eigen::MatrixXd LS3 = S3.llt().matrixL();

  analysis::EpochStatistics stats({0.0, 1.0}, 0.95, static_cast<std::size_t>(m.epochs));
  std::normal_distribution<double> gauss;
  Eigen::VectorXd z(m.states), z6(6);
  for (int i = 0; i < m.trials; ++i) {
    for (int k = 0; k < m.epochs; ++k) {
      const double c = 1.0 + k / 600.0;
      const Eigen::MatrixXd P = c * (L0 * L0.transpose());
      for (int j = 0; j < m.states; ++j) z(j) = gauss(rng);
      const Eigen::VectorXd e = m.inflation * std::sqrt(c) * (L0 * z);
      EpochRecord r;
      r.trial = i;
      r.t = k;
      r.in_outage = k >= m.outage_first && k < m.outage_end;
      analysis::setErrorsFromState(r, e, P, kLat, kH);
      if (!r.in_outage) {
        for (int j = 0; j < 6; ++j) z6(j) = gauss(rng);
        if ((i + k) % 5 == 0) {
          const Eigen::VectorXd v = m.inflation * (LS3 * z6.head(3));
          r.nis = {analysis::nees(v, S3).value, 3};
        } else {
          const Eigen::VectorXd v = m.inflation * (LS6 * z6);
          r.nis = {analysis::nees(v, S).value, 6};
        }
      }
      stats.add(r);
    }
  }
  return stats.summary();
}

// Two-sided 99.9 % range of the number of epochs inside a 95 % interval.
std::pair<double, double> binomialRange(std::int64_t epochs, double p = 0.95) {
  const boost::math::binomial_distribution<double> d(static_cast<double>(epochs), p);
  return {boost::math::quantile(d, 0.0005), boost::math::quantile(boost::math::complement(d, 0.0005))};
}

// The groups a layout of n states has: the 15-state ones, and the optional blocks with 24.
std::size_t groupsOf(int n) { return n == 24 ? index(NeesGroup::kAccelScale) + 1 : index(NeesGroup::kAccel) + 1; }

// Given records of a 24-state layout drawn from their own covariance, then every group, the
// GPS-error and scale-factor blocks too, has its ANEES inside on about 95 % of epochs; given a
// 15-state layout, the optional groups have no epoch at all.
TEST(EpochStatistics, GivenA24StateLayout_ThenItsOptionalBlocksAreScoredLikeTheCore) {
  GaussianModel m;
  m.states = 24;
  m.trials = 100;
  const auto s = runGaussian(m);
  for (std::size_t g = 0; g < groupsOf(24); ++g) {
    SCOPED_TRACE(analysis::toString(static_cast<NeesGroup>(g)));
    const auto& f = s.anees[g];
    ASSERT_EQ(f.all.epochs, 600);
    const auto [lo, hi] = binomialRange(f.all.epochs);
    EXPECT_GE(static_cast<double>(f.all.inside), lo);
    EXPECT_LE(static_cast<double>(f.all.inside), hi);
  }
  EXPECT_EQ(s.anees[index(NeesGroup::kGyroGSens)].all.epochs, 0);  // 24 states have no g-sensitivity block
  EXPECT_EQ(s.epochs[0].nees[index(NeesGroup::kState)].dof, 24 * 100);
  EXPECT_GT(s.epochs[0].channels[index(Channel::kGyroScaleX)].sigma_rms, 0.0);
  m.states = 15;
  const auto s15 = runGaussian(m);
  // The heading group (the up attitude error alone) exists in every layout.
  for (std::size_t g = groupsOf(15); g < analysis::kNeesGroups; ++g)
    EXPECT_EQ(s15.anees[g].all.epochs, g == index(NeesGroup::kHeading) ? 600 : 0) << analysis::toString(static_cast<NeesGroup>(g));
  const auto& h = s.anees[index(NeesGroup::kHeading)];
  ASSERT_EQ(h.all.epochs, 600);
  const auto [lo, hi] = binomialRange(h.all.epochs);
  EXPECT_GE(static_cast<double>(h.all.inside), lo);
  EXPECT_LE(static_cast<double>(h.all.inside), hi);
}

TEST(EpochStatistics, GivenAConsistentGaussianModel_ThenAneesIsInsideOnAboutNinetyFivePercentOfEpochs) {
  const GaussianModel m;
  const auto s = runGaussian(m);
  ASSERT_EQ(s.epochs.size(), 600u);
  for (std::size_t g = 0; g < groupsOf(m.states); ++g) {
    SCOPED_TRACE(analysis::toString(static_cast<NeesGroup>(g)));
    const auto& f = s.anees[g];
    ASSERT_EQ(f.all.epochs, 600);
    const auto [lo, hi] = binomialRange(f.all.epochs);
    EXPECT_GE(static_cast<double>(f.all.inside), lo);
    EXPECT_LE(static_cast<double>(f.all.inside), hi);
    EXPECT_GE(f.all.fraction, 0.90);  // the requirement's form of the same check
    ASSERT_EQ(f.in_outage.epochs, 60);
    const auto [lo_o, hi_o] = binomialRange(f.in_outage.epochs);
    EXPECT_GE(static_cast<double>(f.in_outage.inside), lo_o);
    EXPECT_LE(static_cast<double>(f.in_outage.inside), hi_o);
    EXPECT_EQ(f.gps_available.epochs, 540);
  }
  ASSERT_EQ(s.anis.all.epochs, 540);  // no NIS in the outage
  EXPECT_EQ(s.anis.in_outage.epochs, 0);
  const auto [lo, hi] = binomialRange(s.anis.all.epochs);
  EXPECT_GE(static_cast<double>(s.anis.all.inside), lo);
  EXPECT_LE(static_cast<double>(s.anis.all.inside), hi);

  // ANEES averages to the dof: each epoch's ANEES has variance 2 n / N; 5 sigma of the mean over
  // 600 epochs. The per-epoch mixed NIS dof average to 0.2 x 3 + 0.8 x 6 = 5.4.
  double sum_state = 0.0, sum_nis_ratio = 0.0, sum_ratio = 0.0;
  for (const auto& e : s.epochs) {
    sum_state += e.nees[index(NeesGroup::kState)].average;
    EXPECT_EQ(e.nees[index(NeesGroup::kState)].dof, 15 * 200);
    if (e.nis.present()) sum_nis_ratio += e.nis.average * static_cast<double>(e.nis.count) / static_cast<double>(e.nis.dof);
    const auto& c = e.channels[index(Channel::kPosE)];
    sum_ratio += (c.rms * c.rms) / (c.sigma_rms * c.sigma_rms);
  }
  EXPECT_NEAR(sum_state / 600.0, 15.0, 5.0 * std::sqrt(2.0 * 15.0 / 200.0 / 600.0));
  EXPECT_NEAR(sum_nis_ratio / 540.0, 1.0, 5.0 * std::sqrt(2.0 / (5.4 * 200.0) / 540.0));
  // The east error (dlon converted to metres) has the sigma the converted covariance says:
  // rms^2 / sigma^2 is chi-square(200) / 200 per epoch (variance 2 / 200).
  EXPECT_NEAR(sum_ratio / 600.0, 1.0, 5.0 * std::sqrt(2.0 / 200.0 / 600.0));
}

TEST(EpochStatistics, GivenErrorsOneAndAHalfTimesLargerThanTheFilterSays_ThenAneesIsRarelyInside) {
  GaussianModel m;
  m.inflation = 1.5;
  const auto s = runGaussian(m);
  for (std::size_t g = 0; g < groupsOf(m.states); ++g) {
    SCOPED_TRACE(analysis::toString(static_cast<NeesGroup>(g)));
    EXPECT_LT(s.anees[g].all.fraction, 0.10);
    EXPECT_LT(s.anees[g].in_outage.fraction, 0.10);
  }
  EXPECT_LT(s.anis.all.fraction, 0.10);
}

// ---------------------------------------------------------------------------------------------
// Percentiles and outages.

TEST(Percentile, GivenSmallSamples_ThenMatchesTypeSevenByHand) {
  const std::vector<double> x = {7, 3, 10, 1, 5, 2, 9, 4, 8, 6};  // 1..10 shuffled
  EXPECT_DOUBLE_EQ(analysis::percentile(x, 0.5), 5.5);    // h = 4.5
  EXPECT_DOUBLE_EQ(analysis::percentile(x, 0.95), 9.55);  // h = 8.55
  EXPECT_DOUBLE_EQ(analysis::percentile(x, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(analysis::percentile(x, 1.0), 10.0);
  EXPECT_DOUBLE_EQ(analysis::percentile(std::vector<double>{7.0}, 0.95), 7.0);
  EXPECT_DOUBLE_EQ(analysis::percentile(std::vector<double>{1.0, 2.0}, 0.95), 1.95);
  EXPECT_TRUE(std::isnan(analysis::percentile(std::vector<double>{}, 0.5)));
  EXPECT_THROW(analysis::percentile(x, 1.5), std::runtime_error);
}

// Five trials on a 1 Hz grid over 0..399 s, outages [100, 160) and [300, 320). Trial i has north
// error (i + 1) (t - 100) in the first outage, up error -(i + 1), and position NEES (3 dof) 30 in
// the first outage, 3 elsewhere except at 160, 161, 163, 164 (still 30 after GPS returns; 162 is a
// lone dip back inside). Trial 4 stops after t = 120.
struct OutageFixture {
  analysis::EpochStatistics epochs{{0.0, 1.0}};
  analysis::OutageStatistics outages{{{100.0, 60.0}, {300.0, 20.0}}, {0.0, 1.0}};
  OutageFixture() {
    for (int i = 0; i < 5; ++i)
      for (int k = 0; k < (i == 4 ? 121 : 400); ++k) {
        EpochRecord r = blank(i, k);
        const bool first = k >= 100 && k < 160;
        r.in_outage = first || (k >= 300 && k < 320);
        r.pos_err_enu_m = {0.0, first ? (i + 1) * (k - 100.0) : 0.5, -(i + 1.0)};
        const bool high = first || k == 160 || k == 161 || k == 163 || k == 164;
        r.nees[index(NeesGroup::kPosition)] = {high ? 30.0 : 3.0, 3};
        epochs.add(r);
        outages.add(r);
      }
  }
};

TEST(OutageStatistics, GivenKnownErrors_ThenCheckpointPercentilesAreTheHandValues) {
  const OutageFixture f;
  const auto s = f.outages.summary(f.epochs);
  ASSERT_EQ(s.windows.size(), 2u);
  const auto& w = s.windows[0];
  EXPECT_EQ(w.first_epoch, 100);
  EXPECT_EQ(w.end_epoch, 160);
  ASSERT_EQ(w.checkpoints.size(), 4u);  // 10, 30, 60 s and the end

  // The percentiles come from the QuantileSketch: within its stated relative resolution
  // sqrt(kRatio) - 1 of the exact type-7 values; max is exact.
  const double tol = std::sqrt(analysis::QuantileSketch::kRatio) - 1.0;
  const auto& c10 = w.checkpoints[0];  // 10, 20, 30, 40, 50
  EXPECT_EQ(c10.epoch, 110);
  EXPECT_EQ(c10.offset, 10.0);
  EXPECT_EQ(c10.horizontal.count, 5);
  EXPECT_NEAR(c10.horizontal.p50, 30.0, 30.0 * tol);
  EXPECT_NEAR(c10.horizontal.p95, 48.0, 48.0 * tol);  // h = 3.8
  EXPECT_EQ(c10.horizontal.max, 50.0);
  EXPECT_NEAR(c10.vertical.p50, 3.0, 3.0 * tol);  // |U| = 1..5
  EXPECT_NEAR(c10.vertical.p95, 4.8, 4.8 * tol);
  EXPECT_EQ(c10.vertical.max, 5.0);

  const auto& c30 = w.checkpoints[1];  // trial 4 has stopped: 30, 60, 90, 120
  EXPECT_EQ(c30.horizontal.count, 4);
  EXPECT_NEAR(c30.horizontal.p50, 75.0, 75.0 * tol);    // h = 1.5
  EXPECT_NEAR(c30.horizontal.p95, 115.5, 115.5 * tol);  // h = 2.85
  EXPECT_EQ(c30.horizontal.max, 120.0);

  // 60 s into a 60 s outage: the last epoch without GPS, 59 s in; the same epoch as the end.
  const auto& c60 = w.checkpoints[2];
  EXPECT_EQ(c60.nominal_offset, 60.0);
  EXPECT_EQ(c60.offset, 59.0);
  EXPECT_EQ(c60.horizontal.max, 4.0 * 59.0);
  const auto& end = w.checkpoints[3];
  EXPECT_TRUE(std::isnan(end.nominal_offset));
  EXPECT_EQ(end.epoch, 159);
  EXPECT_NEAR(end.horizontal.p50, 2.5 * 59.0, 2.5 * 59.0 * tol);  // 59 x (1, 2, 3, 4): h = 1.5

  // The 20 s outage has the 10 s checkpoint and the end only; all trials at 0.5 m: exact.
  ASSERT_EQ(s.windows[1].checkpoints.size(), 2u);
  EXPECT_EQ(s.windows[1].checkpoints[0].epoch, 310);
  EXPECT_EQ(s.windows[1].checkpoints[1].epoch, 319);
  EXPECT_EQ(s.windows[1].checkpoints[1].horizontal.max, 0.5);
  EXPECT_EQ(s.windows[1].checkpoints[1].horizontal.p50, 0.5);
}

// ---------------------------------------------------------------------------------------------
// QuantileSketch.

TEST(QuantileSketch, GivenLognormalSamples_ThenPercentilesAreWithinTheStatedResolutionOfType7) {
  // Spread over 1e-3 .. 1e5 m: many bins, the regime of outage drift errors.
  std::mt19937_64 rng(11);
  std::lognormal_distribution<double> draw(std::log(10.0), 3.0);
  const double tol = std::sqrt(analysis::QuantileSketch::kRatio) - 1.0;
  for (int n : {2, 3, 17, 1000}) {
    analysis::QuantileSketch q;
    std::vector<double> x;
    for (int i = 0; i < n; ++i) {
      x.push_back(std::clamp(draw(rng), 2e-4, 5e6));  // inside the regular bins
      q.add(x.back());
    }
    EXPECT_EQ(q.count(), n);
    EXPECT_EQ(q.max(), *std::max_element(x.begin(), x.end()));
    EXPECT_EQ(q.min(), *std::min_element(x.begin(), x.end()));
    for (double p : {0.0, 0.1, 0.5, 0.9, 0.95, 0.99, 1.0}) {
      const double exact = analysis::percentile(x, p);
      EXPECT_NEAR(q.percentile(p), exact, exact * tol * (1.0 + 1e-12)) << "n = " << n << ", p = " << p;
    }
  }
}

TEST(QuantileSketch, GivenZerosAndTinyValues_ThenTheUnderflowBinIsResolvedToHalfItsWidth) {
  analysis::QuantileSketch q;
  const std::vector<double> x{0.0, 0.0, 2e-5, 6e-5, 1.0};
  for (double v : x) q.add(v);
  for (double p : {0.25, 0.5, 0.6})
    EXPECT_NEAR(q.percentile(p), analysis::percentile(x, p), 0.5 * analysis::QuantileSketch::kLow);
  EXPECT_EQ(q.percentile(0.0), 0.0);
  EXPECT_EQ(q.percentile(1.0), 1.0);
  EXPECT_EQ(q.counts().front(), 4);  // 0 and < kLow share the underflow bin
  analysis::QuantileSketch zeros;
  for (int i = 0; i < 3; ++i) zeros.add(0.0);
  EXPECT_EQ(zeros.percentile(0.95), 0.0);
  EXPECT_TRUE(std::isnan(analysis::QuantileSketch().percentile(0.5)));
  EXPECT_THROW(q.add(-1.0), std::runtime_error);
  EXPECT_THROW(q.add(std::numeric_limits<double>::infinity()), std::runtime_error);
  EXPECT_THROW(q.percentile(1.5), std::runtime_error);
}

TEST(QuantileSketch, GivenValuesSplitInTwoAndMerged_ThenCountsAndPercentilesEqualOneSketch) {
  std::mt19937_64 rng(12);
  std::exponential_distribution<double> draw(0.01);
  analysis::QuantileSketch all, a, b;
  for (int i = 0; i < 500; ++i) {
    const double v = draw(rng);
    all.add(v);
    (i % 3 == 0 ? a : b).add(v);  // an interleaved split, as across ranks
  }
  b.merge(a);
  EXPECT_EQ(b.counts(), all.counts());
  EXPECT_EQ(b.count(), all.count());
  EXPECT_EQ(b.min(), all.min());
  EXPECT_EQ(b.max(), all.max());
  for (double p : {0.5, 0.95}) EXPECT_EQ(b.percentile(p), all.percentile(p));
  EXPECT_NEAR(b.sum(), all.sum(), 1e-12 * all.sum());  // a float sum: order-dependent in the last bits
}

TEST(OutageStatistics, GivenKnownNees_ThenMeanNeesAndRecoveryTimeAreTheHandValues) {
  const OutageFixture f;
  const std::size_t pos = index(NeesGroup::kPosition);
  // In the first outage: 4 trials x 60 epochs + trial 4's 21 epochs (100..120), all 30.
  const auto s1 = f.outages.summary(f.epochs, 1);
  const auto& m = s1.windows[0].mean_nees[pos];
  EXPECT_EQ(m.count, 4 * 60 + 21);
  EXPECT_DOUBLE_EQ(m.mean, 30.0);
  EXPECT_DOUBLE_EQ(m.mean_dof, 3.0);
  // The ANEES of 4 runs at 3.0 is inside [chi2inv(.025, 12), chi2inv(.975, 12)] / 4 = [1.10, 5.83],
  // at 30 it is not. GPS returns at 160: inside first at 162 (hold 1), for 3 epochs from 165.
  EXPECT_EQ(s1.windows[0].recovery[pos].epoch, 162);
  EXPECT_DOUBLE_EQ(s1.windows[0].recovery[pos].time, 2.0);
  const auto s3 = f.outages.summary(f.epochs, 3);
  EXPECT_EQ(s3.windows[0].recovery[pos].epoch, 165);
  EXPECT_DOUBLE_EQ(s3.windows[0].recovery[pos].time, 5.0);
  // Second outage: consistent throughout, so recovered at once.
  EXPECT_DOUBLE_EQ(s3.windows[1].mean_nees[pos].mean, 3.0);
  EXPECT_DOUBLE_EQ(s3.windows[1].recovery[pos].time, 0.0);
  // No velocity NEES at all: nothing to recover.
  EXPECT_TRUE(std::isnan(s3.windows[0].recovery[index(NeesGroup::kVelocity)].time));
  EXPECT_EQ(s3.windows[0].mean_nees[index(NeesGroup::kVelocity)].count, 0);
}

TEST(OutageStatistics, GivenErrorsAtEveryEpoch_ThenTheDriftCurveIsType7AtEachEpochAndAgreesWithTheCheckpoints) {
  // Given two outages (60 s at 100 s, 20 s at 300 s) and 200 trials whose horizontal error grows
  // with the time into the outage, with trial 7 lacking a value (NaN) in the second one.
  constexpr int kTrials = 200;
  const std::vector<analysis::OutageSpan> spans = {{100.0, 60.0}, {300.0, 20.0}};
  analysis::OutageStatistics outages(spans, {0.0, 1.0});
  analysis::EpochStatistics epochs({0.0, 1.0});
  std::mt19937_64 rng(21);
  std::lognormal_distribution<double> draw(0.0, 0.8);
  std::vector<std::vector<double>> exact(400);  // per epoch, the finite horizontal errors
  for (int i = 0; i < kTrials; ++i)
    for (int k = 0; k < 400; ++k) {
      EpochRecord r = blank(i, k);
      const double grow = 1.0 + 0.05 * std::max(0, k - 100);
      const double e = draw(rng) * grow, n = draw(rng) * grow;
      r.pos_err_enu_m = {e, n, 0.5};
      if (i == 7 && k >= 300) r.pos_err_enu_m = {analysis::kNaN, analysis::kNaN, analysis::kNaN};
      else exact[static_cast<std::size_t>(k)].push_back(std::hypot(e, n));
      outages.add(r);
      epochs.add(r);
    }
  // When summarised.
  const analysis::OutageSummary s = outages.summary(epochs, 1);
  // Then each window has one curve point per grid epoch inside it: 100..159 and 300..319.
  ASSERT_EQ(s.windows.size(), 2u);
  ASSERT_EQ(s.windows[0].curve.size(), 60u);
  ASSERT_EQ(s.windows[1].curve.size(), 20u);
  for (std::size_t w = 0; w < 2; ++w)
    for (std::size_t j = 0; j < s.windows[w].curve.size(); ++j) {
      const analysis::CurvePoint& p = s.windows[w].curve[j];
      EXPECT_EQ(p.epoch, s.windows[w].first_epoch + static_cast<std::int64_t>(j));
      EXPECT_DOUBLE_EQ(p.offset, static_cast<double>(j));
      const std::vector<double>& x = exact[static_cast<std::size_t>(p.epoch)];
      EXPECT_EQ(p.horizontal.count, w == 0 ? kTrials : kTrials - 1);
      // Percentiles within the sketch's stated resolution of the exact type-7 value (the
      // values lie far inside [kLow, kHigh]); the maximum is exact.
      const double tol = std::sqrt(analysis::QuantileSketch::kRatio) - 1.0;
      EXPECT_NEAR(p.horizontal.p50 / analysis::percentile(x, 0.50), 1.0, tol) << w << " " << j;
      EXPECT_NEAR(p.horizontal.p95 / analysis::percentile(x, 0.95), 1.0, tol) << w << " " << j;
      EXPECT_EQ(p.horizontal.max, *std::max_element(x.begin(), x.end()));
    }
  // And at every checkpoint epoch the curve holds exactly the checkpoint's horizontal statistics.
  for (const auto& win : s.windows)
    for (const auto& c : win.checkpoints) {
      const analysis::CurvePoint& p = win.curve.at(static_cast<std::size_t>(c.epoch - win.first_epoch));
      EXPECT_EQ(p.horizontal.count, c.horizontal.count);
      EXPECT_EQ(p.horizontal.p50, c.horizontal.p50);
      EXPECT_EQ(p.horizontal.p95, c.horizontal.p95);
      EXPECT_EQ(p.horizontal.max, c.horizontal.max);
    }
  // And the drift grows: P95 at the end of the 60 s outage is above P95 at its start (the
  // scale grows 4-fold, far beyond the 200-sample spread of a P95).
  EXPECT_GT(s.windows[0].curve.back().horizontal.p95, 2.0 * s.windows[0].curve.front().horizontal.p95);
}

// A value drawn from (trial, epoch) alone, so that the test can recompute the values added at any
// epoch without storing them: (1 + offset) (0.5 + X), X exponential with mean 1 (splitmix64).
double driftValue(std::int64_t trial, std::int64_t k, double offset_s) {
  std::uint64_t z = (static_cast<std::uint64_t>(trial) << 32) ^ static_cast<std::uint64_t>(k);
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  const double u = (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // in (0, 1)
  return (1.0 + offset_s) * (0.5 - std::log(u));
}

TEST(OutageStatistics, GivenALongOutageOnA10msGrid_ThenTheCurveIsSampledAtExactGridEpochsWithEveryCheckpointAndTheirType7Percentiles) {
  // Given a 100 s outage at 100 s on a 0.01 s grid (10,000 outage epochs, far more than the
  // curve keeps) and 200 trials with a value at every epoch of 0 .. 205 s (trial 3: none in the
  // last 20 s of the outage).
  constexpr int kTrials = 200;
  constexpr double kDt = 0.01, kStart = 100.0;
  constexpr std::int64_t kEpochs = 20'500;
  analysis::OutageStatistics outages({{kStart, 100.0}}, {0.0, kDt});
  for (int i = 0; i < kTrials; ++i)
    for (std::int64_t k = 0; k < kEpochs; ++k) {
      EpochRecord r = blank(i, static_cast<double>(k) * kDt);
      const double offset = static_cast<double>(k) * kDt - kStart;
      if (!(i == 3 && k >= 18'000)) r.pos_err_enu_m = {0.0, driftValue(i, k, std::max(0.0, offset)), -1.0};
      outages.add(r);
    }
  // When summarised.
  const analysis::OutageSummary s = outages.summary(analysis::EpochStatistics({0.0, kDt}));
  ASSERT_EQ(s.windows.size(), 1u);
  const analysis::OutageWindowSummary& w = s.windows[0];
  ASSERT_EQ(w.first_epoch, 10'000);
  ASSERT_EQ(w.end_epoch, 20'000);
  // Then the curve has exactly kMaxCurvePoints points, strictly increasing grid epochs inside the
  // outage, its first and last epoch among them.
  ASSERT_EQ(w.curve.size(), analysis::OutageStatistics::kMaxCurvePoints);
  EXPECT_EQ(w.curve.front().epoch, w.first_epoch);
  EXPECT_EQ(w.curve.back().epoch, w.end_epoch - 1);
  for (std::size_t j = 1; j < w.curve.size(); ++j) EXPECT_LT(w.curve[j - 1].epoch, w.curve[j].epoch);
  // And each point is an exact grid epoch (its offset is t_k - start, t_k = k dt) with the
  // type-7 percentiles of exactly the values added there (to the sketch's resolution; the values
  // lie far inside [kLow, kHigh]), the exact maximum and count.
  const double tol = std::sqrt(analysis::QuantileSketch::kRatio) - 1.0;
  for (const analysis::CurvePoint& p : w.curve) {
    ASSERT_GE(p.epoch, w.first_epoch);
    ASSERT_LT(p.epoch, w.end_epoch);
    EXPECT_EQ(p.offset, static_cast<double>(p.epoch) * kDt - kStart);
    std::vector<double> x;
    for (int i = 0; i < kTrials; ++i)
      if (!(i == 3 && p.epoch >= 18'000)) x.push_back(driftValue(i, p.epoch, p.offset));
    EXPECT_EQ(p.horizontal.count, static_cast<std::int64_t>(x.size()));
    EXPECT_NEAR(p.horizontal.p50 / analysis::percentile(x, 0.50), 1.0, tol) << p.epoch;
    EXPECT_NEAR(p.horizontal.p95 / analysis::percentile(x, 0.95), 1.0, tol) << p.epoch;
    EXPECT_EQ(p.horizontal.max, *std::max_element(x.begin(), x.end())) << p.epoch;
  }
  // And every checkpoint (10, 30, 60 s and the end) is a curve point with the checkpoint's own
  // statistics; the checkpoints themselves are the epochs 10, 30 and 60 s in and the last one.
  ASSERT_EQ(w.checkpoints.size(), 4u);
  const std::int64_t expected_epochs[4] = {11'000, 13'000, 16'000, 19'999};
  std::vector<std::int64_t> checkpoint_epochs;
  for (std::size_t c = 0; c < 4; ++c) {
    const analysis::CheckpointSummary& cp = w.checkpoints[c];
    EXPECT_EQ(cp.epoch, expected_epochs[c]);
    checkpoint_epochs.push_back(cp.epoch);
    const auto it = std::find_if(w.curve.begin(), w.curve.end(), [&](const auto& p) { return p.epoch == cp.epoch; });
    ASSERT_NE(it, w.curve.end()) << "checkpoint " << c << " at epoch " << cp.epoch << " is not on the curve";
    EXPECT_EQ(it->offset, cp.offset);
    EXPECT_EQ(it->horizontal.count, cp.horizontal.count);
    EXPECT_EQ(it->horizontal.p50, cp.horizontal.p50);
    EXPECT_EQ(it->horizontal.p95, cp.horizontal.p95);
    EXPECT_EQ(it->horizontal.max, cp.horizontal.max);
  }
  // And the other points are spread evenly: with S the 9,997 non-checkpoint epochs and m = 253
  // points on it, neighbours lie floor(a) or ceil(a) epochs of S apart, a = 9,996 / 252, plus one
  // epoch per checkpoint between them.
  const double a = 9'996.0 / 252.0;
  std::vector<std::int64_t> others;
  for (const auto& p : w.curve)
    if (std::find(checkpoint_epochs.begin(), checkpoint_epochs.end() - 1, p.epoch) == checkpoint_epochs.end() - 1)
      others.push_back(p.epoch);
  ASSERT_EQ(others.size(), 253u);
  for (std::size_t j = 1; j < others.size(); ++j) {
    const auto between = std::count_if(checkpoint_epochs.begin(), checkpoint_epochs.end(),
                                       [&](std::int64_t k) { return k > others[j - 1] && k < others[j]; });
    const std::int64_t gap = others[j] - others[j - 1] - between;
    EXPECT_GE(gap, static_cast<std::int64_t>(std::floor(a))) << j;
    EXPECT_LE(gap, static_cast<std::int64_t>(std::ceil(a))) << j;
  }
}

TEST(OutageStatistics, GivenWindowsAroundTheCurveLimit_ThenShortOnesKeepEveryEpochAndLongerOnesExactlyTheLimit) {
  using analysis::OutageStatistics;
  constexpr auto K = static_cast<std::int64_t>(OutageStatistics::kMaxCurvePoints);
  // Given a window of exactly K epochs: every epoch.
  const std::vector<std::int64_t> all = OutageStatistics::curveEpochs(1000, 1000 + K, std::vector<std::int64_t>{1010, 1000 + K - 1});
  ASSERT_EQ(all.size(), static_cast<std::size_t>(K));
  for (std::int64_t i = 0; i < K; ++i) EXPECT_EQ(all[static_cast<std::size_t>(i)], 1000 + i);
  // Given one epoch more, with checkpoints at its first epoch, inside and at the end: exactly K
  // points, the checkpoints among them.
  for (const std::vector<std::int64_t>& cps : {std::vector<std::int64_t>{1000, 1100, 1000 + K},
                                               std::vector<std::int64_t>{1009, 1029, 1059, 1000 + K}}) {
    const std::vector<std::int64_t> e = OutageStatistics::curveEpochs(1000, 1001 + K, cps);
    EXPECT_EQ(e.size(), static_cast<std::size_t>(K));
    EXPECT_TRUE(std::is_sorted(e.begin(), e.end()));
    EXPECT_EQ(std::adjacent_find(e.begin(), e.end()), e.end());
    EXPECT_EQ(e.front(), 1000);
    EXPECT_EQ(e.back(), 1000 + K);
    for (std::int64_t c : cps) EXPECT_TRUE(std::binary_search(e.begin(), e.end(), c)) << c;
  }
  // Given a checkpoint outside the window: a programming error.
  EXPECT_THROW(OutageStatistics::curveEpochs(0, 1000, std::vector<std::int64_t>{1000}), std::runtime_error);
  EXPECT_TRUE(OutageStatistics::curveEpochs(5, 5, std::vector<std::int64_t>{}).empty());
}

TEST(OutageStatistics, GivenAZeroLengthOutage_ThenItHasNoCurve) {
  analysis::OutageStatistics outages({{100.5, 0.2}}, {0.0, 1.0});  // between two grid epochs
  for (int k = 0; k < 200; ++k) {
    EpochRecord r = blank(0, k);
    r.pos_err_enu_m = {1.0, 1.0, 1.0};
    outages.add(r);
  }
  const auto s = outages.summary(analysis::EpochStatistics({0.0, 1.0}));
  ASSERT_EQ(s.windows.size(), 1u);
  EXPECT_TRUE(s.windows[0].curve.empty());
}

TEST(OutageStatistics, GivenOverlappingWindows_ThenThrows) {
  EXPECT_THROW(analysis::OutageStatistics({{100.0, 60.0}, {150.0, 10.0}}, {0.0, 1.0}), std::runtime_error);
  EXPECT_THROW(analysis::OutageStatistics({{100.0, -1.0}}, {0.0, 1.0}), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// Determinism and memory.

// The engine's pattern: a block of trials generated in parallel (each trial seeded by its index),
// then folded into the accumulators in trial order.
struct Folded {
  std::vector<analysis::EpochSums> sums;
  analysis::EpochStatisticsSummary epochs;
  analysis::OutageSummary outages;
  std::vector<analysis::QuantileSketch> sketches;  // every checkpoint's sketches
};

Folded foldWithThreads(int threads) {
  constexpr int kTrials = 96, kEpochs = 300, kBlock = 16;
  analysis::EpochStatistics stats({0.0, 1.0});
  analysis::OutageStatistics outages({{100.0, 60.0}}, {0.0, 1.0});
  std::mt19937_64 setup(5);
  const Eigen::MatrixXd L = filterLikeCholesky(setup);
  const Eigen::MatrixXd P = L * L.transpose();
  omp_set_num_threads(threads);
  for (int b0 = 0; b0 < kTrials; b0 += kBlock) {
    std::vector<std::vector<EpochRecord>> block(kBlock);
#pragma omp parallel for schedule(dynamic, 1)
    for (int j = 0; j < kBlock; ++j) {
      const int trial = b0 + j;
      std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(trial));
      std::normal_distribution<double> gauss;
      const int n_epochs = kEpochs - (trial % 7) * 20;  // trials of different lengths
      for (int k = 0; k < n_epochs; ++k) {
        Eigen::VectorXd z(15);
        for (int i = 0; i < 15; ++i) z(i) = gauss(rng);
        EpochRecord r;
        r.trial = trial;
        r.t = k;
        r.in_outage = k >= 100 && k < 160;
        analysis::setErrorsFromState(r, L * z, P, kLat, kH);
        if (!r.in_outage) r.nis = {gauss(rng) * gauss(rng) + 6.0, 6};
        block[static_cast<std::size_t>(j)].push_back(r);
      }
    }
    for (const auto& trial_records : block)
      for (const EpochRecord& r : trial_records) {
        stats.add(r);
        outages.add(r);
      }
  }
  Folded f;
  f.sums.assign(stats.sums().begin(), stats.sums().end());
  f.epochs = stats.summary();
  f.outages = outages.summary(stats, 2);
  for (const auto& w : outages.windows())
    for (const auto& c : w.checkpoints) {
      f.sketches.push_back(c.horizontal);
      f.sketches.push_back(c.vertical);
    }
  return f;
}

template <class T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

TEST(Determinism, GivenTheSameTrialsOnOneOrTwoThreads_ThenEveryResultIsBitIdentical) {
  // The result structs are 8-byte fields only, so their bytes are their value.
  static_assert(sizeof(analysis::ChannelStats) == 6 * 8 && sizeof(analysis::ChiSquareStats) == 6 * 8);
  static_assert(sizeof(analysis::EpochSummary) ==
                4 * 8 + analysis::kChannels * sizeof(analysis::ChannelStats) + (analysis::kNeesGroups + 3) * sizeof(analysis::ChiSquareStats));
  static_assert(sizeof(analysis::PercentileStats) == 4 * 8);
  const Folded a = foldWithThreads(1);
  const Folded b = foldWithThreads(2);
  ASSERT_EQ(a.sums.size(), 300u);
  EXPECT_TRUE(sameBytes(a.sums, b.sums));
  EXPECT_TRUE(sameBytes(a.epochs.epochs, b.epochs.epochs));
  EXPECT_EQ(std::memcmp(a.epochs.anees.data(), b.epochs.anees.data(), sizeof(a.epochs.anees)), 0);
  ASSERT_EQ(a.sketches.size(), b.sketches.size());
  for (std::size_t i = 0; i < a.sketches.size(); ++i) {
    EXPECT_TRUE(a.sketches[i] == b.sketches[i]);
    EXPECT_EQ(std::memcmp(&a.sketches[i], &b.sketches[i], 4 * 8), 0);  // n, min, max, sum to the bit
  }
  ASSERT_EQ(a.outages.windows.size(), 1u);
  const auto& wa = a.outages.windows[0];
  const auto& wb = b.outages.windows[0];
  ASSERT_EQ(wa.checkpoints.size(), wb.checkpoints.size());
  EXPECT_TRUE(sameBytes(wa.checkpoints, wb.checkpoints));
  EXPECT_EQ(std::memcmp(wa.mean_nees.data(), wb.mean_nees.data(), sizeof(wa.mean_nees)), 0);
  EXPECT_EQ(std::memcmp(wa.recovery.data(), wb.recovery.data(), sizeof(wa.recovery)), 0);
  // Something was actually computed (a vacuous comparison would pass too).
  EXPECT_EQ(a.epochs.trials, 96);
  EXPECT_GT(wa.checkpoints[0].horizontal.count, 0);
  EXPECT_TRUE(std::isfinite(a.epochs.epochs[150].nees[0].average));
}

TEST(Memory, GivenTenOrTenThousandTrials_ThenEpochStatisticsHoldsTheSameStorage) {
  const auto fill = [](int trials) {
    analysis::EpochStatistics stats({0.0, 1.0});
    for (int i = 0; i < trials; ++i)
      for (int k = 0; k < 60; ++k) {
        EpochRecord r = blank(i, k);
        r.pos_err_enu_m = {1.0, 2.0, 3.0};
        r.nees[0] = {9.0, 9};
        stats.add(r);
      }
    return std::make_pair(stats.storageBytes(), stats.summary().epochs[59].records);
  };
  const auto [bytes10, n10] = fill(10);
  const auto [bytes10k, n10k] = fill(10000);
  EXPECT_EQ(n10, 10);
  EXPECT_EQ(n10k, 10000);
  EXPECT_EQ(bytes10, bytes10k);
  EXPECT_LE(bytes10, sizeof(analysis::EpochStatistics) + 64 * sizeof(analysis::EpochSums));
}

TEST(Memory, GivenTenOrTenThousandTrials_ThenOutageStatisticsHoldsTheSameStorage) {
  const auto fill = [](int trials) {
    analysis::OutageStatistics outages({{10.0, 60.0}, {100.0, 20.0}}, {0.0, 1.0});
    std::mt19937_64 rng(13);
    std::exponential_distribution<double> draw(0.1);
    for (int i = 0; i < trials; ++i)
      for (int k = 0; k < 130; ++k) {
        EpochRecord r = blank(i, k);
        r.pos_err_enu_m = {draw(rng), draw(rng), -draw(rng)};
        outages.add(r);
      }
    return std::make_pair(outages.storageBytes(), outages.summary(analysis::EpochStatistics({0.0, 1.0})));
  };
  const auto [bytes10, s10] = fill(10);
  const auto [bytes10k, s10k] = fill(10000);
  EXPECT_EQ(s10.windows[0].checkpoints[0].horizontal.count, 10);
  EXPECT_EQ(s10k.windows[0].checkpoints[0].horizontal.count, 10000);
  EXPECT_EQ(bytes10, bytes10k);
  EXPECT_EQ(s10k.windows[0].curve[30].horizontal.count, 10000);
  // 4 + 2 checkpoints, each two sketches of kBins + 2 counts, plus one drift-curve sketch per
  // outage epoch (60 + 20); the rest is small bookkeeping.
  const std::size_t sketch = sizeof(analysis::QuantileSketch) + (analysis::QuantileSketch::kBins + 2) * 8;
  EXPECT_GE(bytes10, (6 * 2 + 80) * sketch);
  EXPECT_LE(bytes10, (6 * 2 + 80) * sketch + 4096);
}

TEST(Memory, GivenA100sOrA100000sOutageOnA10msGrid_ThenOutageStatisticsHoldsTheSameStorage) {
  // Given one outage of 100 s or of 100,000 s (10^4 or 10^7 epochs) on a 0.01 s grid, filled at
  // every epoch of the outage (the 100 s one by 20 trials, the long one by one trial).
  constexpr double kDt = 0.01;
  const auto fill = [](double duration_s, int trials) {
    analysis::OutageStatistics outages({{100.0, duration_s}}, {0.0, kDt});
    const std::size_t empty_bytes = outages.storageBytes();
    const auto end = static_cast<std::int64_t>(std::llround((100.0 + duration_s) / kDt));
    for (int i = 0; i < trials; ++i)
      for (std::int64_t k = 10'000; k < end; ++k) {
        EpochRecord r = blank(i, static_cast<double>(k) * kDt);
        r.pos_err_enu_m = {1.0, 0.001 * static_cast<double>(k - 10'000), -1.0};
        outages.add(r);
      }
    EXPECT_EQ(outages.storageBytes(), empty_bytes) << duration_s;  // add() never allocates
    return std::make_pair(outages.storageBytes(), outages.summary(analysis::EpochStatistics({0.0, kDt})));
  };
  const auto [bytes_short, s_short] = fill(100.0, 20);
  const auto [bytes_long, s_long] = fill(1e5, 1);
  // Then both hold the same storage, and both curves are kMaxCurvePoints points long.
  EXPECT_EQ(bytes_short, bytes_long);
  ASSERT_EQ(s_short.windows.size(), 1u);
  ASSERT_EQ(s_long.windows.size(), 1u);
  EXPECT_EQ(s_short.windows[0].curve.size(), analysis::OutageStatistics::kMaxCurvePoints);
  EXPECT_EQ(s_long.windows[0].curve.size(), analysis::OutageStatistics::kMaxCurvePoints);
  EXPECT_EQ(s_long.windows[0].end_epoch - s_long.windows[0].first_epoch, 10'000'000);
  EXPECT_EQ(s_long.windows[0].curve.back().horizontal.count, 1);
  EXPECT_EQ(s_short.windows[0].checkpoints.back().horizontal.count, 20);
  // And that storage is what the header states: 4 checkpoints of two sketches and 256 curve
  // sketches, each sizeof + (kBins + 2) counts, plus small bookkeeping (the curve's epochs: 2 kB).
  const std::size_t sketch = sizeof(analysis::QuantileSketch) + (analysis::QuantileSketch::kBins + 2) * 8;
  EXPECT_GE(bytes_long, (4 * 2 + 256) * sketch);
  EXPECT_LE(bytes_long, (4 * 2 + 256) * sketch + 4096);
}

}  // namespace

// Given a 24-state record whose optional blocks have zero variance (a scenario without those
// errors), when their error is zero, then they carry no dof: the whole-state NEES is the 15-state
// one and their groups are absent; when one of them is wrong, the whole-state NEES is +inf.
TEST(SetErrorsFromState, GivenZeroSigmaOptionalBlocks_ThenTheyLeaveTheNeesUnlessTheyAreWrong) {
  std::mt19937_64 rng(3);
  const Eigen::MatrixXd L = filterLikeCholesky(rng);
  Eigen::VectorXd w(15);
  std::normal_distribution<double> gauss;
  for (int i = 0; i < 15; ++i) w(i) = gauss(rng);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(24);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(24, 24);
  e.head(15) = L * w;
  P.topLeftCorner(15, 15) = L * L.transpose();
  EpochRecord r;
  analysis::setErrorsFromState(r, e, P, kLat, kH);
  EXPECT_EQ(r.nees[index(NeesGroup::kState)].dof, 15);
  EXPECT_NEAR(r.nees[index(NeesGroup::kState)].value, w.squaredNorm(), 1e-9 * w.squaredNorm());
  EXPECT_FALSE(r.nees[index(NeesGroup::kGpsError)].present());
  EXPECT_FALSE(r.nees[index(NeesGroup::kGyroScale)].present());
  e(16) = 0.1;
  EpochRecord wrong;
  analysis::setErrorsFromState(wrong, e, P, kLat, kH);
  EXPECT_TRUE(std::isinf(wrong.nees[index(NeesGroup::kState)].value));
}
