// Fixes at their time of validity (nav/state_history.hpp, nav::Ekf::updateGps):
//   - the ring interpolates between samples and refuses times outside it;
//   - a fix applied 200 ms after its time of validity gives the filter that applied it on time,
//     where applying it on arrival as if valid then leaves the latency's along-track error;
//   - fixes older than the history or after the filter time change nothing and say why;
//   - a correction fed back now reaches the history samples, each at its own time.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "nav/nav.hpp"
#include "tests/nav/constant_velocity_drive.hpp"

namespace {

using testdrive::kImuDt;

nav::HistorySample sampleAt(double t, double lat, double v_e) {
  nav::HistorySample s;
  s.state.t = t;
  s.state.lat = lat;
  s.state.v_l = {v_e, 0.0, 0.0};
  s.omega_ib_b = {t, 0.0, 0.0};  // tags which interval a lookup took its rate from
  return s;
}

// Given three samples 20 ms apart, when the ring is asked between them, at one of them and
// outside them, then it interpolates, returns the sample, or says too old / in the future.
TEST(StateHistory, GivenSamples_WhenAskedBetweenThem_ThenItInterpolatesAndRefusesOutside) {
  nav::StateHistory<4> h;
  h.push(sampleAt(0.00, 0.10, 1.0));
  h.push(sampleAt(0.02, 0.12, 2.0));
  h.push(sampleAt(0.04, 0.14, 3.0));
  nav::HistorySample out;
  ASSERT_EQ(h.at(0.03, 1e-6, out), nav::HistoryLookup::kOk);
  EXPECT_NEAR(out.state.lat, 0.13, 1e-15);
  EXPECT_NEAR(out.state.v_l.x(), 2.5, 1e-12);
  EXPECT_DOUBLE_EQ(out.omega_ib_b.x(), 0.04);  // the rate of the interval that contains t
  ASSERT_EQ(h.at(0.02, 1e-6, out), nav::HistoryLookup::kOk);
  EXPECT_DOUBLE_EQ(out.state.lat, 0.12);
  EXPECT_EQ(h.at(-0.01, 1e-6, out), nav::HistoryLookup::kTooOld);
  EXPECT_EQ(h.at(0.05, 1e-6, out), nav::HistoryLookup::kInFuture);
  // Two more samples wrap the ring of four: the first is gone.
  h.push(sampleAt(0.06, 0.16, 4.0));
  h.push(sampleAt(0.08, 0.18, 5.0));
  EXPECT_EQ(h.size(), 4);
  EXPECT_EQ(h.at(0.01, 1e-6, out), nav::HistoryLookup::kTooOld);
  ASSERT_EQ(h.at(0.07, 1e-6, out), nav::HistoryLookup::kOk);
  EXPECT_NEAR(out.state.lat, 0.17, 1e-15);
}

struct LatencyRun {
  double end_error_h_m;   // horizontal error at the end [m]
  double end_sigma_n_m;   // north sigma at the end [m]
  nav::NavState end;
  int accepted = 0;
};

// The drive at 20 m/s north-east with a fix per second (2 m white position noise); each fix
// reaches the filter `delay` samples after its time of validity. stamp_on_arrival: the fix is
// handed over as if valid when it arrives (a filter without a history).
LatencyRun runWithDelay(const testdrive::Drive& d, int delay, bool stamp_on_arrival) {
  const nav::FilterConfig cfg = testdrive::mpuConfig();
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.initialise(cfg, d.truth.front(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  const std::size_t per_fix = 50;
  LatencyRun out;
  for (std::size_t k = 1; k < d.imu.size(); ++k) {
    ekf.predict(d.imu[k]);
    // The same fixes for every delay: valid at 1, 2, ... s, up to 10 samples before the end.
    const std::size_t valid_k = k - static_cast<std::size_t>(delay);
    if (k > static_cast<std::size_t>(delay) && valid_k % per_fix == 0 && valid_k + 10 < d.imu.size()) {
      const nav::NavState& valid = d.truth[valid_k];
      nav::GpsFix fix = testdrive::fixOf(valid, {2.0 * nd(gen), 2.0 * nd(gen), 2.0 * nd(gen)},
                                         Eigen::Vector3d::Constant(2.0), true);
      for (int i = 0; i < 3; ++i) fix.v_l(i) += 0.1 * nd(gen);
      if (stamp_on_arrival) fix.t = ekf.state().t;
      const nav::GpsUpdateReport rep = ekf.updateGps(fix);
      EXPECT_NEAR(rep.lag, stamp_on_arrival ? 0.0 : delay * kImuDt, 1e-9);
      out.accepted += rep.accepted;
    }
  }
  const nav::NavState& T = d.truth.back();
  const Eigen::Vector3d e = nav::earth::enuOffset(T.lat, T.lon, T.h, ekf.state().lat, ekf.state().lon, ekf.state().h);
  out.end_error_h_m = std::hypot(e.x(), e.y());
  out.end_sigma_n_m = std::sqrt(ekf.covariance()(0, 0)) * (nav::earth::radii(T.lat).M + T.h);
  out.end = ekf.state();
  return out;
}

// Given the same fixes, when one filter takes each at its epoch and another takes each 200 ms
// (10 samples) later with its time of validity, then the two end within 1 cm of each other with
// the same sigma (the neglected process noise over 0.2 s is below a millimetre: VRW 3.9 mm/s/rt-s
// x sqrt(0.2 s) x 0.2 s); a filter that takes the late fix as valid on arrival is 4 m (20 m/s x
// 0.2 s) behind.
TEST(FixTimeOfValidity, GivenFixes200msLate_WhenAppliedAtTheirTime_ThenTheFilterIsTheOnTimeOne) {
  const nav::FilterConfig cfg = testdrive::mpuConfig();
  const testdrive::Drive d = testdrive::constantVelocityDrive(120.0, {14.142, 14.142, 0.0}, cfg, 3);
  const LatencyRun on_time = runWithDelay(d, 0, false);
  const LatencyRun late = runWithDelay(d, 10, false);
  const LatencyRun uncompensated = runWithDelay(d, 10, true);
  EXPECT_EQ(on_time.accepted, 119);
  EXPECT_EQ(late.accepted, 119);
  const Eigen::Vector3d diff = nav::earth::enuOffset(on_time.end.lat, on_time.end.lon, on_time.end.h, late.end.lat,
                                                     late.end.lon, late.end.h);
  EXPECT_LT(diff.norm(), 0.01) << "on time " << on_time.end_error_h_m << " m, late " << late.end_error_h_m << " m";
  EXPECT_NEAR(late.end_sigma_n_m / on_time.end_sigma_n_m, 1.0, 0.01);
  EXPECT_GT(uncompensated.end_error_h_m, 3.0);
}

// Given a running filter, when a fix is older than its history or later than its time, then the
// update changes nothing and reports kFixTooOld / kFixInFuture.
TEST(FixTimeOfValidity, GivenAFixOutsideTheHistory_ThenNothingChangesAndTheStatusSaysWhy) {
  const nav::FilterConfig cfg = testdrive::mpuConfig();
  const testdrive::Drive d = testdrive::constantVelocityDrive(3.0, {10.0, 0.0, 0.0}, cfg, 5);
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(cfg, d.truth.front(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  for (std::size_t k = 1; k < d.imu.size(); ++k) ekf.predict(d.imu[k]);
  const nav::NavState before = ekf.state();
  const Eigen::Matrix<double, 15, 15> P_before = ekf.covariance();
  // 64 samples at 50 Hz reach back 1.26 s.
  nav::GpsFix old_fix = testdrive::fixOf(d.truth[d.truth.size() - 70], {5, 5, 5}, Eigen::Vector3d::Constant(2.0), true);
  EXPECT_EQ(ekf.updateGps(old_fix).status, nav::Status::kFixTooOld);
  nav::GpsFix future = testdrive::fixOf(d.truth.back(), {5, 5, 5}, Eigen::Vector3d::Constant(2.0), true);
  future.t += 0.01;
  EXPECT_EQ(ekf.updateGps(future).status, nav::Status::kFixInFuture);
  nav::GpsFix no_time = future;
  no_time.t = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ekf.updateGps(no_time).status, nav::Status::kBadInput);
  EXPECT_EQ(ekf.state().lat, before.lat);
  EXPECT_EQ(ekf.state().v_l, before.v_l);
  EXPECT_EQ(ekf.covariance(), P_before);
  // Inside the history: accepted.
  nav::GpsFix in_reach = testdrive::fixOf(d.truth[d.truth.size() - 60], {1, 1, 1}, Eigen::Vector3d::Constant(2.0), true);
  const nav::GpsUpdateReport rep = ekf.updateGps(in_reach);
  EXPECT_EQ(rep.status, nav::Status::kOk);
  EXPECT_NEAR(rep.lag, 59 * kImuDt, 1e-9);
}

// Given a filter with a history, when a correction with a north velocity part is fed back, then
// the newest sample is the corrected state and a sample tau earlier moved by the position
// correction less the velocity correction's displacement over tau.
TEST(FixTimeOfValidity, GivenAFeedback_ThenTheHistoryIsCorrectedAtEachSamplesTime) {
  const nav::FilterConfig cfg = testdrive::mpuConfig();
  const testdrive::Drive d = testdrive::constantVelocityDrive(1.0, {0.0, 10.0, 0.0}, cfg, 9);
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(cfg, d.truth.front(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  for (std::size_t k = 1; k < d.imu.size(); ++k) ekf.predict(d.imu[k]);
  const nav::HistorySample old = ekf.history().fromNewest(10);  // 0.2 s ago
  const double M = nav::earth::radii(old.state.lat).M + old.state.h;
  Eigen::Matrix<double, 15, 1> dx = Eigen::Matrix<double, 15, 1>::Zero();
  dx(0) = 3.0 / M;  // the solution is 3 m north of the truth
  dx(4) = 0.5;      // and 0.5 m/s too fast north
  ekf.feedback(dx);
  EXPECT_EQ(ekf.history().newest().state.lat, ekf.state().lat);
  const nav::HistorySample& now_old = ekf.history().fromNewest(10);
  EXPECT_NEAR((old.state.lat - now_old.state.lat) * M, 3.0 - 0.5 * 0.2, 1e-6);
  EXPECT_NEAR(old.state.v_l.y() - now_old.state.v_l.y(), 0.5, 1e-12);
}

}  // namespace
