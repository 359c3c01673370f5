// The effective sensor error (sim/effective_error.hpp): the truth of the filter's gyro-drift and
// accelerometer-bias states is exactly what the compensated measurement still carries, and the
// filter-noise rule reduces to the truth's own model where that model is a Gauss-Markov process.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/effective_error.hpp"
#include "sim/filter_setup.hpp"
#include "sim/imu_model.hpp"
#include "tests/sim/static_truth.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG0 = 9.80665;

// Every error term that is not noise, at MPU-6050 sizes and larger, so that each one shows.
sim::ImuConfig deterministicErrors() {
  sim::ImuConfig c;
  c.rate_hz = 100.0;
  c.mounting_rpy = Eigen::Vector3d(3.0, -2.0, 30.0) * kDeg;  // not the identity: the rotations matter
  sim::ImuErrors& e = c.errors;
  e.gyro_turn_on = Eigen::Vector3d::Constant(0.16 * kDeg);
  e.accel_turn_on = Eigen::Vector3d::Constant(1e-3 * kG0);
  e.gyro_scale_sigma = Eigen::Vector3d::Constant(0.01);
  e.accel_scale_sigma = Eigen::Vector3d::Constant(0.01);
  e.gyro_misalign_sigma = 0.01;
  e.accel_misalign_sigma = 0.01;
  e.gyro_g_sensitivity = 0.1 * kDeg / kG0;
  return c;
}

TEST(EffectiveError, GivenNoiselessSensorErrorsOnAMovingVehicle_WhenSampled_ThenMeasuredMinusTrueIsTheEffectiveError) {
  // Given a vehicle turning at 20 deg/s while accelerating, and an IMU with turn-on biases, scale
  // factor, misalignment and g-sensitivity but no noise, quantisation or saturation
  const Eigen::Vector3d w_b(0.05, -0.02, 20.0 * kDeg), f_b(1.5, 2.4, 9.79);
  const sim::Trajectory truth = testtruth::constantIncrements(0.01, 50, w_b, f_b);
  sim::ImuSynthesizer imu(deterministicErrors(), truth, 42, 3);
  for (int k = 0; k < 50; ++k) {
    // When a sample is rotated into the body frame as the harness does
    const nav::ImuIncrement inc = imu.next();
    const Eigen::Vector3d w_meas_b = imu.R_bs() * inc.dtheta_b / inc.dt, f_meas_b = imu.R_bs() * inc.dvel_b / inc.dt;
    // Then what is left after removing the truth is the effective error, and not the bias alone
    const sim::ImuErrorState es = imu.errorState();
    ASSERT_LT((w_meas_b - w_b - es.gyro_error_b).norm(), 1e-15);
    ASSERT_LT((f_meas_b - f_b - es.accel_error_b).norm(), 1e-13);
    EXPECT_GT((es.gyro_error_b - es.gyro_bias_b).norm(), 1e-4);   // scale, misalignment and G f matter here
    EXPECT_GT((es.accel_error_b - es.accel_bias_b).norm(), 1e-2);
  }
}

TEST(EffectiveError, GivenATruthOfGaussMarkovBiasesAlone_WhenTheRuleIsApplied_ThenItIsTheTruthsOwnModel) {
  // Given Gauss-Markov biases only (the urban_outages truth)
  sim::ImuErrors e;
  e.gyro_gm_sigma = Eigen::Vector3d(0.05, 0.06, 0.07) * kDeg;
  e.gyro_gm_tau = Eigen::Vector3d(3600.0, 100.0, 1000.0);
  e.accel_gm_sigma = Eigen::Vector3d(1.1, 1.2, 1.3) * 1e-3 * kG0;
  e.accel_gm_tau = Eigen::Vector3d::Constant(3600.0);
  // When the rule derives the filter's bias model
  const sim::MatchedBiasModels m = sim::matchedBiasModel(e, Eigen::Matrix3d::Identity(), sim::DriveMotion::atRest());
  // Then it is that model
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.gyro.sigma(i) / e.gyro_gm_sigma(i), 1.0, 1e-14);
    EXPECT_NEAR(m.gyro.tau(i) / e.gyro_gm_tau(i), 1.0, 1e-12);
    EXPECT_NEAR(m.accel.sigma(i) / e.accel_gm_sigma(i), 1.0, 1e-14);
    EXPECT_NEAR(m.accel.tau(i) / e.accel_gm_tau(i), 1.0, 1e-12);
  }
}

// The mpu6050-like budget: turn-on residual, instability (100 s) and rate random walk, g-sensitivity,
// scale factor and misalignment on the gyro; turn-on, scale and misalignment on the accelerometer.
sim::ImuErrors mpu6050LikeBudget() {
  sim::ImuErrors e;
  e.gyro_turn_on = Eigen::Vector3d::Constant(0.16 * kDeg);
  e.gyro_gm_sigma = Eigen::Vector3d::Constant(10.0 * 1.076 / 3600.0 * kDeg);
  e.gyro_gm_tau = Eigen::Vector3d::Constant(100.0);
  e.gyro_rrw = Eigen::Vector3d::Constant(1e-6);
  e.gyro_g_sensitivity = 0.1 * kDeg / kG0;
  e.gyro_scale_sigma = Eigen::Vector3d::Constant(0.002);
  e.gyro_misalign_sigma = 1e-3;
  e.accel_turn_on = Eigen::Vector3d::Constant(1.1e-3 * kG0);
  e.accel_scale_sigma = Eigen::Vector3d::Constant(1e-3);
  e.accel_misalign_sigma = 1e-3;
  return e;
}

TEST(EffectiveError, GivenConstantAndMotionDependentTerms_WhenTheRuleIsApplied_ThenSigmaCoversThemAndQIsTheTruthsWander) {
  // Given the mpu6050-like budget: turn-on residual, instability, g-sensitivity, scale, misalignment
  const sim::ImuErrors e = mpu6050LikeBudget();
  // and a drive turning steadily at 10 deg/s, gravity on z
  sim::DriveMotion motion = sim::DriveMotion::atRest();
  motion.omega_ib_b_mean.z() = 10.0 * kDeg;
  // When the rule derives the filter's bias model
  const sim::MatchedBiasModels m = sim::matchedBiasModel(e, Eigen::Matrix3d::Identity(), motion);
  // Then each axis' variance is the sum of every term it absorbs
  const double g2 = kG0 * kG0, w2 = std::pow(10.0 * kDeg, 2);
  const double base = std::pow(e.gyro_turn_on(0), 2) + std::pow(e.gyro_gm_sigma(0), 2) + std::pow(e.gyro_g_sensitivity, 2) * g2;
  EXPECT_NEAR(m.gyro.sigma(0), std::sqrt(base + 1e-6 * w2), 1e-15);              // x: misalignment of the yaw rate
  EXPECT_NEAR(m.gyro.sigma(2), std::sqrt(base + std::pow(0.002, 2) * w2), 1e-15);  // z: its scale factor
  EXPECT_NEAR(m.accel.sigma(0), std::sqrt(std::pow(1.1e-3 * kG0, 2) + 1e-6 * g2), 1e-15);
  EXPECT_NEAR(m.accel.sigma(2), std::sqrt(std::pow(1.1e-3 * kG0, 2) + 1e-6 * g2), 1e-15);
  // And the driving noise is the truth's in-run wander (GM + rate random walk), not the turn-on
  const double q = 2.0 * std::pow(e.gyro_gm_sigma(0), 2) / 100.0 + 1e-12;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(2.0 * std::pow(m.gyro.sigma(i), 2) / m.gyro.tau(i) / q, 1.0, 1e-12);
  // And a bias with no in-run wander is a random constant
  EXPECT_GE(m.accel.tau(0), 1e12);
}

TEST(EffectiveError, GivenAFluctuatingMotion_WhenTheRuleIsApplied_ThenItsErrorsAreEquivalentWhiteNoiseNotBias) {
  // Given scale factor, misalignment and g-sensitivity, and a motion whose yaw rate fluctuates
  // (zero mean, (10 deg/s)^2, correlated over 2 s) and whose specific force fluctuates by 1 m/s^2
  // on x (0.5 s), gravity on z
  sim::ImuErrors e;
  e.gyro_scale_sigma = Eigen::Vector3d::Constant(0.002);
  e.gyro_misalign_sigma = 1e-3;
  e.gyro_g_sensitivity = 0.1 * kDeg / kG0;
  e.accel_scale_sigma = Eigen::Vector3d::Constant(1e-3);
  e.accel_misalign_sigma = 1e-3;
  sim::DriveMotion motion = sim::DriveMotion::atRest();
  const double w_var = std::pow(10.0 * kDeg, 2);
  motion.omega_ib_b_cov(2, 2) = w_var;
  motion.f_ib_b_cov(0, 0) = 1.0;
  motion.rate_correlation_time = 2.0;
  motion.force_correlation_time = 0.5;
  // When the rule derives the filter's model
  const sim::MatchedBiasModels m = sim::matchedBiasModel(e, Eigen::Matrix3d::Identity(), motion);
  // Then the fluctuation is white noise of PSD 2 tau var: z gyro through its scale factor, x and y
  // through the misalignment, every axis through the g-sensitivity; the accelerometer likewise
  const double G2 = std::pow(e.gyro_g_sensitivity, 2);
  EXPECT_NEAR(m.gyro_extra_psd(2), 2.0 * 2.0 * 4e-6 * w_var + 2.0 * 0.5 * G2 * 1.0, 1e-18);
  EXPECT_NEAR(m.gyro_extra_psd(0), 2.0 * 2.0 * 1e-6 * w_var + 2.0 * 0.5 * G2 * 1.0, 1e-18);
  EXPECT_NEAR(m.accel_extra_psd(0), 2.0 * 0.5 * 1e-6 * 1.0, 1e-18);
  EXPECT_NEAR(m.accel_extra_psd(1), 2.0 * 0.5 * 1e-6 * 1.0, 1e-18);  // the x fluctuation through misalignment
  // And only the constant part, gravity, is in the bias sigma (g-sensitivity at 1 g)
  EXPECT_NEAR(m.gyro.sigma(2), e.gyro_g_sensitivity * kG0, 1e-15);
}

TEST(MotionStatistics, GivenARateThatOscillates_WhenStreamed_ThenItsCorrelationTimeIsTheOnesOfACosine) {
  // Given a yaw rate of period 10 s sampled at 50 Hz for 1000 s: its autocorrelation is
  // cos(2 pi L / 10 s), which falls to 1/e at L = 10 s acos(1/e) / (2 pi) = 1.909 s
  sim::MotionStatistics ms;
  const double dt = 0.02, P = 10.0;
  for (int k = 0; k < 50000; ++k) {
    const double t = (k + 0.5) * dt;
    ms.add(Eigen::Vector3d(0.0, 0.0, 0.2 * std::cos(2.0 * std::numbers::pi * t / P)), Eigen::Vector3d(0.0, 0.0, 9.8), dt);
  }
  // When the statistics are read
  const sim::DriveMotion m = ms.result();
  // Then (the 0.1 s block means leave the correlation's shape, to the interpolation's 1 %)
  EXPECT_NEAR(m.rate_correlation_time, P * std::acos(std::exp(-1.0)) / (2.0 * std::numbers::pi), 0.02);
  EXPECT_NEAR(m.omega_ib_b_cov(2, 2), 0.02, 1e-5);  // 0.2^2 / 2
  EXPECT_NEAR(m.f_ib_b_mean.z(), 9.8, 1e-9);
  EXPECT_EQ(m.force_correlation_time, 0.0);  // a constant has no fluctuation
}

TEST(EffectiveError, GivenAMountingRotation_WhenTheRuleIsApplied_ThenTheVariancesFollowTheAxesIntoTheBody) {
  // Given a sensor whose x axis alone has a bias, mounted with its x axis along the body's forward y
  sim::ImuErrors e;
  e.gyro_turn_on = Eigen::Vector3d(0.2 * kDeg, 0.0, 0.0);
  const Eigen::Matrix3d R_bs = sim::mountingRotation(Eigen::Vector3d(0.0, 0.0, 90.0) * kDeg);
  ASSERT_NEAR((R_bs * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  // When the rule derives the filter's bias model in body axes
  const sim::MatchedBiasModels m = sim::matchedBiasModel(e, R_bs, sim::DriveMotion::atRest());
  // Then the body's y axis carries it
  EXPECT_NEAR(m.gyro.sigma(1), 0.2 * kDeg, 1e-15);
  EXPECT_NEAR(m.gyro.sigma(0), 0.0, 1e-15);
}

}  // namespace

// The initial gyro sigma when the alignment takes the static mean rate as the drift estimate
// (sim::filterConfigOf's static_gyro_average_s): the turn-on, which that mean measured, leaves the
// rule's sigma; the mean's own noise ARW / sqrt(T) joins it; a p0 key still wins.
TEST(FilterSetup, GivenAStaticGyroMean_WhenTheFilterIsConfigured_ThenTheInitialGyroSigmaDropsTheTurnOnAndAddsTheMeansNoise) {
  // Given a sensor with a large turn-on bias and a Gauss-Markov drift, at rest
  sim::Scenario sc;
  sc.imu.rate_hz = 100.0;
  sc.imu.errors.gyro_turn_on = Eigen::Vector3d::Constant(20.0 * kDeg);
  sc.imu.errors.gyro_gm_sigma = Eigen::Vector3d::Constant(0.01 * kDeg);
  sc.imu.errors.gyro_gm_tau = Eigen::Vector3d::Constant(100.0);
  sc.imu.errors.gyro_arw = Eigen::Vector3d::Constant(0.005 * kDeg);
  const sim::DriveMotion rest = sim::DriveMotion::atRest();
  // When configured without and with an 8 s static mean
  const nav::FilterConfig plain = sim::filterConfigOf(sc, nav::ErrorModel::kFull, rest);
  const nav::FilterConfig averaged = sim::filterConfigOf(sc, nav::ErrorModel::kFull, rest, 8.0);
  sc.filter.p0_gyro_bias = Eigen::Vector3d::Constant(1e-4);
  const nav::FilterConfig keyed = sim::filterConfigOf(sc, nav::ErrorModel::kFull, rest, 8.0);
  // Then
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(plain.p0.gyro_drift(i), std::hypot(20.0, 0.01) * kDeg, 1e-12);
    const double expected = std::sqrt(std::pow(0.01 * kDeg, 2) + std::pow(averaged.imu.gyro_arw(i), 2) / 8.0);
    EXPECT_NEAR(averaged.p0.gyro_drift(i) / expected, 1.0, 1e-9);
    EXPECT_EQ(averaged.imu.gyro_drift.sigma(i), plain.imu.gyro_drift.sigma(i));  // the model itself is unchanged
    EXPECT_EQ(keyed.p0.gyro_drift(i), 1e-4);
  }
}

namespace {

TEST(EffectiveError, GivenTheCompleteLayout_WhenTheRuleIsApplied_ThenTheDriftKeepsOnlyTheTurnOnAndTheRandomWalk) {
  // Given the MPU-6050's gyro terms (turn-on, in-run Gauss-Markov drift, rate random walk, scale
  // factor, misalignment, g-sensitivity) and a motion that turns and fluctuates
  const sim::ImuErrors e = mpu6050LikeBudget();
  sim::DriveMotion motion = sim::DriveMotion::atRest();
  motion.omega_ib_b_mean.z() = 10.0 * kDeg;
  motion.omega_ib_b_cov(2, 2) = std::pow(10.0 * kDeg, 2);
  motion.f_ib_b_cov(0, 0) = 1.0;
  motion.rate_correlation_time = 2.0;
  motion.force_correlation_time = 0.5;
  // When the rule derives the 48-state layout's model (scale, g-sensitivity, misalignment and
  // in-run drift states)
  const sim::MatchedBiasModels m = sim::matchedBiasModel(e, Eigen::Matrix3d::Identity(), motion, true, true, true, true);
  // Then the drift state is the turn-on constant with the rate random walk as its only Q, the
  // in-run drift is a state of its own with the truth's sigma and tau, and no motion-dependent
  // error is left to the white noise or the biases
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.gyro.sigma(i), e.gyro_turn_on(i), 1e-18);
    EXPECT_NEAR(2.0 * std::pow(m.gyro.sigma(i), 2) / m.gyro.tau(i), std::pow(e.gyro_rrw(i), 2), 1e-24);
    EXPECT_NEAR(m.gyro_wander.sigma(i), e.gyro_gm_sigma(i), 1e-18);
    EXPECT_EQ(m.gyro_wander.tau(i), 100.0);
    EXPECT_EQ(m.gyro_extra_psd(i), 0.0);
    EXPECT_EQ(m.accel_extra_psd(i), 0.0);
    EXPECT_NEAR(m.accel.sigma(i), e.accel_turn_on(i), 1e-18);
  }
  // And without those states the same terms are in the drift (the 15-state rule above)
  const sim::MatchedBiasModels m15 = sim::matchedBiasModel(e, Eigen::Matrix3d::Identity(), motion);
  EXPECT_GT(m15.gyro.sigma(0), m.gyro.sigma(0));
  EXPECT_GT(m15.gyro_extra_psd(0), 0.0);
  EXPECT_EQ(m15.gyro_wander.sigma, Eigen::Vector3d::Zero());
}

}  // namespace
