// The wheel odometer's update (nav/odometer.hpp) on the 16-state filter: its H against what the
// filter's own feedback does to the innovation (a correction dx changes the prediction by -H dx,
// the mean over the state history included), its noise, and its refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "nav/attitude.hpp"
#include "nav/land_aids.hpp"
#include "nav/odometer.hpp"

namespace {

// A 16-state filter turning at 0.3 rad/s and accelerating forward, 30 samples at 100 Hz in, with
// a mounting rotation and a lever arm to the rear axle.
nav::Ekf16 movingFilter(double odometer_window = 0.0) {
  nav::FilterConfig cfg;
  cfg.odometer.window = odometer_window;
  cfg.imu.gyro_arw.setConstant(1e-3);
  cfg.imu.accel_vrw.setConstant(1e-2);
  cfg.imu.gyro_drift.sigma.setConstant(1e-4);
  cfg.imu.accel_bias.sigma.setConstant(1e-2);
  cfg.nhc.R_vb = nav::rotationLbFromEuler({0.01, 0.02, -0.03});
  cfg.nhc.lever_arm_b = Eigen::Vector3d(0.1, -1.4, -0.3);
  cfg.odometer.on = true;
  cfg.odometer.scale_sigma = 0.01;
  nav::NavState s0;
  s0.lat = 0.7;
  s0.lon = 0.2;
  s0.h = 200.0;
  s0.v_l = Eigen::Vector3d(6.0, 9.0, 0.2);
  s0.q_lb = nav::quatLbFromEuler({0.02, -0.04, 0.6});
  nav::Ekf16 ekf;
  EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  const double dt = 0.01;
  for (int k = 1; k <= 30; ++k) {
    const nav::ImuIncrement inc =
        nav::incrementFromRates(k * dt, dt, Eigen::Vector3d(0.01, -0.02, 0.3), Eigen::Vector3d(0.3, 1.5, 9.8));
    EXPECT_EQ(ekf.predict(inc), nav::Status::kOk);
  }
  return ekf;
}

double innovation(const nav::Ekf16& ekf, const nav::OdometerMeasurement& m) {
  double p = 0.0;
  Eigen::Matrix<double, 1, 16> H;
  EXPECT_EQ(nav::odometerMeasurement<16>(ekf, m, p, H), nav::Status::kOk);
  return p - m.distance / ((m.t1 - m.t0) * (1.0 + ekf.odometerScale()));
}

}  // namespace

TEST(Odometer, GivenAMovingFilter_WhenEachNavigationAndScaleStateIsFedBack_ThenTheInnovationMovesByMinusHdx) {
  // Given: the last 0.1 s, a distance that matches the prediction (so -predicted = -z)
  nav::Ekf16 ekf = movingFilter();
  nav::OdometerMeasurement m{0.2, 0.3, 0.0};
  double p = 0.0;
  Eigen::Matrix<double, 1, 16> H;
  ASSERT_EQ(nav::odometerMeasurement<16>(ekf, m, p, H), nav::Status::kOk);
  m.distance = p * (m.t1 - m.t0);
  const double nu0 = innovation(ekf, m);
  using L = nav::StateLayout<16>;
  for (int i = 3; i < 16; ++i) {
    // The gyro states enter through the rates: tests/nav/test_nhc.cpp. The accelerometer bias
    // enters through the velocity error it carried over the interval (odometer.cpp).
    if (i >= L::kGyroDrift.index && i < L::kGyroDrift.end()) continue;
    // When
    const double d = 1e-6;
    nav::Ekf16 plus = ekf, minus = ekf;
    nav::Ekf16::Vector dx = nav::Ekf16::Vector::Zero();
    dx(i) = d;
    plus.feedback(dx);
    minus.feedback(-dx);
    // Then
    const double num = (innovation(minus, m) - innovation(plus, m)) / (2.0 * d);
    EXPECT_NEAR(H(i), num, 1e-6 * (1.0 + std::abs(num))) << "state " << i;
  }
  EXPECT_NEAR(nu0, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(H(L::kOdoScale.index), -p);
  EXPECT_GT(p, 5.0);  // a car in motion
}

TEST(Odometer, GivenAMeasurementThatDisagrees_ThenTheUpdateMovesTheScaleAndSpeedAndTheNisIsNuSquaredOverS) {
  // Given: the counter reads 2 % more than the filter predicts
  nav::Ekf16 ekf = movingFilter();
  nav::OdometerMeasurement m{0.2, 0.3, 0.0};
  double p = 0.0;
  Eigen::Matrix<double, 1, 16> H;
  ASSERT_EQ(nav::odometerMeasurement<16>(ekf, m, p, H), nav::Status::kOk);
  m.distance = 1.02 * p * 0.1;
  nav::OdometerConfig c = ekf.config().odometer;
  c.quantum = 0.02;
  // When
  const nav::OdometerUpdateReport r = nav::updateOdometer(ekf, c, m);
  // Then
  ASSERT_EQ(r.status, nav::Status::kOk);
  EXPECT_NEAR(r.innovation, -0.02 * p, 1e-9);
  EXPECT_NEAR(r.nis, r.innovation * r.innovation / r.S, 1e-12);
  const double R = c.sigma_speed * c.sigma_speed + c.quantum * c.quantum / (6.0 * 0.01);
  EXPECT_GT(r.S, R);
  EXPECT_GT(ekf.odometerScale(), 0.0);  // the counter reads more: part of it is the scale factor
}

TEST(Odometer, GivenIntervalsTheHistoryOrConfigurationCannotServe_ThenTheyAreRefusedAndNothingChanges) {
  nav::Ekf16 ekf = movingFilter();
  const nav::NavState before = ekf.state();
  const nav::OdometerConfig& c = ekf.config().odometer;
  EXPECT_EQ(nav::updateOdometer(ekf, c, {0.31, 0.41, 1.0}).status, nav::Status::kFixInFuture);
  EXPECT_EQ(nav::updateOdometer(ekf, c, {-5.0, -4.9, 1.0}).status, nav::Status::kFixTooOld);
  EXPECT_EQ(nav::updateOdometer(ekf, c, {0.2, 0.2, 0.0}).status, nav::Status::kBadInput);
  EXPECT_EQ(nav::updateOdometer(ekf, c, {0.2, 0.3, std::nan("")}).status, nav::Status::kBadInput);
  EXPECT_EQ(nav::updateOdometer(ekf, c, {-3.0, 0.3, 1.0}).status, nav::Status::kBadInput);  // beyond max_interval
  EXPECT_EQ(ekf.state().v_l, before.v_l);
  EXPECT_EQ(ekf.odometerScale(), 0.0);
}

TEST(Odometer, GivenAWindow_WhenReadingsArrive_ThenTheySumIntoOneUpdateAndTheReadingAfterItIsLeftOut) {
  // Given a moving filter whose odometer sums readings over 0.2 s, and readings of 0.1 s that
  // agree with it to 1 %
  nav::Ekf16 ekf = movingFilter(0.2);
  const auto reading = [&](double t0, double t1) {
    double p = 0.0;
    Eigen::Matrix<double, 1, 16> H;
    EXPECT_EQ(nav::odometerMeasurement<16>(ekf, {t0, t1, 0.0}, p, H), nav::Status::kOk);
    return nav::OdometerMeasurement{t0, t1, 1.01 * p * (t1 - t0)};
  };
  const nav::OdometerMeasurement a = reading(0.05, 0.15), b = reading(0.15, 0.25), c = reading(0.25, 0.30);
  nav::LandVehicleAids<16> aids;
  nav::OdometerUpdateReport rep;
  // When the first reading arrives, then nothing is applied yet
  aids.odometer(ekf, a);
  EXPECT_EQ(aids.counts().odometer_updates, 0u);
  EXPECT_FALSE(aids.takeOdometer(rep));
  // When the second completes the window, then one update over (0.05, 0.25] with the summed
  // distance
  const double nu = innovation(ekf, {0.05, 0.25, a.distance + b.distance});
  aids.odometer(ekf, b);
  EXPECT_EQ(aids.counts().odometer_updates, 1u);
  ASSERT_TRUE(aids.takeOdometer(rep));
  EXPECT_NEAR(rep.innovation, nu, 1e-12);
  // When the next reading continues it, then it is left out and counted, so the next window
  // shares no counted end with this one
  aids.odometer(ekf, c);
  EXPECT_EQ(aids.counts().odometer_updates, 1u);
  EXPECT_EQ(aids.counts().odometer_gap_readings, 1u);
  EXPECT_FALSE(aids.takeOdometer(rep));
  // And with no window every reading is its own update
  nav::Ekf16 plain = movingFilter();
  nav::LandVehicleAids<16> each;
  for (const nav::OdometerMeasurement& m : {a, b, c}) each.odometer(plain, m);
  EXPECT_EQ(each.counts().odometer_updates, 3u);
  EXPECT_EQ(each.counts().odometer_gap_readings, 0u);
}

TEST(Odometer, GivenAWindowTheRecordBreaksOff_WhenTheNextReadingDoesNotContinueIt_ThenItsReadingsAreCountedAndANewOneStarts) {
  // Given a window of 0.2 s with one 0.1 s reading in it
  nav::Ekf16 ekf = movingFilter(0.2);
  nav::LandVehicleAids<16> aids;
  aids.odometer(ekf, {0.02, 0.12, 0.9});
  // When the next reading starts 0.03 s after it ended (a record's gap)
  aids.odometer(ekf, {0.15, 0.25, 0.9});
  // Then the broken window's reading is counted, nothing is applied, and the new window completes
  // with the following reading
  EXPECT_EQ(aids.counts().odometer_broken_readings, 1u);
  EXPECT_EQ(aids.counts().odometer_updates + aids.counts().odometer_rejections, 0u);
  aids.odometer(ekf, {0.25, 0.30, 0.45});
  EXPECT_EQ(aids.counts().odometer_updates + aids.counts().odometer_rejections, 0u);  // 0.15 s: not yet
}

TEST(Odometer, GivenADistanceTheFilterKnowsToSigma_ThenTheRoundingVarianceIsThatOfACounterWithARandomPhase) {
  // Given a 2 cm pulse and distances from exactly known to spread over many pulses.
  constexpr double q = 0.02;
  // Then a known distance rounds by -r or q - r (r = d mod q) with variance r (q - r): none for a
  // wheel that did not turn, 0.21 q^2 at r = 0.3 q; a spread-out one by q^2 / 6 on average.
  EXPECT_EQ(nav::roundingVariance(q, 0.0, 0.0), 0.0);
  EXPECT_NEAR(nav::roundingVariance(q, 5.3 * q, 0.0), 0.21 * q * q, 1e-15);
  EXPECT_NEAR(nav::roundingVariance(q, -0.7 * q, 0.0), 0.21 * q * q, 1e-15);
  EXPECT_NEAR(nav::roundingVariance(q, 0.37 * q, 3.0 * q), q * q / 6.0, 1e-15);
  EXPECT_EQ(nav::roundingVariance(0.0, 0.3, 0.1), 0.0);
  // And the two ways of computing it meet at sigma = q / 2.
  for (const double m : {0.0, 0.13 * q, 0.5 * q, 0.91 * q})
    EXPECT_NEAR(nav::roundingVariance(q, m, 0.5 * q * (1.0 - 1e-12)), nav::roundingVariance(q, m, 0.5 * q), 1e-12 * q * q);
  // And it is what a counter with a uniform phase does to a normal distance, by Monte Carlo:
  // 200000 draws each; the sample mean of e^2 has a standard error s(e^2) / sqrt(n) from the draws
  // themselves, and each case is within 4 of them (a 6e-5 chance per case if the formula is right).
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double cases[][2] = {{0.0, 0.05}, {0.3, 0.0}, {0.7, 0.3}, {0.2, 0.49}, {0.2, 0.51}, {4.4, 2.0}, {-0.1, 0.1}};
  for (const auto& c : cases) {
    const double mean = c[0] * q, sigma = c[1] * q;
    constexpr int n = 200000;
    double s1 = 0.0, s2 = 0.0;
    for (int i = 0; i < n; ++i) {
      const double d = mean + sigma * normal(rng), u = uniform(rng);
      const double e = q * (std::floor(u + d / q) - std::floor(u)) - d;
      s1 += e * e;
      s2 += e * e * e * e;
    }
    const double m2 = s1 / n, se = std::sqrt(std::max(0.0, s2 / n - m2 * m2) / n);
    EXPECT_NEAR(nav::roundingVariance(q, mean, sigma), m2, 4.0 * se + 1e-18) << "mean " << c[0] << " q, sigma " << c[1] << " q";
  }
}

TEST(Odometer, GivenACarRockingAtRest_ThenItsWindowsAreSpacedByTwoCorrelationTimesAndInMotionNot) {
  nav::IdleMotionConfig idle;
  idle.fade_speed = 2.0;
  EXPECT_EQ(nav::odometerRestEvery(idle, 0.0, 0.6), 1);  // no rocking in the model
  idle.sigma = 0.002;
  idle.tau = 1.0;
  EXPECT_EQ(nav::odometerRestEvery(idle, 0.0, 0.6), 4);  // 2 s over 0.5 s windows a reading apart
  EXPECT_EQ(nav::odometerRestEvery(idle, 0.0, 0.5), 4);  // exactly 4: not 5 on a rounded stamp
  EXPECT_EQ(nav::odometerRestEvery(idle, 0.0, 0.5 * (1.0 - 1e-9)), 4);
  EXPECT_EQ(nav::odometerRestEvery(idle, 1.0, 0.6), 1);  // (1 - fade)^4 = 0.41: in motion
}
