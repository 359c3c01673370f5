// Never losing lock for good: the reset after a run of rejected fixes (observed states to the fix,
// the rest inflated) and the floor on the receiver's sigmas, on a moving vehicle.
//
// The truth is built here: a level vehicle on a rhumb line at a constant east-north velocity at the
// paper's latitude, its position integrated with RK4 at the IMU rate, and the increments of an IMU
// fixed to it from exact rates (omega_ib_b = R_bl omega_il_l, f_ib_b = R_bl ((2 omega_ie + omega_el)
// x v - g): no body rotation with respect to l, no acceleration), plus the white noise the filter
// is told of (fixed seeds). The fixes are the truth plus white noise of the sigma they report.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "nav/nav.hpp"

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kImuDt = 0.02;  // 50 Hz

nav::FilterConfig mpuConfig() {
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(0.005 * kDeg);       // 0.005 deg/s/sqrt(Hz), MPU-6050 datasheet
  cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);  // 400 ug/sqrt(Hz)
  cfg.imu.gyro_drift.sigma.setConstant(10.0 * kDeg / 3600.0);
  cfg.imu.gyro_drift.tau.setConstant(300.0);
  cfg.imu.accel_bias.sigma.setConstant(5e-3 * 9.80665);
  cfg.imu.accel_bias.tau.setConstant(1000.0);
  cfg.covariance_decimation = 10;
  return cfg;
}

// The truth at every IMU epoch k * kImuDt, k = 0..n, and the noisy increments ending there.
struct Drive {
  std::vector<nav::NavState> truth;
  std::vector<nav::ImuIncrement> imu;  // imu[k] ends at truth[k] (imu[0] unused)
};

Drive constantVelocityDrive(double seconds, const Eigen::Vector3d& v_l, const nav::FilterConfig& cfg, unsigned seed) {
  nav::NavState s;
  s.lat = 30.093283 * kDeg;
  s.lon = 31.376692 * kDeg;
  s.h = 101.4;
  s.v_l = v_l;
  s.q_lb = nav::quatLbFromEuler({0.0, 0.0, std::atan2(v_l.x(), v_l.y())});
  const auto rDot = [&](double lat, double h) {
    const nav::earth::Radii r = nav::earth::radii(lat);
    return Eigen::Vector3d(v_l.y() / (r.M + h), v_l.x() / ((r.N + h) * std::cos(lat)), v_l.z());
  };
  const auto rates = [&](const nav::NavState& x, Eigen::Vector3d& w_b, Eigen::Vector3d& f_b) {
    const nav::earth::Radii r = nav::earth::radii(x.lat);
    const Eigen::Vector3d w_ie = nav::earth::omegaIeL(x.lat), w_el = nav::earth::omegaElL(x.lat, x.h, r, x.v_l);
    const Eigen::Matrix3d R_bl = x.q_lb.toRotationMatrix().transpose();
    w_b = R_bl * (w_ie + w_el);
    f_b = R_bl * ((2.0 * w_ie + w_el).cross(x.v_l) + Eigen::Vector3d(0, 0, nav::earth::normalGravity(x.lat, x.h).g));
  };
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  Drive d;
  const int n = static_cast<int>(std::lround(seconds / kImuDt));
  d.truth.push_back(s);
  d.imu.push_back({});
  for (int k = 1; k <= n; ++k) {
    // RK4 in (lat, lon, h); the attitude stays level along the velocity.
    const Eigen::Vector3d r0(s.lat, s.lon, s.h);
    const Eigen::Vector3d k1 = rDot(r0(0), r0(2));
    const Eigen::Vector3d k2 = rDot(r0(0) + 0.5 * kImuDt * k1(0), r0(2) + 0.5 * kImuDt * k1(2));
    const Eigen::Vector3d k3 = rDot(r0(0) + 0.5 * kImuDt * k2(0), r0(2) + 0.5 * kImuDt * k2(2));
    const Eigen::Vector3d k4 = rDot(r0(0) + kImuDt * k3(0), r0(2) + kImuDt * k3(2));
    nav::NavState mid = s;
    mid.lat = r0(0) + 0.5 * kImuDt * k2(0);
    mid.h = r0(2) + 0.5 * kImuDt * k2(2);
    const Eigen::Vector3d r1 = r0 + kImuDt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    s.t = k * kImuDt;
    s.lat = r1(0);
    s.lon = r1(1);
    s.h = r1(2);
    // The mean rate over the interval is the mid-interval rate to O(dt^2) of a rate that changes by
    // ~1e-10 rad/s per second here.
    Eigen::Vector3d w_b, f_b;
    rates(mid, w_b, f_b);
    nav::ImuIncrement inc = nav::incrementFromRates(s.t, kImuDt, w_b, f_b);
    for (int i = 0; i < 3; ++i) {
      inc.dtheta_b(i) += cfg.imu.gyro_arw(i) * std::sqrt(kImuDt) * nd(gen);
      inc.dvel_b(i) += cfg.imu.accel_vrw(i) * std::sqrt(kImuDt) * nd(gen);
    }
    d.truth.push_back(s);
    d.imu.push_back(inc);
  }
  return d;
}

// A fix of the antenna (no lever arm) at truth x displaced by the given east/north/up error [m].
nav::GpsFix fixOf(const nav::NavState& x, const Eigen::Vector3d& err_enu, const Eigen::Vector3d& pos_std,
                  bool with_velocity) {
  const nav::earth::Radii r = nav::earth::radii(x.lat);
  nav::GpsFix f;
  f.t = x.t;
  f.lat = x.lat + err_enu.y() / (r.M + x.h);
  f.lon = x.lon + err_enu.x() / ((r.N + x.h) * std::cos(x.lat));
  f.h = x.h + err_enu.z();
  f.v_l = x.v_l;
  f.pos_std_enu = pos_std;
  f.vel_std_enu = Eigen::Vector3d(0.1, 0.1, 0.1);
  f.has_velocity = with_velocity;
  return f;
}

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
