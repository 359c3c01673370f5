// Covariance decimation: propagating P over several IMU samples at once (with the averaged specific
// force) must not change what the Monte Carlo says. Given the same trials, when ekf15_full runs with
// the default decimation and with dense propagation at every IMU epoch, then at every output epoch
// the RMS position, velocity and attitude errors and the ANEES agree within 1 %.
#include <gtest/gtest.h>

#include <string>

#include "mc/montecarlo.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"
#include "tests/mc/modelled_errors_only.hpp"

namespace {
const std::string kScenario = std::string(R"(name: decimation
alignment_s: 20
segments:
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 10}
  - turn: {angle_deg: 90, radius_m: 20}
  - climb: {grade_pct: 5, duration_s: 10}
  - turn: {angle_deg: -120, rate_dps: 20}
  - brake: {accel_mps2: 2}
imu:
  profile: mpu6050
  gyro_gm_sigma_dps: 0.05
  gyro_gm_tau_s: 3600
  accel_gm_sigma_mg: 1.2
  accel_gm_tau_s: 3600
)") + testdata::kImuUnmodelledErrorsOff + R"(gps:
  pos_sigma_h_m: 2
  pos_sigma_v_m: 4
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
  outages:
    - {start_s: 45, duration_s: 20}
trials: 40
seed: 5
filter:
  estimators: [ekf15_full]
)";

analysis::EpochStatisticsSummary runWith(const sim::Scenario& sc, const sim::Trajectory& truth, int decimation) {
  mc::RunOptions opt;
  opt.trials = sc.trials;
  opt.threads = 2;
  opt.trial.covariance_decimation = decimation;
  return mc::runMonteCarlo(sc, truth, opt, nullptr).estimators[0].epochs.summary();
}
}  // namespace

TEST(Decimation, RmsAndAneesWithinOnePercentOfDensePropagation) {
  const sim::Scenario sc = sim::loadScenarioFromString(kScenario, "decimation.yaml");
  ASSERT_GT(sc.filter.covariance_decimation, 1) << "the default must be the decimated propagation this test covers";
  const sim::Trajectory truth = sim::generateTruth(sc);
  const auto dense = runWith(sc, truth, 1);
  const auto fast = runWith(sc, truth, sc.filter.covariance_decimation);
  ASSERT_EQ(dense.epochs.size(), fast.epochs.size());
  using analysis::Channel;
  int compared = 0;
  for (std::size_t k = 0; k < dense.epochs.size(); ++k) {
    const auto& d = dense.epochs[k];
    const auto& f = fast.epochs[k];
    if (d.records == 0) continue;
    for (const Channel c : {Channel::kPosHorizontal, Channel::kPosU, Channel::kVelNorm, Channel::kAttNorm}) {
      const double a = d.channels[analysis::index(c)].rms, b = f.channels[analysis::index(c)].rms;
      EXPECT_NEAR(b, a, 0.01 * a) << analysis::toString(c) << " at t = " << d.t;
    }
    const double a = d.nees[0].average, b = f.nees[0].average;
    EXPECT_NEAR(b, a, 0.01 * a) << "ANEES at t = " << d.t;
    ++compared;
  }
  EXPECT_GE(compared, 40);  // the drive after the aligned start
}
