// The car's random slip (sim/vehicle_motion.hpp) against the second-order model the 19-state
// filter carries of it (sim::slipPairLags, nav/error_model.hpp: the slip pair): the model's lags
// must reproduce the truth generator's own variance of the slip's rate, measured on the generator,
// not on the formula.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "sim/vehicle_motion.hpp"

namespace {

// Given the truth's smooth noise with tau = 1 s, drawn for 4000 trials, when its rate at t = 5 s
// is taken by a central difference (h = 1e-5 s: truncation (omega h)^2 / 6 < 2e-9 at the 10 rad/s
// edge), then the rate's variance across trials lies within 5 standard errors (from the sample's
// own fourth moment) of 1 / (tau_slow tau_fast), the pair's stationary rate variance per unit
// velocity variance; and the velocity's variance is 1 within its 5-standard-error band.
TEST(VehicleMotion, GivenTheTruthsSmoothSlip_WhenItsRateIsSampledAcrossTrials_ThenTheSecondOrderModelHasItsVariance) {
  const double tau = 1.0, h = 1e-5, t = 5.0;
  const Eigen::Vector2d lags = sim::slipPairLags(tau);
  const double B = sim::SmoothNoise::kBandwidth, at = std::atan(B);
  EXPECT_NEAR(lags(0) + lags(1), tau * 0.5 * std::numbers::pi / at, 1e-12);
  EXPECT_NEAR(lags(0) * lags(1), tau * tau * at / (B - at), 1e-12);
  EXPECT_GT(lags(0), 1.05 * lags(1));
  const int trials = 4000;
  std::vector<double> x(trials), r(trials);
  for (int k = 0; k < trials; ++k) {
    const sim::SmoothNoise n(tau, 11, static_cast<std::uint32_t>(k), sim::NoiseSource::VehicleSlip);
    x[k] = n.at(t);
    r[k] = (n.at(t + h) - n.at(t - h)) / (2.0 * h);
  }
  const auto check = [&](const std::vector<double>& v, double expected, const char* what) {
    double m2 = 0.0, m4 = 0.0;
    for (double e : v) {
      m2 += e * e;
      m4 += e * e * e * e;
    }
    m2 /= trials;
    m4 /= trials;
    const double se = std::sqrt((m4 - m2 * m2) / trials);  // of the mean of e^2 (zero-mean signal)
    EXPECT_NEAR(m2, expected, 5.0 * se) << what << ": " << m2 << " against " << expected << " (s.e. " << se << ")";
  };
  check(x, 1.0, "velocity variance");
  check(r, 1.0 / (lags(0) * lags(1)), "rate variance");
}

}  // namespace
