// Replay of data the harness did not simulate: the closed-form constant-velocity drive of
// tests/replay/analytic_east.hpp written as i2Nav / KF-GINS text (forward-right-down increments,
// 13-column GNSS, a `.nav` reference), run through `insmc replay`'s engine free-inertial after a
// single start fix.
//
// Requirement: the mechanization alone closes on this drive to about a millimetre; the start-up
// must not spoil that. Before the filter starts, the gyros carry the attitude; integrated as if
// their rate were rotation against the local frame (it includes the Earth's and the transport
// rate), a start 0.99 s after the first sample left a 1e-4 rad tilt and 108.6 m of horizontal
// error after 10 minutes. Bound: 1 cm horizontally after 10 minutes, from any start sample.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "replay/replay.hpp"
#include "replay/replay_config.hpp"
#include "tests/replay/analytic_east.hpp"
#include "tests/study/test_files.hpp"

namespace {

namespace fs = std::filesystem;

std::string config(double start_s) {
  char text[2048];
  std::snprintf(text, sizeof text, R"(name: analytic_east
imu_log: {file: imu.txt, format: i2nav}
gnss_log: {file: gnss.txt, format: i2nav}
reference_log: {file: truth.nav, format: i2nav_nav}
imu: {profile: navigation, rate_hz: 100, mounting_rpy_deg: [180, 0, -90]}
alignment: {level_s: 0, roll_deg: 0, pitch_deg: 0, tilt_sigma_deg: 0.001, azimuth_deg: 90}
filter:
  estimators: [ekf15_full]
  azimuth: given
  azimuth_sigma_deg: 0.001
output:
  interval_s: 1
  start_s: %.6f
  outages: [{start_s: 1.5, duration_s: 700}]
)",
                start_s);
  return text;
}

TEST(ReplayAnalytic, GivenAnExactConstantVelocityDriveOnTheRotatingEarth_WhenStartedAtAnySample_ThenFreeInertialStaysWithinACentimetre) {
  // Given ten minutes of exact increments at 100 Hz, due east at 15 m/s, and one GNSS fix at 1 s
  const fs::path d = testfiles::freshDir("replay_analytic");
  const testanalytic::EastDrive drive;
  testanalytic::writeI2navLogs(drive, d, 345600.0, 610.0, 100.0, 0.001, 0.001);
  // (the i2Nav reader keeps records from the second: the first has no interval; so start_s 0 waits
  // 0.99 s for the fix and 0.97 waits 0.02 s)
  for (const double start_s : {0.0, 0.01, 0.5, 0.97}) {
    // When the replay starts at that sample and runs free-inertial after the fix
    const replay::ReplayConfig cfg = replay::loadReplayConfigFromString(config(start_s), (d / "c.yaml").string(), d.string());
    const replay::ReplayResult r = replay::runReplay(cfg, replay::ReplayOptions{}, {});
    // Then it started on that fix and follows the closed-form truth to a centimetre for 10 minutes
    ASSERT_TRUE(r.started) << start_s;
    EXPECT_NEAR(r.t_start, 345601.0, 1e-6) << start_s;  // the fix at 1 s
    ASSERT_GE(r.all.count, 600) << start_s;
    EXPECT_LT(r.all.h_max, 0.01) << "start " << start_s << " s: horizontal error " << r.all.h_max << " m";

    EXPECT_EQ(r.issues.count(), 0u) << r.issues.summary();
  }
}

}  // namespace
