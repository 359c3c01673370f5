// The Monte Carlo engine: results independent of the thread count, a trial alone equal to the
// same trial inside a run, and an initial filter error consistent with the filter's P0.
#include <gtest/gtest.h>

#include <string>

#include <cmath>
#include <cstring>

#include "analysis/consistency.hpp"
#include "mc/montecarlo.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"
#include "tests/mc/modelled_errors_only.hpp"

namespace {

// A short matched drive: truth errors are the ones the filter models (white noise, first-order
// Gauss-Markov biases, white GPS noise), so the filter must be consistent.
const std::string kScenario = std::string(R"(name: mc_short
alignment_s: 20
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - cruise: {duration_s: 10}
  - turn: {angle_deg: 90, radius_m: 30}
  - cruise: {duration_s: 10}
imu:
  profile: mpu6050
  gyro_gm_sigma_dph: 30
  gyro_gm_tau_s: 3600
  accel_gm_sigma_mg: 1
  accel_gm_tau_s: 3600
)") + testdata::kImuUnmodelledErrorsOff + R"(gps:
  pos_sigma_h_m: 2
  pos_sigma_v_m: 4
  vel_sigma_mps: 0.1
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
  outages:
    - {start_s: 40, duration_s: 8}
trials: 8
seed: 11
filter:
  estimators: [ekf15_full, ekf9_paper, ins_only, gps_only]
)";

struct McRun {
  mc::MonteCarloResult result;
  std::vector<mc::TrialRow> rows;
};

McRun runMc(const sim::Scenario& sc, const sim::Trajectory& truth, int trials, int threads) {
  McRun r;
  mc::RunOptions opt;
  opt.trials = trials;
  opt.threads = threads;
  opt.block = 3;  // blocks smaller than the run, so the fold crosses block boundaries
  r.result = mc::runMonteCarlo(sc, truth, opt, [&](const mc::TrialRow& row) { r.rows.push_back(row); });
  return r;
}

}  // namespace

// Given one scenario and seed, when run on one thread and on two, then every accumulated sum and
// every stored outage value is bit-identical, and the trial rows arrive in trial order.
TEST(MonteCarlo, OneAndTwoThreadsGiveBitIdenticalStatistics) {
  const sim::Scenario sc = sim::loadScenarioFromString(kScenario, "mc_short.yaml");
  const sim::Trajectory truth = sim::generateTruth(sc);
  const McRun a = runMc(sc, truth, 8, 1), b = runMc(sc, truth, 8, 2);
  ASSERT_EQ(a.result.estimators.size(), b.result.estimators.size());
  for (std::size_t i = 0; i < a.result.estimators.size(); ++i) {
    const auto sa = a.result.estimators[i].epochs.sums(), sb = b.result.estimators[i].epochs.sums();
    ASSERT_EQ(sa.size(), sb.size());
    EXPECT_EQ(std::memcmp(sa.data(), sb.data(), sa.size_bytes()), 0) << a.result.estimators[i].spec.name;
    const auto& wa = a.result.estimators[i].outages.windows();
    const auto& wb = b.result.estimators[i].outages.windows();
    ASSERT_EQ(wa.size(), wb.size());
    for (std::size_t w = 0; w < wa.size(); ++w)
      for (std::size_t c = 0; c < wa[w].checkpoints.size(); ++c) {
        const auto &ha = wa[w].checkpoints[c].horizontal, &hb = wb[w].checkpoints[c].horizontal;
        EXPECT_TRUE(ha == hb);
        EXPECT_TRUE(wa[w].checkpoints[c].vertical == wb[w].checkpoints[c].vertical);
        const double sa_sum = ha.sum(), sb_sum = hb.sum();
        EXPECT_EQ(std::memcmp(&sa_sum, &sb_sum, sizeof(double)), 0);
      }
  }
  ASSERT_EQ(a.rows.size(), 8u);
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    EXPECT_EQ(a.rows[k].trial, static_cast<int>(k));
    EXPECT_EQ(std::memcmp(&a.rows[k].estimators[0].end_h_err_m, &b.rows[k].estimators[0].end_h_err_m, sizeof(double)), 0);
  }
  EXPECT_EQ(a.result.imu_epochs, b.result.imu_epochs);
}

// Given trial 5 of a run, when it is run alone, then its records are the ones the run folded.
TEST(MonteCarlo, ATrialAloneEqualsTheSameTrialInsideARun) {
  const sim::Scenario sc = sim::loadScenarioFromString(kScenario, "mc_short.yaml");
  const sim::Trajectory truth = sim::generateTruth(sc);
  const auto specs = mc::estimatorsOf(sc);
  const McRun all = runMc(sc, truth, 6, 2);
  double end_h = 0.0;
  mc::runTrial(sc, truth, specs, 5, mc::TrialOptions{}, [&](const mc::TrialEpoch& ep) {
    if (ep.estimator == 0) end_h = mc::toRecord(ep, 5).horizontalError();
  });
  EXPECT_EQ(std::memcmp(&end_h, &all.rows[5].estimators[0].end_h_err_m, sizeof(double)), 0);
}

// Given 200 trials of a matched filter, when the filter starts from the alignment, then at its
// first epoch the ANEES of each block of the error state (position, velocity, attitude, gyro drift,
// accelerometer bias) lies inside its two-sided chi-square bounds for 200 runs (Bar-Shalom et al.
// 2001, sec. 5.4), at 99 % each so that the five checks together hold at 95 % (Bonferroni): the
// initial error is what P0 says, block by block.
TEST(MonteCarlo, InitialErrorIsConsistentWithP0) {
  sim::Scenario sc = sim::loadScenarioFromString(kScenario, "mc_short.yaml");
  sc.filter.estimators = {"ekf15_full"};
  const sim::Trajectory truth = sim::generateTruth(sc);
  const auto specs = mc::estimatorsOf(sc);
  constexpr int kTrials = 200;
  const char* names[] = {"position", "velocity", "attitude", "gyro drift", "accel bias"};
  double sum[5] = {0, 0, 0, 0, 0};
  for (int k = 0; k < kTrials; ++k) {
    bool first = true;
    mc::runTrial(sc, truth, specs, static_cast<std::uint32_t>(k), mc::TrialOptions{}, [&](const mc::TrialEpoch& ep) {
      if (!first) return;
      first = false;
      for (int b = 0; b < 5; ++b) {
        const auto e = ep.error.segment<3>(3 * b);
        const auto res = analysis::nees(e, ep.P.block<3, 3>(3 * b, 3 * b));
        ASSERT_TRUE(res.ok());
        sum[b] += res.value;
      }
    });
  }
  for (int b = 0; b < 5; ++b) {
    const auto bounds = analysis::chiSquareBounds(3.0, kTrials, 0.99);
    const double anees = sum[b] / kTrials;
    EXPECT_TRUE(bounds.contains(anees)) << names[b] << ": ANEES " << anees << " outside [" << bounds.lower << ", "
                                        << bounds.upper << "]";
  }
}

// Given a 15-state epoch whose gyro drift residual (true minus estimate) is +1e-5 rad/s on x and
// whose accelerometer residual is -1e-3 m/s^2 on z, when it becomes a record, then the sensor
// channels hold estimate minus truth in deg/h and mg, with the filter's sigmas beside them.
TEST(MonteCarlo, SensorErrorChannelsAreEstimateMinusTruthInDegPerHourAndMg) {
  mc::TrialEpoch ep;
  ep.states = 15;
  ep.truth.lat = 0.5;
  ep.truth.h = 100.0;
  ep.P.setIdentity();
  ep.P *= 1e-6;
  ep.error(9) = 1e-5;
  ep.error(14) = -1e-3;
  const analysis::EpochRecord r = mc::toRecord(ep, 0);
  EXPECT_NEAR(r.gyro_err_b_dph[0], -1e-5 * 180.0 / 3.141592653589793 * 3600.0, 1e-9);
  EXPECT_NEAR(r.accel_err_b_mg[2], 1e-3 / 9.80665 * 1e3, 1e-9);
  EXPECT_NEAR(r.gyro_sigma_b_dph[1], 1e-3 * 180.0 / 3.141592653589793 * 3600.0, 1e-6);
  const auto ch = r.channelErrors();
  EXPECT_EQ(ch[analysis::index(analysis::Channel::kGyroX)], r.gyro_err_b_dph[0]);
  mc::TrialEpoch ep9 = ep;
  ep9.states = 9;
  EXPECT_TRUE(std::isnan(mc::toRecord(ep9, 0).gyro_err_b_dph[0]));
}
