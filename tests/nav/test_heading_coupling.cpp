// The observability-constrained heading's threshold (FilterConfig::heading_coupling_min_accel,
// the ekf*_oc estimators): the heading column of -[f_l x] is used only where the horizontal
// specific force exceeds three sigma of what the interval's own errors put into R_lb f_b, the
// configured accelerometer-bias part, the white noise over the interval and g sigma_tilt.
//
// The tilt part is the one an outage exposes: on highway_1h the tilt sigma grows to about 1 deg in
// a 60 s outage on a straight, g sigma_tilt = 0.17 m/s^2 against the configured 0.047 m/s^2, and
// with the configured part alone the filter's tilted R_lb f_b switched the column on, built a
// heading / velocity correlation the truth does not have, and at GPS return took a heading 20 deg
// off with a sigma shrunk from 20 to 8 deg (README, "The invariant EKF and heading
// observability"). Here, a level filter sees a steady horizontal specific force f_E, so the
// heading column gives d P(v_N, psi) / dt = f_E P(psi, psi) when it is on. Without any fix the
// correlation after 1 s is that times 1 s when the column is on, and only the Earth-rate path
// (g omega_N t^2 / 2, 3e-4 of it) when it is off.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nav/nav.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLat = 30.0 * kDeg, kH = 100.0;
constexpr double kDt = 0.02;  // [s], 50 Hz
constexpr double kFEast = 0.3;  // [m/s^2]: above the configured 0.047, below 3 g sigma_tilt at 2 deg

// P(v_N, psi) / P(psi, psi) after 1 s of a steady f_E with the given tilt sigma per axis [rad].
double headingVelocityGain(double tilt_sigma, double min_accel) {
  nav::FilterConfig cfg;
  cfg.heading_coupling_min_accel = min_accel;
  cfg.p0.att_enu = Eigen::Vector3d(tilt_sigma, tilt_sigma, 10.0 * kDeg);
  nav::NavState s;
  s.lat = kLat;
  s.lon = 0.5;
  s.h = kH;
  s.q_lb = nav::quatLbFromEuler({0.0, 0.0, 0.0});  // level, heading north: body right = east
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.initialise(cfg, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  const Eigen::Vector3d w_b = s.q_lb.conjugate() * nav::earth::omegaIeL(kLat);
  const Eigen::Vector3d f_b(kFEast, 0.0, nav::earth::normalGravity(kLat, kH).g);
  for (int k = 1; k <= 50; ++k) ekf.predict({k * kDt, kDt, w_b * kDt, f_b * kDt});
  const auto P = ekf.currentCovariance();
  const int v_n = nav::state::kVel.index + 1, psi = nav::state::kAtt.index + 2;
  return P(v_n, psi) / P(psi, psi);
}

}  // namespace

TEST(HeadingCoupling, GivenASteadyHorizontalForceWhenTheTiltIsKnownThenTheHeadingColumnIsUsed) {
  // Given a tilt sigma of 0.01 deg (3 g sigma = 5e-3 m/s^2), when f_E = 0.3 m/s^2 is applied for
  // 1 s, then the correlation is the unconstrained filter's, f_E x 1 s to 2 %.
  const double unconstrained = headingVelocityGain(0.01 * kDeg, 0.0);
  EXPECT_NEAR(std::abs(unconstrained), kFEast * 1.0, 0.02 * kFEast);
  EXPECT_NEAR(headingVelocityGain(0.01 * kDeg, 0.047), unconstrained, 1e-9);
}

TEST(HeadingCoupling, GivenATiltSigmaWhoseForceErrorExceedsTheForceWhenPropagatedThenNoHeadingCorrelationBuilds) {
  // Given a tilt sigma of 2 deg (3 g sigma = 1.03 m/s^2 > 0.3 m/s^2; the configured 0.047 alone
  // would switch the column on), when propagated, then P(v_N, psi) stays at the Earth-rate
  // path's size, below 1e-3 of the column's.
  EXPECT_LT(std::abs(headingVelocityGain(2.0 * kDeg, 0.047)), 1e-3 * kFEast);
  // And without the constraint the same tilt changes nothing: the column is on.
  EXPECT_NEAR(std::abs(headingVelocityGain(2.0 * kDeg, 0.0)), kFEast, 0.02 * kFEast);
}
