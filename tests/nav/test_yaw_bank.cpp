// The heading-hypothesis bank (nav/yaw_bank.hpp) and the filter's handover to it (Ekf::resetHeading),
// on an analytic drive: a level vehicle at rest, then accelerating straight ahead at 1.5 m/s^2
// along a known heading, with exact IMU rates (the Earth's rate and the reaction to gravity) and
// noise-free fixes. Heading is observable only once the vehicle accelerates.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nav/nav.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLat = 30.0 * kDeg, kLon = 31.0 * kDeg, kH = 100.0;
constexpr double kDt = 0.02;  // [s] IMU interval

// The drive: at rest until t_go, then a forward acceleration `accel` along `heading`.
struct StraightDrive {
  double heading, accel, t_go;
  double speed(double t) const { return t > t_go ? accel * (t - t_go) : 0.0; }
  double distance(double t) const { return t > t_go ? 0.5 * accel * (t - t_go) * (t - t_go) : 0.0; }
  Eigen::Quaterniond q_lb() const { return nav::quatLbFromEuler({0.0, 0.0, heading}); }
  nav::ImuIncrement imu(double t) const {
    const Eigen::Matrix3d R_bl = q_lb().toRotationMatrix().transpose();
    const Eigen::Vector3d w = R_bl * nav::earth::omegaIeL(kLat);
    const double a = t - kDt >= t_go ? accel : 0.0;
    const Eigen::Vector3d f(0.0, a, nav::earth::normalGravity(kLat, kH).g);  // right, forward, up
    return nav::incrementFromRates(t, kDt, w, f);
  }
  nav::GpsFix fix(double t) const {
    const nav::earth::Radii r = nav::earth::radii(kLat);
    const double d = distance(t);
    nav::GpsFix f;
    f.t = t;
    f.lat = kLat + d * std::cos(heading) / (r.M + kH);
    f.lon = kLon + d * std::sin(heading) / ((r.N + kH) * std::cos(kLat));
    f.h = kH;
    f.v_l = Eigen::Vector3d(std::sin(heading), std::cos(heading), 0.0) * speed(t);
    f.pos_std_enu = Eigen::Vector3d(1.0, 1.0, 2.0);
    f.vel_std_enu = Eigen::Vector3d::Constant(0.1);
    return f;
  }
};

nav::FilterConfig mpuConfig() {
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(0.005 * kDeg);       // rad/sqrt(s), the MPU-6050's order
  cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);  // m/s/sqrt(s)
  cfg.imu.gyro_drift.sigma.setConstant(0.05 * kDeg);
  cfg.imu.gyro_drift.tau.setConstant(3600.0);
  cfg.imu.accel_bias.sigma.setConstant(0.011);
  cfg.imu.accel_bias.tau.setConstant(3600.0);
  cfg.yaw_bank.models = 8;
  return cfg;
}

// A start at rest with heading `start_heading` and the given heading sigma.
nav::NavState startState(double start_heading) {
  nav::NavState s;
  s.t = 0.0;
  s.lat = kLat;
  s.lon = kLon;
  s.h = kH;
  s.v_l.setZero();
  s.q_lb = nav::quatLbFromEuler({0.0, 0.0, start_heading});
  return s;
}

// Runs the filter over the drive up to t_end with a fix every second.
void drive(nav::Ekf15& ekf, const StraightDrive& d, double t_end) {
  const auto n = static_cast<int>(std::lround(t_end / kDt));
  for (int k = 1; k <= n; ++k) {
    const double t = k * kDt;
    ASSERT_EQ(ekf.predict(d.imu(t)), nav::Status::kOk);
    if (k % 50 == 0) ekf.updateGps(d.fix(t));
  }
}

nav::Ekf15 startFilter(const nav::FilterConfig& cfg, double start_heading, double heading_sigma) {
  nav::FilterConfig c = cfg;
  c.p0.att_enu = Eigen::Vector3d(0.1 * kDeg, 0.1 * kDeg, heading_sigma);
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.initialise(c, startState(start_heading), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  return ekf;
}

double headingOf(const nav::Ekf15& ekf) {
  return nav::eulerFromRotationLb(ekf.state().q_lb.toRotationMatrix()).azimuth;
}

TEST(YawBank, GivenAVehicleAtRest_WhenFixesArrive_ThenTheBankDoesNotResolve) {
  // Given a filter whose heading is unknown (104 deg sigma) and a vehicle that never moves
  const StraightDrive d{200.0 * kDeg, 1.5, 1e9};
  nav::Ekf15 ekf = startFilter(mpuConfig(), 20.0 * kDeg, 104.0 * kDeg);
  // When a minute of fixes arrives
  drive(ekf, d, 60.0);
  // Then the bank is still running: at rest every hypothesis explains the fixes equally
  EXPECT_EQ(ekf.yawBank().state(), nav::YawBank::State::kRunning);
  EXPECT_EQ(ekf.yawBank().fixes(), 60);
  for (int k = 0; k < ekf.yawBank().models(); ++k) EXPECT_NEAR(ekf.yawBank().weight(k), 1.0 / 8.0, 1e-6);
  EXPECT_FALSE(ekf.yawBankReset());
}

TEST(YawBank, GivenAFilter180DegreesOff_WhenTheVehicleAccelerates_ThenTheBankResolvesAndTheFilterTakesItsHeading) {
  // Given a filter started 180 deg off with the unknown heading's sigma (104 deg), and the bank
  const StraightDrive d{200.0 * kDeg, 1.5, 10.0};
  nav::Ekf15 ekf = startFilter(mpuConfig(), 20.0 * kDeg, 104.0 * kDeg);
  // When the vehicle accelerates for 10 s
  drive(ekf, d, 20.0);
  // Then the bank has resolved within a few fixes of the start of the acceleration, near the truth
  const nav::YawBank& bank = ekf.yawBank();
  ASSERT_EQ(bank.state(), nav::YawBank::State::kResolved);
  EXPECT_LT(bank.resolvedTime(), 16.0);
  EXPECT_LT(std::abs(nav::wrapPi(bank.heading() - d.heading)), 3.0 * std::sqrt(bank.headingVariance()));
  // And the filter took its heading (it disagreed by about 180 deg) and has converged from there
  EXPECT_TRUE(ekf.yawBankReset());
  EXPECT_GT(std::abs(ekf.yawBankDisagreement()), 150.0 * kDeg);
  const double err = nav::wrapPi(headingOf(ekf) - d.heading);
  const double sigma = std::sqrt(ekf.standardCovariance()(nav::state::kAtt.index + 2, nav::state::kAtt.index + 2));
  EXPECT_LT(std::abs(err), 1.0 * kDeg);
  EXPECT_LT(std::abs(err), 3.0 * sigma);
  EXPECT_LE(sigma, 10.0 * kDeg);
}

TEST(YawBank, GivenTheInvariantFilter180DegreesOff_WhenTheVehicleAccelerates_ThenItTakesTheBanksHeadingToo) {
  // Given the invariant filter (its P in its own coordinates: the reset goes through the standard ones)
  nav::FilterConfig cfg = mpuConfig();
  cfg.model = nav::ErrorModel::kInvariant;
  const StraightDrive d{200.0 * kDeg, 1.5, 10.0};
  nav::Ekf15 ekf = startFilter(cfg, 20.0 * kDeg, 104.0 * kDeg);
  // When the vehicle accelerates
  drive(ekf, d, 20.0);
  // Then the same handover
  EXPECT_TRUE(ekf.yawBankReset());
  EXPECT_LT(std::abs(nav::wrapPi(headingOf(ekf) - d.heading)), 1.0 * kDeg);
}

TEST(YawBank, GivenAFilterThatKnowsItsHeading_WhenTheBankResolvesInAgreement_ThenNothingIsReset) {
  // Given a filter started on the true heading with a 1 deg sigma
  const StraightDrive d{200.0 * kDeg, 1.5, 10.0};
  nav::Ekf15 ekf = startFilter(mpuConfig(), 200.0 * kDeg, 1.0 * kDeg);
  // When the bank resolves
  drive(ekf, d, 20.0);
  ASSERT_EQ(ekf.yawBank().state(), nav::YawBank::State::kResolved);
  // Then the filter, which knows more and agrees, keeps its heading
  EXPECT_FALSE(ekf.yawBankReset());
  EXPECT_LT(std::abs(ekf.yawBankDisagreement()), 3.0 * kDeg);
}

TEST(YawBank, GivenABankThatNeverResolves_WhenItsMaximumDurationPasses_ThenItGivesUp) {
  // Given a bank with a 30 s limit and a vehicle at rest
  nav::FilterConfig cfg = mpuConfig();
  cfg.yaw_bank.max_duration = 30.0;
  const StraightDrive d{200.0 * kDeg, 1.5, 1e9};
  nav::Ekf15 ekf = startFilter(cfg, 20.0 * kDeg, 104.0 * kDeg);
  // When 40 s pass
  drive(ekf, d, 40.0);
  // Then it has timed out at its limit, and nothing was reset
  EXPECT_EQ(ekf.yawBank().state(), nav::YawBank::State::kTimedOut);
  EXPECT_NEAR(ekf.yawBank().resolvedTime(), 30.0, 2.0 * kDt);
  EXPECT_FALSE(ekf.yawBankReset());
}

}  // namespace
