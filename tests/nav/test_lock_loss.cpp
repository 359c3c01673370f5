// Never losing lock for good: the reset after a run of rejected fixes (observed states to the fix,
// the rest inflated) and the floor on the receiver's sigmas, on a moving vehicle.
//
// The truth: tests/nav/constant_velocity_drive.hpp. The fixes are the truth plus white noise of the
// sigma they report.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "nav/nav.hpp"
#include "tests/nav/constant_velocity_drive.hpp"

namespace {
using testdrive::constantVelocityDrive;
using testdrive::Drive;
using testdrive::fixOf;
using testdrive::kDeg;
using testdrive::kImuDt;
using testdrive::mpuConfig;

struct Outcome {
  std::vector<nav::Status> status;  // per fix, second 1, 2, ...
  int first_accepted_s = -1;
  int resets = 0;
  int rejected_after_first_accept = 0;
  double final_pos_err_m = 0.0, final_vel_err_mps = 0.0;
};

// Runs the filter over the drive with a fix each second (white noise of the reported sigma; with
// velocity, 0.1 m/s), started at s0 with P0 from cfg.p0. time_res_s > 0: each fix is valid at a time
// uniformly within +-time_res_s / 2 of the IMU epoch it is applied at, as a fix is to a filter whose
// caller does not split the IMU interval at it (filter_config.hpp, the sigma floor).
Outcome run(const Drive& d, const nav::FilterConfig& cfg, const nav::NavState& s0, bool with_velocity,
            const Eigen::Vector3d& pos_std, unsigned seed, double time_res_s = 0.0) {
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  Outcome o;
  const int per_s = static_cast<int>(std::lround(1.0 / kImuDt));
  for (std::size_t k = 1; k < d.imu.size(); ++k) {
    EXPECT_EQ(ekf.predict(d.imu[k]), nav::Status::kOk);
    if (k % per_s != 0) continue;
    Eigen::Vector3d err(pos_std.x() * nd(gen), pos_std.y() * nd(gen), pos_std.z() * nd(gen));
    // Constant velocity: the truth at t + delta is the truth at t moved by v delta.
    if (time_res_s > 0.0) err += d.truth[k].v_l * (time_res_s * (std::uniform_real_distribution<double>(-0.5, 0.5)(gen)));
    nav::GpsFix fix = fixOf(d.truth[k], err, pos_std, with_velocity);
    if (with_velocity) fix.v_l += Eigen::Vector3d(0.1 * nd(gen), 0.1 * nd(gen), 0.1 * nd(gen));
    const nav::GpsUpdateReport rep = ekf.updateGps(fix);
    o.status.push_back(rep.status);
    const int sec = static_cast<int>(k / per_s);
    if (rep.status == nav::Status::kResetToFix) ++o.resets;
    if (rep.accepted && o.first_accepted_s < 0) o.first_accepted_s = sec;
    if (!rep.accepted && o.first_accepted_s >= 0) ++o.rejected_after_first_accept;
  }
  const nav::NavState& e = ekf.state();
  const nav::NavState& t = d.truth.back();
  o.final_pos_err_m = nav::earth::enuOffset(t.lat, t.lon, t.h, e.lat, e.lon, e.h).norm();
  o.final_vel_err_mps = (e.v_l - t.v_l).norm();
  return o;
}

// An over-confident start 300 m south and 10 m/s east of the truth (1 m and 0.1 m/s sigmas), so
// that the gate rejects every fix until the reset.
nav::NavState offStart(const Drive& d) {
  nav::NavState s0 = d.truth.front();
  s0.lat -= 300.0 / (nav::earth::radii(s0.lat).M + s0.h);
  s0.v_l.x() += 10.0;
  return s0;
}

nav::FilterConfig overConfident() {
  nav::FilterConfig cfg = mpuConfig();
  cfg.p0.pos_enu.setConstant(1.0);
  cfg.p0.vel_enu.setConstant(0.1);
  return cfg;
}

// The largest number of rejections the gate's own false-alarm rate explains: with P(reject) =
// 1e-4 per fix (the 0.9999 quantile) over fewer than 200 fixes, P(3 or more) < 1.4e-6.
constexpr int kGateFalseAlarms = 2;

}  // namespace

// Given a filter 300 m and 10 m/s off the truth that believes itself (so that it rejects every
// fix), fed position-only fixes (2.5 m) of a vehicle moving at 14.4 m/s, when the run of rejected
// fixes reaches gps_reset_after (10 s), then it resets position to the fix and velocity to the
// change between the last two rejected fixes, accepts fixes again within 15 s, and from then on
// rejects no more than the gate's own false-alarm rate explains, ending near the truth.
// (Before: velocity and its 0.1 m/s sigma stayed, and every later fix was rejected.)
TEST(LockLoss, PositionOnlyFixesRecoverFrom300mAnd10mps) {
  const nav::FilterConfig cfg = overConfident();
  const Drive d = constantVelocityDrive(120.0, Eigen::Vector3d(8.0, 12.0, 0.0), cfg, 1);
  const Outcome o = run(d, cfg, offStart(d), false, Eigen::Vector3d(2.5, 2.5, 4.0), 2);
  ASSERT_GE(o.first_accepted_s, 0) << "never accepted a fix";
  EXPECT_LE(o.first_accepted_s, 15);
  EXPECT_GE(o.resets, 1);
  EXPECT_LE(o.rejected_after_first_accept, kGateFalseAlarms);
  // 2.5 m fixes and a converged filter: position within a few sigma, velocity within a few 0.1 m/s.
  EXPECT_LT(o.final_pos_err_m, 10.0);
  EXPECT_LT(o.final_vel_err_mps, 0.5);
}

// The same with position and velocity fixes: the reset takes both from the fix.
TEST(LockLoss, PositionAndVelocityFixesRecoverFrom300mAnd10mps) {
  const nav::FilterConfig cfg = overConfident();
  const Drive d = constantVelocityDrive(120.0, Eigen::Vector3d(8.0, 12.0, 0.0), cfg, 3);
  const Outcome o = run(d, cfg, offStart(d), true, Eigen::Vector3d(2.5, 2.5, 4.0), 4);
  ASSERT_GE(o.first_accepted_s, 0) << "never accepted a fix";
  EXPECT_LE(o.first_accepted_s, 15);
  EXPECT_GE(o.resets, 1);
  EXPECT_LE(o.rejected_after_first_accept, kGateFalseAlarms);
  EXPECT_LT(o.final_pos_err_m, 10.0);
  EXPECT_LT(o.final_vel_err_mps, 0.5);
}

// Given a filter at the truth (honest P0) fed position-only fixes whose receiver reports 2 cm
// (RTK) and whose error is 2 cm, valid within +-10 ms of the IMU epoch they are applied at (the
// filter's own time resolution at 50 Hz: 8.3 cm RMS along track at 14.4 m/s, the effect the
// default floor of filter_config.hpp is derived from), when it runs two minutes, then with the
// default floors it accepts every fix after the first ten seconds but the gate's false alarms,
// and without them (floors 0) the gate rejects more than its false alarms explain and the filter
// loses lock for a whole reset timeout.
TEST(LockLoss, TwoCentimetreSigmasStayLockedWithTheFloorAndLoseLockWithout) {
  const nav::FilterConfig with_floor = mpuConfig();
  ASSERT_GT(with_floor.gps_min_pos_sigma, 0.02);
  nav::FilterConfig no_floor = with_floor;
  no_floor.gps_min_pos_sigma = 0.0;
  no_floor.gps_min_vel_sigma = 0.0;
  const Drive d = constantVelocityDrive(120.0, Eigen::Vector3d(8.0, 12.0, 0.0), with_floor, 5);
  const Eigen::Vector3d rtk(0.02, 0.02, 0.02);
  const Outcome a = run(d, with_floor, d.truth.front(), false, rtk, 6, kImuDt);
  const Outcome b = run(d, no_floor, d.truth.front(), false, rtk, 6, kImuDt);
  const auto rejectedAfter10s = [](const Outcome& o) {
    int n = 0;
    for (std::size_t i = 10; i < o.status.size(); ++i) n += o.status[i] != nav::Status::kOk;
    return n;
  };
  const int ra = rejectedAfter10s(a), rb = rejectedAfter10s(b);
  std::printf("fixes after the first 10 s rejected: %d of %zu with the floor, %d without (%d resets)\n", ra,
              a.status.size() - 10, rb, b.resets);
  EXPECT_LE(ra, kGateFalseAlarms);
  EXPECT_EQ(a.resets, 0);
  // Without: more rejections than the gate's false alarms explain, and at least one run of 10 s
  // with every fix rejected (a reset).
  EXPECT_GT(rb, kGateFalseAlarms);
  EXPECT_GE(b.resets, 1);
}
