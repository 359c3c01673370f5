// The wheel odometer's synthesis (sim/odometer_model.hpp) on an analytic drive: a car heading north
// at s(t) = 10 + 2 sin(0.5 t) m/s, whose rolled distance is D(t) = 10 t + 4 (1 - cos(0.5 t)). The
// readings must add up to (1 + k) D in whole pulses, carry the configured speed noise (chi-square
// bounds on the normalised residuals), lose readings at the configured rate (binomial bounds) and
// repeat bit for bit.
#include <gtest/gtest.h>

#include <cmath>

#include <boost/math/distributions/chi_squared.hpp>

#include "sim/odometer_model.hpp"

namespace {

constexpr double kDt = 0.01;
constexpr double kDuration = 200.0;

double rolled(double t) { return 10.0 * t + 4.0 * (1.0 - std::cos(0.5 * t)); }

sim::Trajectory analyticDrive() {
  std::vector<sim::TruthSample> samples;
  const int n = static_cast<int>(std::lround(kDuration / kDt));
  for (int k = 0; k <= n; ++k) {
    sim::TruthSample s;
    s.state.t = k * kDt;
    s.state.v_l = Eigen::Vector3d(0.0, 10.0 + 2.0 * std::sin(0.5 * s.state.t), 0.0);
    samples.push_back(s);
  }
  return sim::Trajectory(kDt, std::move(samples));
}

sim::OdometerSensor sensor() {
  sim::OdometerSensor o;
  o.present = true;
  o.rate_hz = 10.0;
  o.wheel_radius = 0.3;
  o.pulses_per_rev = 48;
  o.scale_sigma = 0.01;
  o.speed_noise = 0.0;
  o.dropout = 0.0;
  return o;
}

}  // namespace

TEST(OdometerModel, GivenNoNoise_ThenTheReadingsAreTheScaledRolledDistanceInWholePulsesOverContiguousIntervals) {
  // Given
  const sim::Trajectory truth = analyticDrive();
  const sim::OdometerSensor o = sensor();
  // When
  const sim::OdometerSynthesizer odo(o, truth, 5, 3);
  // Then
  const auto& r = odo.readings();
  ASSERT_EQ(r.size(), 2000u);
  const double k = odo.scaleFactor();
  EXPECT_NE(k, 0.0);
  double total = 0.0, t_prev = 0.0;
  for (const nav::OdometerMeasurement& m : r) {
    EXPECT_DOUBLE_EQ(m.t0, t_prev);
    EXPECT_NEAR(m.t1 - m.t0, 0.1, 1e-12);
    const double pulses = m.distance / o.quantum();
    EXPECT_NEAR(pulses, std::round(pulses), 1e-9);
    // Within one pulse of the interval's scaled distance (trapezoid error: 1e-7 m).
    EXPECT_LT(std::abs(m.distance - (1.0 + k) * (rolled(m.t1) - rolled(m.t0))), o.quantum() + 1e-6);
    total += m.distance;
    t_prev = m.t1;
  }
  EXPECT_LT(std::abs(total - (1.0 + k) * rolled(kDuration)), o.quantum() + 1e-5);
}

TEST(OdometerModel, GivenTwoHundredTrials_ThenTheScaleFactorsHaveTheConfiguredSigma) {
  const sim::Trajectory truth = analyticDrive();
  const sim::OdometerSensor o = sensor();
  double sum_sq = 0.0;
  constexpr int kTrials = 200;
  for (int i = 0; i < kTrials; ++i) {
    const double z = sim::OdometerSynthesizer(o, truth, 11, static_cast<std::uint32_t>(i)).scaleFactor() / o.scale_sigma;
    sum_sq += z * z;
  }
  const boost::math::chi_squared chi(kTrials);
  EXPECT_GT(sum_sq, boost::math::quantile(chi, 0.0005));
  EXPECT_LT(sum_sq, boost::math::quantile(chi, 0.9995));
}

TEST(OdometerModel, GivenSpeedNoise_ThenTheReadingsScatterWithItsSigma) {
  // Given 0.05 m/s of tyre slip per reading, faded by s^2 / (s^2 + 4) at 8-12 m/s, counted in
  // pulses of 0.6 mm (rounding variance q^2 / 6, 0.3 % of the slip's)
  const sim::Trajectory truth = analyticDrive();
  sim::OdometerSensor o = sensor();
  o.speed_noise = 0.05;
  o.wheel_radius = 0.1;
  o.pulses_per_rev = 1000;
  // When
  const sim::OdometerSynthesizer odo(o, truth, 5, 4);
  // Then: the sum of (residual / predicted sigma)^2 is chi-square with one dof per reading (the
  // slip is a random walk of the rolled distance: each reading's residual is its own increment).
  const double k = odo.scaleFactor(), q = o.quantum(), T = 0.1;
  double sum = 0.0;
  int n = 0;
  for (const nav::OdometerMeasurement& m : odo.readings()) {
    const double s = 10.0 + 2.0 * std::sin(0.5 * m.t1);
    const double fade = s * s / (s * s + 4.0);
    const double var = std::pow(o.speed_noise * T * fade, 2) + q * q / 6.0;
    const double e = m.distance - (1.0 + k) * (rolled(m.t1) - rolled(m.t0));
    sum += e * e / var;
    ++n;
  }
  const boost::math::chi_squared chi(n);
  EXPECT_GT(sum, boost::math::quantile(chi, 0.0005));
  EXPECT_LT(sum, boost::math::quantile(chi, 0.9995));
}

TEST(OdometerModel, GivenDropouts_ThenTheLostShareIsTheConfiguredOneAndTheNextReadingCoversTheGap) {
  const sim::Trajectory truth = analyticDrive();
  sim::OdometerSensor o = sensor();
  o.dropout = 0.2;
  const sim::OdometerSynthesizer odo(o, truth, 5, 6);
  const double n = 2000.0;
  EXPECT_EQ(odo.readings().size() + odo.dropouts(), 2000u);
  // Binomial(2000, 0.2): 400 +- 17.9; 3.3 sigma is the 0.999 two-sided band.
  EXPECT_LT(std::abs(static_cast<double>(odo.dropouts()) - 0.2 * n), 3.3 * std::sqrt(n * 0.2 * 0.8));
  double total = 0.0, t_prev = 0.0;
  bool longer = false;
  for (const nav::OdometerMeasurement& m : odo.readings()) {
    EXPECT_DOUBLE_EQ(m.t0, t_prev);
    longer = longer || m.t1 - m.t0 > 0.15;
    total += m.distance;
    t_prev = m.t1;
  }
  EXPECT_TRUE(longer);
  EXPECT_LT(std::abs(total - (1.0 + odo.scaleFactor()) * rolled(t_prev)), o.quantum() + 1e-5);
}

TEST(OdometerModel, GivenTheSameSeedAndTrial_ThenTheReadingsRepeatBitForBitAndAnotherTrialDiffers) {
  const sim::Trajectory truth = analyticDrive();
  sim::OdometerSensor o = sensor();
  o.speed_noise = 0.05;
  o.dropout = 0.1;
  const sim::OdometerSynthesizer a(o, truth, 9, 2), b(o, truth, 9, 2), c(o, truth, 9, 3);
  ASSERT_EQ(a.readings().size(), b.readings().size());
  for (std::size_t i = 0; i < a.readings().size(); ++i) {
    EXPECT_EQ(a.readings()[i].distance, b.readings()[i].distance);
    EXPECT_EQ(a.readings()[i].t1, b.readings()[i].t1);
  }
  EXPECT_NE(a.scaleFactor(), c.scaleFactor());
}

TEST(OdometerModel, GivenARateThatDoesNotDivideTheImuRate_ThenItRefusesNamingTheSource) {
  const sim::Trajectory truth = analyticDrive();
  sim::OdometerSensor o = sensor();
  o.rate_hz = 30.0;
  try {
    sim::OdometerSynthesizer(o, truth, 1, 0, "drive.yaml");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("drive.yaml"), std::string::npos) << e.what();
  }
}
