// The second-order specific-force term (FilterConfig::second_order_tilt), against its closed form.
// A level vehicle at rest with exact IMU rates; each trial starts the filter with a tilt error
// drawn from the filter's own P0 (sigma per axis s). Without fixes, the vertical velocity error
// after T seconds is -g (eps_E^2 + eps_N^2) / 2 T to second order, whose mean over the draws is
// -g s^2 T and whose standard deviation is g s^2 T (the half sum of two squared normals has
// variance s^4). When levelling has balanced the tilt with an accelerometer bias (the truth's
// bias db_l = (-g eps_N, g eps_E), P0 with that correlation) the term eps x db_l adds g |eps|^2:
// the drift is +g s^2 T. With the term on, the mean is zero in both. Each is judged against the
// standard error of the trials' mean, 3 of them (a 99.7 % normal bound).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "nav/nav.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLat = 30.0 * kDeg, kH = 100.0;
constexpr double kSigmaTilt = 2.0 * kDeg;  // [rad] per axis
constexpr double kT = 10.0;                // [s]
constexpr double kDt = 0.02;               // [s]
constexpr int kTrials = 400;

struct VerticalDrift {
  double mean, standard_error;
};

VerticalDrift driftOverTrials(bool second_order, bool balanced = false) {
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(1e-6);
  cfg.imu.accel_vrw.setConstant(1e-5);
  cfg.imu.gyro_drift.sigma.setConstant(1e-7);
  cfg.imu.accel_bias.sigma.setConstant(1e-5);
  cfg.p0.att_enu = Eigen::Vector3d(kSigmaTilt, kSigmaTilt, 1.0 * kDeg);
  cfg.second_order_tilt = second_order;
  const Eigen::Quaterniond q_true = nav::quatLbFromEuler({0.0, 0.0, 0.0});
  const Eigen::Vector3d w_b = q_true.conjugate() * nav::earth::omegaIeL(kLat);
  const Eigen::Vector3d f_b(0.0, 0.0, nav::earth::normalGravity(kLat, kH).g);
  std::mt19937_64 rng(20261222);
  std::normal_distribution<double> tilt(0.0, kSigmaTilt);
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < kTrials; ++k) {
    nav::NavState s;
    s.lat = kLat;
    s.lon = 0.5;
    s.h = kH;
    // R_lb_est = exp([eps x]) R_lb_true (nav/attitude.hpp)
    const Eigen::Vector3d eps(tilt(rng), tilt(rng), 0.0);
    s.q_lb = (nav::quatFromRotationVector(eps) * q_true).normalized();
    const double g = f_b.z();
    // Balanced: the accelerometer's bias (level, body axes = E, N, U) is what levelling at the
    // tilted attitude took for gravity; the filter's estimate is zero, its P0 correlated so.
    const Eigen::Vector3d bias_b = balanced ? Eigen::Vector3d(-g * eps(1), g * eps(0), 0.0) : Eigen::Vector3d::Zero();
    nav::Ekf15::Matrix P0 = nav::initialCovariance<nav::state::kFull>(cfg, s);
    if (balanced) {
      const int a = nav::state::kAtt.index, b = nav::state::kAccelBias.index;
      const double v = kSigmaTilt * kSigmaTilt;
      P0(b, b) = g * g * v;        // db_E = -g eps_N
      P0(b + 1, b + 1) = g * g * v;  // db_N = g eps_E
      P0(a + 1, b) = P0(b, a + 1) = -g * v;
      P0(a, b + 1) = P0(b + 1, a) = g * v;
      P0(a, a) += 1e-12;  // strictly positive definite
      P0(a + 1, a + 1) += 1e-12;
      P0(b, b) += 1e-10;
      P0(b + 1, b + 1) += 1e-10;
    }
    nav::Ekf15 ekf;
    EXPECT_EQ(ekf.initialise(cfg, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0), nav::Status::kOk);
    const auto n = static_cast<int>(std::lround(kT / kDt));
    for (int i = 1; i <= n; ++i) ekf.predict(nav::incrementFromRates(i * kDt, kDt, w_b, f_b + bias_b));
    const double dv_u = ekf.state().v_l(2);  // the truth is at rest
    sum += dv_u;
    sum2 += dv_u * dv_u;
  }
  const double mean = sum / kTrials;
  const double sd = std::sqrt((sum2 - kTrials * mean * mean) / (kTrials - 1));
  return {mean, sd / std::sqrt(static_cast<double>(kTrials))};
}

TEST(SecondOrderTilt, GivenTiltErrorsDrawnFromP0_WhenTheFirstOrderFilterCoastsAtRest_ThenItsVerticalVelocityDriftsByMinusGSigmaSquaredT) {
  // Given 400 starts with a 2 deg tilt sigma per axis, at rest for 10 s, without the term
  const VerticalDrift d = driftOverTrials(false);
  // Then the mean vertical velocity error is the closed form's -g s^2 T (0.120 m/s), within 3 s.e.
  const double expected = -nav::earth::normalGravity(kLat, kH).g * kSigmaTilt * kSigmaTilt * kT;
  EXPECT_NEAR(d.mean, expected, 3.0 * d.standard_error) << "s.e. " << d.standard_error;
  EXPECT_GT(std::abs(d.mean), 10.0 * d.standard_error);  // the effect the term removes is resolved
}

TEST(SecondOrderTilt, GivenTheSameStarts_WhenTheTermIsOn_ThenTheMeanVerticalDriftIsZero) {
  // Given the same starts with the second-order term
  const VerticalDrift d = driftOverTrials(true);
  // Then the mean vertical velocity error is zero within 3 standard errors
  EXPECT_NEAR(d.mean, 0.0, 3.0 * d.standard_error) << "s.e. " << d.standard_error;
}

TEST(SecondOrderTilt, GivenTiltsThatLevellingBalancedWithAnAccelerometerBias_WhenTheFirstOrderFilterCoasts_ThenItDriftsUpAndTheTermRemovesIt) {
  // Given the same tilts, each balanced by the truth's accelerometer bias, and P0 correlated so
  const double expected = nav::earth::normalGravity(kLat, kH).g * kSigmaTilt * kSigmaTilt * kT;
  // When the first-order filter coasts, then its vertical velocity drifts by +g s^2 T
  const VerticalDrift first = driftOverTrials(false, true);
  EXPECT_NEAR(first.mean, expected, 3.0 * first.standard_error) << "s.e. " << first.standard_error;
  // And with the term, whose cross-covariance part flips the sign, the mean drift is zero
  const VerticalDrift second = driftOverTrials(true, true);
  EXPECT_NEAR(second.mean, 0.0, 3.0 * second.standard_error) << "s.e. " << second.standard_error;
}

}  // namespace
