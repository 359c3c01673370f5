// Flight-code rules: the predict and update steps of the nav sources, built with -fno-exceptions,
// run with Eigen's heap allocation forbidden (EIGEN_RUNTIME_NO_MALLOC). A forbidden allocation
// aborts through eigen_assert; the death test shows that the check is live.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nav/nav.hpp"
#include "tests/nav/mpu_filter.hpp"

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

template <class Filter>
void runStepsWithHeapForbidden(nav::ErrorModel model = nav::ErrorModel::kFull, int yaw_bank_models = 0) {
  nav::NavState s;
  s.lat = 30.09 * kDeg;
  s.lon = 31.37 * kDeg;
  s.h = 100.0;
  s.v_l = {3.0, 10.0, 0.0};
  s.q_lb = nav::quatLbFromEuler({0.0, 0.0, 17.0 * kDeg});
  nav::FilterConfig cfg;
  cfg.model = model;
  cfg.imu.gyro_arw.setConstant(1e-4);
  cfg.imu.accel_vrw.setConstant(4e-3);
  cfg.imu.gyro_drift.sigma.setConstant(5e-5);
  cfg.imu.accel_bias.sigma.setConstant(0.05);
  cfg.lever_arm_b = {0.1, 0.5, 1.0};
  cfg.yaw_bank.models = yaw_bank_models;
  Filter ekf;
  ASSERT_EQ(ekf.initialise(cfg, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  nav::GpsFix fix;
  fix.lat = s.lat;
  fix.lon = s.lon;
  fix.h = s.h;
  fix.v_l = s.v_l;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 1; k <= 200; ++k) {
    nav::ImuIncrement imu{k * 0.02, 0.02, Eigen::Vector3d(1e-4, 2e-4, 1e-3), Eigen::Vector3d(0.0, 0.01, 0.196)};
    ASSERT_EQ(ekf.predict(imu), nav::Status::kOk);
  }
  const nav::GpsUpdateReport rep = ekf.updateGps(testnav::validNow(fix, ekf));
  fix.has_velocity = false;
  const nav::GpsUpdateReport rep3 = ekf.updateGps(testnav::validNow(fix, ekf));
  if (yaw_bank_models > 0) ekf.resetHeading(1.0, 0.01);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_NE(rep.status, nav::Status::kNotInitialised);
  EXPECT_EQ(rep3.dim, 3);
  if (yaw_bank_models > 0) {
    EXPECT_GT(ekf.yawBank().fixes(), 0);
  }
}
// The covariance guard's repairs (restore, ceiling, eigenvalue floor) inside predict and update,
// with the heap forbidden: every kind of fault put into P, then steps.
template <class Filter>
void runRepairsWithHeapForbidden(nav::ErrorModel model = nav::ErrorModel::kFull) {
  nav::NavState s;
  s.lat = 30.09 * kDeg;
  s.lon = 31.37 * kDeg;
  s.h = 100.0;
  nav::FilterConfig cfg;
  cfg.model = model;
  cfg.imu.gyro_arw.setConstant(1e-4);
  cfg.imu.accel_vrw.setConstant(4e-3);
  cfg.imu.gyro_drift.sigma.setConstant(5e-5);
  cfg.imu.accel_bias.sigma.setConstant(0.05);
  Filter ekf;
  ASSERT_EQ(ekf.initialise(cfg, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  nav::GpsFix fix;
  fix.lat = s.lat;
  fix.lon = s.lon;
  fix.h = s.h;
  const nav::ImuIncrement imu{0.02, 0.02, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 0.196)};
  const typename Filter::Matrix P0 = ekf.covariance();
  for (int fault = 0; fault < 4; ++fault) {
    typename Filter::Matrix P = P0;
    if (fault == 0) P(3, 4) = P(4, 3) = std::nan("");
    if (fault == 1) P(4, 4) = -1.0;
    if (fault == 2) P(2, 2) = 1e40;
    if (fault == 3) P(6, 7) = P(7, 6) = 2.0 * std::sqrt(P(6, 6) * P(7, 7));
    ekf.setCovarianceUnchecked(P);
    Eigen::internal::set_is_malloc_allowed(false);
    for (int k = 0; k < cfg.covariance_full_check_interval; ++k) ASSERT_EQ(ekf.predict(imu), nav::Status::kOk);
    ekf.setCovarianceUnchecked(P);
    const nav::GpsUpdateReport rep = ekf.updateGps(testnav::validNow(fix, ekf));
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_NE(rep.status, nav::Status::kNotInitialised);
  }
  EXPECT_GE(ekf.covarianceHealth().repairs(), 4u);
  EXPECT_TRUE(ekf.covariance().allFinite());
}

// The reset after a run of rejected fixes (position-only, so the velocity comes from the change
// between the last two rejected fixes), with the heap forbidden.
template <class Filter>
void runResetWithHeapForbidden(nav::ErrorModel model = nav::ErrorModel::kFull) {
  nav::NavState s;
  s.lat = 30.09 * kDeg;
  s.lon = 31.37 * kDeg;
  s.h = 100.0;
  nav::FilterConfig cfg;
  cfg.model = model;
  cfg.imu.gyro_arw.setConstant(1e-4);
  cfg.imu.accel_vrw.setConstant(4e-3);
  cfg.imu.gyro_drift.sigma.setConstant(5e-5);
  cfg.imu.accel_bias.sigma.setConstant(0.05);
  cfg.p0.pos_enu.setConstant(1.0);
  Filter ekf;
  ASSERT_EQ(ekf.initialise(cfg, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  nav::GpsFix fix;
  fix.lat = s.lat + 300.0 / 6.4e6;
  fix.lon = s.lon;
  fix.h = s.h;
  fix.has_velocity = false;
  int resets = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int sec = 1; sec <= 12; ++sec) {
    for (int k = 1; k <= 50; ++k) {
      const nav::ImuIncrement imu{sec - 1 + k * 0.02, 0.02, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 0.196)};
      ASSERT_EQ(ekf.predict(imu), nav::Status::kOk);
    }
    resets += ekf.updateGps(testnav::validNow(fix, ekf)).status == nav::Status::kResetToFix;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(resets, 1);
}

}  // namespace

TEST(FlightRules, ResetToFixDoesNotAllocate) {
  runResetWithHeapForbidden<nav::Ekf15>();
  runResetWithHeapForbidden<nav::Ekf9>();
  runResetWithHeapForbidden<nav::Ekf15>(nav::ErrorModel::kInvariant);
}

TEST(FlightRules, CovarianceRepairsDoNotAllocate) {
  runRepairsWithHeapForbidden<nav::Ekf15>();
  runRepairsWithHeapForbidden<nav::Ekf9>();
  runRepairsWithHeapForbidden<nav::Ekf15>(nav::ErrorModel::kInvariant);
}

TEST(FlightRules, Ekf15PredictAndUpdateDoNotAllocate) { runStepsWithHeapForbidden<nav::Ekf15>(); }
TEST(FlightRules, Ekf9PredictAndUpdateDoNotAllocate) { runStepsWithHeapForbidden<nav::Ekf9>(); }
// The invariant filter's iterated update and group feedback, on the largest layout too.
TEST(FlightRules, InvariantPredictAndUpdateDoNotAllocate) {
  runStepsWithHeapForbidden<nav::Ekf15>(nav::ErrorModel::kInvariant);
  runStepsWithHeapForbidden<nav::Ekf33>(nav::ErrorModel::kInvariant);
}

// The yaw bank's prediction and update, and the heading reset, inside the filter's steps.
TEST(FlightRules, YawBankAndHeadingResetDoNotAllocate) {
  runStepsWithHeapForbidden<nav::Ekf15>(nav::ErrorModel::kFull, 8);
  runStepsWithHeapForbidden<nav::Ekf33>(nav::ErrorModel::kInvariant, 16);
}

TEST(FlightRules, TheHeapCheckIsLive) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(20, 20);
        m.setZero();
      },
      "heap allocation is forbidden");
}
