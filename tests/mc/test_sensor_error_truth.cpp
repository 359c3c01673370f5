// The truth of the bias states inside the Monte Carlo (mc/trial.cpp, sim/effective_error.hpp):
// with g-sensitivity, scale factor and misalignment in the truth, a filter told their size by the
// documented rule is consistent block by block and as a whole state only when its gyro-drift and
// accel-bias errors are taken against the effective sensor error, not against the bias alone.
//
// The drive is a vehicle at rest: rate and specific force are constant, so every error term is a
// constant the filter's long-tau Gauss-Markov states model exactly. (On a drive the motion-dependent
// parts change at every turn and acceleration, faster than the bias states' tau, and the filter
// is not consistent; urban_outages_full_errors shows that cost. At rest the heading is
// unobservable and drifts with the z-gyro error, so the gyro errors are sized to keep that drift a
// few degrees, inside the linearisation; at the MPU-6050's 0.1 deg/s/g it would be ~60 deg.)
// Thresholds: Student-t bands of the trial-mean NEES (analysis/trial_consistency.hpp) at a family
// level of 1 % over the checks, Bonferroni.
#include <gtest/gtest.h>

#include <string>

#include <Eigen/Cholesky>

#include "analysis/trial_consistency.hpp"
#include "mc/montecarlo.hpp"
#include "sim/imu_model.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace {

// Ten minutes at rest with every deterministic error term the filter has no state for: turn-on
// residuals (0.005 deg/s, the profile's 1.1-1.3 mg), 0.01 deg/s/g g-sensitivity, the profile's 0.2 %
// gyro and 0.1 % accel scale factor and 1 mrad misalignment; the datasheet's white noise; no
// Gauss-Markov drift; no quantisation (it is white noise to the filter).
// The filter has no noise keys: the rule of sim/effective_error.hpp tells it the truth's budget.
const char* kScenario = R"(name: static_deterministic_errors
alignment_s: 30
segments:
  - wait: {duration_s: 570}
imu:
  profile: mpu6050
  gyro_turn_on_dps: 0.005
  gyro_g_sensitivity_dps_per_g: 0.01
  gyro_gm_sigma_dph: 0
  accel_gm_sigma_mg: 0
  gyro_full_scale_dps: 0
  accel_full_scale_g: 0
gps:
  pos_sigma_h_m: 2
  pos_sigma_v_m: 4
  vel_sigma_mps: 0.1
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
trials: 100
seed: 5
filter:
  estimators: [ekf15_full]
  azimuth: given
  azimuth_sigma_deg: 1
)";

TEST(SensorErrorTruth, GivenDeterministicSensorErrorsAtRest_WhenTheFilterIsToldTheirSize_ThenEveryBlockAndTheWholeStateAreConsistent) {
  // Given the scenario and its Monte Carlo
  const sim::Scenario sc = sim::loadScenarioFromString(kScenario, "static_deterministic_errors.yaml");
  const sim::Trajectory truth = sim::generateTruth(sc);
  mc::RunOptions opt;
  opt.trials = sc.trials;
  opt.threads = 2;
  // Beside the engine's statistics, the gyro-block NEES against the bias alone (the old truth).
  std::vector<double> bias_only_ratio;
  const mc::MonteCarloResult res = mc::runMonteCarlo(sc, truth, opt, {});
  for (std::uint32_t k = 0; k < 20; ++k) {
    sim::ImuSynthesizer imu(sc.imu, truth, sc.seed, k);  // the trial's constants, drawn again
    const sim::ImuTrialConstants& c = imu.constants();
    const Eigen::Matrix3d R_bs = imu.R_bs(), R_sb = R_bs.transpose();
    double sum = 0.0;
    int n = 0;
    mc::runTrial(sc, truth, mc::estimatorsOf(sc), k, mc::TrialOptions{}, [&](const mc::TrialEpoch& ep) {
      const sim::TruthSample& s = truth[static_cast<std::size_t>(std::llround(ep.t / truth.dt()))];
      const Eigen::Vector3d w = s.imu.dtheta_b / truth.dt(), f = s.imu.dvel_b / truth.dt();
      const Eigen::Vector3d motion_part = R_bs * ((c.gyro_scale + c.gyro_misalign) * R_sb * w + c.gyro_g_sensitivity * R_sb * f);
      const Eigen::Vector3d e = ep.error.segment<3>(9) - motion_part;  // bias alone minus the estimate
      sum += e.dot(ep.P.block<3, 3>(9, 9).ldlt().solve(e));
      ++n;
    });
    bias_only_ratio.push_back(sum / (3.0 * n));
  }
  const std::vector<analysis::TrialMeanWindowSummary> tm = res.estimators[0].trial_means.summary();
  ASSERT_EQ(tm.front().window.name, "all");
  const double alpha = 0.01 / 6.0;  // six groups tested below
  // Then every block and the whole state are consistent over the run
  for (const analysis::NeesGroup g : {analysis::NeesGroup::kState, analysis::NeesGroup::kPosition, analysis::NeesGroup::kVelocity,
                                      analysis::NeesGroup::kAttitude, analysis::NeesGroup::kGyro, analysis::NeesGroup::kAccel}) {
    const analysis::TrialMeanStats& s = tm.front().groups[analysis::index(g)];
    EXPECT_EQ(s.trials, sc.trials);
    EXPECT_TRUE(s.consistent(alpha)) << analysis::toString(g) << ": trial-mean NEES / dof " << s.mean_ratio << " +- "
                                     << s.standard_error << " (t = " << s.t << ")";
  }
  // And against the bias alone the gyro block is far outside: the 0.01 deg/s g-sensitivity at 1 g
  // (36 deg/h) is an error the estimate carries and the bias does not
  double mean_bias_only = 0.0;
  for (double r : bias_only_ratio) mean_bias_only += r / static_cast<double>(bias_only_ratio.size());
  EXPECT_GT(mean_bias_only, 10.0) << "gyro-block NEES / dof against the bias alone";
}

}  // namespace
