// GPS latency on the highway scenario (issue: fixes applied at their time of validity). Given the
// same trials of highway.yaml with the receiver's latency at 0 and at 200 ms, when ekf15_full
// takes each fix at its time of validity (its state history), then the horizontal RMS changes by
// less than 2 %: the paired per-trial ratio's 99 % confidence interval (Student t over the trials)
// lies inside +-2 %. A filter told the fixes are valid on arrival (filter.gps_latency_s: 0) is the
// check that the test can fail: 200 ms at 30 m/s is 6 m along track.
#include <gtest/gtest.h>

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "mc/montecarlo.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace {

constexpr int kTrials = 60;

std::string sourceDir() {
  const char* s = std::getenv("INSMC_SOURCE_DIR");
  return s ? s : ".";
}

std::vector<double> trialRms(sim::Scenario sc, double latency_s, bool on_arrival) {
  sc.gps.latency = latency_s;
  sc.filter.estimators = {"ekf15_full"};
  if (on_arrival) sc.filter.gps_latency = 0.0;
  const sim::Trajectory truth = sim::generateTruth(sc);
  mc::RunOptions opt;
  opt.trials = kTrials;
  opt.threads = 2;
  std::vector<double> rms(kTrials, std::nan(""));
  const mc::MonteCarloResult res = mc::runMonteCarlo(sc, truth, opt, [&](const mc::TrialRow& row) {
    rms[static_cast<std::size_t>(row.trial)] = row.estimators[0].rms_h_err_m;
  });
  EXPECT_EQ(res.estimators[0].fix_time_rejections, 0);
  return rms;
}

struct PairedChange {
  double mean, half_width;  // of rms_b / rms_a - 1, 99 % two-sided
};

PairedChange pairedChange(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(std::isfinite(a[i]) && std::isfinite(b[i])) << "trial " << i;
    d.push_back(b[i] / a[i] - 1.0);
  }
  double mean = 0.0, var = 0.0;
  for (double x : d) mean += x;
  mean /= static_cast<double>(d.size());
  for (double x : d) var += (x - mean) * (x - mean);
  var /= static_cast<double>(d.size() - 1);
  const boost::math::students_t t(static_cast<double>(d.size() - 1));
  return {mean, boost::math::quantile(boost::math::complement(t, 0.005)) * std::sqrt(var / static_cast<double>(d.size()))};
}

TEST(Latency, GivenHighwayWith200msLatency_WhenFixesAreAppliedAtTheirTimeOfValidity_ThenRmsChangesLessThanTwoPercent) {
  const sim::Scenario sc = sim::loadScenario(sourceDir() + "/scenarios/highway.yaml");
  const std::vector<double> zero = trialRms(sc, 0.0, false);
  const std::vector<double> late = trialRms(sc, 0.2, false);
  const PairedChange c = pairedChange(zero, late);
  EXPECT_LT(std::abs(c.mean) + c.half_width, 0.02) << "RMS change " << 100 * c.mean << " % +- " << 100 * c.half_width;
  const std::vector<double> uncompensated = trialRms(sc, 0.2, true);
  const PairedChange u = pairedChange(zero, uncompensated);
  EXPECT_GT(u.mean - u.half_width, 0.2) << "on arrival: " << 100 * u.mean << " %";
  std::printf("highway, %d trials: 200 ms compensated %+.2f %% +- %.2f %%, on arrival %+.1f %% +- %.1f %% (99 %%)\n",
              kTrials, 100 * c.mean, 100 * c.half_width, 100 * u.mean, 100 * u.half_width);
}

}  // namespace
