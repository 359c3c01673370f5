// The normal deviates of sim::RandomStream (Philox4x64 words through Boost.Random's ziggurat):
// every draw a pure function of its index, including the draws the ziggurat rejects and redraws;
// the distribution right in the body and in both tails; no correlation between the draws of a block.
// Thresholds are 0.9999 quantiles (chi-square, normal) with fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>

#include "sim/random.hpp"

namespace {
// Where Boost's 128-layer ziggurat switches to its tail algorithm (x_1 of its table): every draw
// beyond it has gone through the tail's rejection loop and used the draw's private retry words.
constexpr double kZigguratTail = 3.7130862467403632609;
}  // namespace

// Given streams read in order, when every draw is compared with its random-access definition, then
// they are equal, including the draws that needed retries (all those in the tail, and the wedge
// rejections, about 1.2 % of all draws) and their neighbours in the same Philox block.
TEST(RandomNormal, EveryDrawIsAPureFunctionOfItsIndexIncludingRetries) {
  const sim::NoiseSource sources[] = {sim::NoiseSource::GyroWhite, sim::NoiseSource::AccelGaussMarkov};
  for (const std::uint32_t trial : {0u, 17u}) {
    for (const sim::NoiseSource src : sources) {
      sim::RandomStream s(99, trial, src);
      int tail = 0;
      const int n = 100000;
      for (int i = 0; i < n; ++i) {
        const double z = s.normal();
        tail += std::abs(z) > kZigguratTail;
        ASSERT_EQ(z, sim::RandomStream::normalAt(99, trial, src, static_cast<std::uint64_t>(i))) << i;
      }
      // The tail path was exercised: 2 (1 - Phi(3.713)) n = 20.5 expected, P(0) = 1e-9.
      EXPECT_GT(tail, 0);
    }
  }
  // Seeking back and forth gives the same draws as well.
  sim::RandomStream s(99, 0, sim::NoiseSource::GyroWhite);
  for (const std::uint64_t i : {77777ull, 3ull, 50001ull, 50000ull, 4ull}) {
    s.seekNormal(i);
    EXPECT_EQ(s.normal(), sim::RandomStream::normalAt(99, 0, sim::NoiseSource::GyroWhite, i));
    EXPECT_EQ(s.normalIndex(), i + 1);
  }
}

// Given four million draws, when binned into 100 equiprobable bins and the four tail bins beyond
// the ziggurat's tail start (split at 4.5), then the counts fit N(0, 1) by a chi-square test at the
// 0.9999 quantile.
TEST(RandomNormal, DrawsFollowTheStandardNormalInTheBodyAndBothTails) {
  const boost::math::normal_distribution<double> unit;
  std::vector<double> edges;  // ascending, the interior bin edges
  edges.push_back(-4.5);
  edges.push_back(-kZigguratTail);
  const int body_bins = 100;
  const double p_tail = boost::math::cdf(unit, -kZigguratTail);
  for (int k = 1; k < body_bins; ++k)
    edges.push_back(boost::math::quantile(unit, p_tail + (1.0 - 2.0 * p_tail) * k / body_bins));
  edges.push_back(kZigguratTail);
  edges.push_back(4.5);
  const std::size_t bins = edges.size() + 1;
  std::vector<double> prob(bins);
  for (std::size_t b = 0; b < bins; ++b) {
    const double lo = b == 0 ? 0.0 : boost::math::cdf(unit, edges[b - 1]);
    const double hi = b + 1 == bins ? 1.0 : boost::math::cdf(unit, edges[b]);
    prob[b] = hi - lo;
  }
  std::vector<long> count(bins, 0);
  sim::RandomStream s(2024, 3, sim::NoiseSource::HarnessReserved1);
  const long n = 4000000;
  for (long i = 0; i < n; ++i) {
    const double z = s.normal();
    ++count[std::upper_bound(edges.begin(), edges.end(), z) - edges.begin()];
  }
  double chi2 = 0.0;
  for (std::size_t b = 0; b < bins; ++b) {
    const double e = prob[b] * static_cast<double>(n);
    ASSERT_GT(e, 5.0) << "bin " << b;  // the chi-square approximation needs it
    const double d = static_cast<double>(count[b]) - e;
    chi2 += d * d / e;
  }
  const boost::math::chi_squared_distribution<double> chi(static_cast<double>(bins - 1));
  EXPECT_LT(chi2, boost::math::quantile(chi, 0.9999)) << bins << " bins";
}

// Given one million draws, when the lag-1 to lag-8 sample autocorrelations are computed, then each
// lies within the 0.9999 two-sided bound of independent draws, 3.89 / sqrt(n): the four deviates of
// one Philox block, and a draw and its retries, are independent of their neighbours.
TEST(RandomNormal, DrawsWithinAndAcrossBlocksAreUncorrelated) {
  sim::RandomStream s(5, 1, sim::NoiseSource::GpsWhitePosition);
  const int n = 1000000;
  std::vector<double> z(n);
  for (double& v : z) v = s.normal();
  double mean = 0.0, var = 0.0;
  for (const double v : z) mean += v;
  mean /= n;
  for (const double v : z) var += (v - mean) * (v - mean);
  for (int lag = 1; lag <= 8; ++lag) {
    double c = 0.0;
    for (int i = lag; i < n; ++i) c += (z[i] - mean) * (z[i - lag] - mean);
    EXPECT_LT(std::abs(c / var), 3.89 / std::sqrt(static_cast<double>(n))) << "lag " << lag;
  }
}
