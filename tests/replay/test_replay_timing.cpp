// Time handling of the replay engine on synthetic logs whose truth is known exactly: a body moving
// north at a constant 10 m/s, level, its IMU at 20 Hz and GNSS fixes at 1 Hz that fall in the middle
// of IMU intervals; the IMU log also holds a duplicate, a backwards and a malformed line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "nav/earth.hpp"
#include "replay/replay.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

struct SyntheticLogs {
  fs::path dir;
  std::string config;
  double v_north = 10.0;  // [m/s]
  double imu_dt = 0.05;   // [s]
  double fix_offset = 0.025;  // fix time after an IMU sample [s]: the middle of the interval
};

// Writes the logs and the replay config; returns their folder.
SyntheticLogs writeLogs(const std::string& name) {
  SyntheticLogs L;
  L.dir = fs::temp_directory_path() / ("insmc_replay_timing_" + name);
  fs::create_directories(L.dir);
  const double lat0 = 40.0 * kDeg, lon0 = -105.0 * kDeg, h0 = 1600.0;
  const double t0 = 1756402240.0;  // seconds since 1970, GPST (as walk_0827)
  const nav::earth::Radii r = nav::earth::radii(lat0);
  const Eigen::Vector3d v_l(0.0, L.v_north, 0.0);
  // Constant velocity, body level and heading north (R_lb = I): v_l' = 0 needs
  // f_l = (2 omega_ie + omega_el) x v - g_l, and the body turns with l: omega_ib_b = omega_ie + omega_el.
  const Eigen::Vector3d w_ie = nav::earth::omegaIeL(lat0);
  const Eigen::Vector3d w_el = nav::earth::omegaElL(lat0, h0, r, v_l);
  const double g = nav::earth::normalGravity(lat0, h0).g;
  const Eigen::Vector3d f_b = (2.0 * w_ie + w_el).cross(v_l) + Eigen::Vector3d(0, 0, g);
  const Eigen::Vector3d w_b = w_ie + w_el;
  {
    std::ofstream imu(L.dir / "imu.csv");
    char line[256];
    const int n = static_cast<int>(30.0 / L.imu_dt);
    for (int k = 0; k <= n; ++k) {
      const double t = t0 + k * L.imu_dt;
      std::snprintf(line, sizeof line, "%.4f,%.12e,%.12e,%.12e,%.12e,%.12e,%.12e\n", t, f_b.x(), f_b.y(), f_b.z(),
                    w_b.x(), w_b.y(), w_b.z());
      imu << line;
      if (k == 100) imu << line;                                  // line 102: duplicate of line 101
      if (k == 200) imu << "1756402249.0000,0,0,9.8,0,0,0\n";     // line 203: backwards
      if (k == 300) imu << "1756402255.0250,0,0,not-a-number,0,0,0\n";  // line 304: malformed
    }
  }
  {
    // RTKLIB .pos, week/tow, exactly on the truth line; sigma 1 cm, 5 cm/s.
    std::ofstream pos(L.dir / "gnss.pos");
    pos << "% GPST lat lon h Q ns sdn sde sdu sdne sdeu sdun age ratio vn ve vu sdvn sdve sdvu sdvne sdveu sdvun\n";
    char line[512];
    for (int k = 0; k < 30; ++k) {
      const double t = t0 + k + 0.5 + L.fix_offset;  // 0.525 s after a whole second: mid-interval
      const double lat = lat0 + L.v_north * (t - t0) / (r.M + h0);
      const double gps = t - 315964800.0;
      const int week = static_cast<int>(gps / 604800.0);
      std::snprintf(line, sizeof line,
                    "%d %.4f %.11f %.11f %.4f 1 20 0.01 0.01 0.01 0 0 0 0 0 %.4f 0 0 0.05 0.05 0.05 0 0 0\n", week,
                    gps - week * 604800.0, lat / kDeg, lon0 / kDeg, h0, L.v_north);
      pos << line;
    }
  }
  L.config = (L.dir / "replay.yaml").string();
  std::ofstream cfg(L.config);
  cfg << "imu_log: {file: imu.csv, format: csv, accel_unit: mps2, gyro_unit: rad_s}\n"
         "gnss_log: {file: gnss.pos, format: rtklib_pos}\n"
         "reference_log: {file: gnss.pos, format: rtklib_pos}\n"
         "imu: {profile: mpu6050}\n"
         "alignment: {level_s: 0, roll_deg: 0, pitch_deg: 0, tilt_sigma_deg: 0.01}\n"
         "filter: {alignment_speed_mps: 2, azimuth: gps}\n";
  return L;
}

TEST(ReplayTiming, GivenFixesInTheMiddleOfImuIntervalsWhenReplayedThenEachIsAppliedAtItsOwnTime) {
  // Given
  const SyntheticLogs L = writeLogs("exact");
  const replay::ReplayConfig cfg = replay::loadReplayConfig(L.config);
  // When
  std::string csv;
  const replay::ReplayResult r = replay::runReplay(cfg, {}, [&](std::string_view s) { csv.append(s); });
  // Then: every fix after the start is accepted, and the solution before each fix agrees with the
  // fix to better than its 1 cm sigma. A fix applied at the end of its IMU interval instead would
  // be compared with a state v * 0.025 s = 25 cm further on: 25 sigma.
  ASSERT_TRUE(r.started);
  EXPECT_EQ(r.gnss_rejected, 0u);
  EXPECT_EQ(r.gnss_accepted + 1, r.gnss_fixes);  // the first fix starts the filter
  ASSERT_GE(r.gps_available.count, 25);
  EXPECT_LT(r.gps_available.h_max, 0.01);
  EXPECT_LT(r.gps_available.vel_rms, 0.05);
  // The CSV has the header and one row per IMU epoch after the start.
  const std::size_t lines = static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n'));
  EXPECT_EQ(lines, r.rows + 1);
  EXPECT_EQ(r.rows, r.imu_epochs);
  EXPECT_EQ(csv.substr(0, 13), "t_s,lat_deg,l");
  fs::remove_all(L.dir);
}

TEST(ReplayTiming, GivenDuplicateBackwardsAndMalformedImuLinesWhenReplayedThenTheyAreReportedAndTheReplayGoesOn) {
  const SyntheticLogs L = writeLogs("problems");
  const replay::ReplayConfig cfg = replay::loadReplayConfig(L.config);
  const replay::ReplayResult r = replay::runReplay(cfg, {}, {});
  // Then: each problem once, with its line; the IMU epochs all ran (601 samples, 3 bad lines).
  EXPECT_EQ(r.issues.count("duplicate_time"), 1u);
  EXPECT_EQ(r.issues.count("backwards_time"), 1u);
  EXPECT_EQ(r.issues.count("malformed"), 1u);
  ASSERT_EQ(r.issues.first().size(), 3u);
  EXPECT_EQ(r.issues.first()[0].line, 102u);
  EXPECT_EQ(r.issues.first()[1].line, 203u);
  EXPECT_EQ(r.issues.first()[2].line, 304u);
  EXPECT_EQ(r.imu_records, 601u);
  EXPECT_LT(r.gps_available.h_max, 0.01);
  fs::remove_all(L.dir);
}

TEST(ReplayTiming, GivenAnOutageWhenReplayedThenItsFixesAreNotAppliedAndItsDriftIsReported) {
  const SyntheticLogs L = writeLogs("outage");
  const replay::ReplayConfig cfg = replay::loadReplayConfig(L.config);
  replay::ReplayOptions opt;
  opt.extra_outages.push_back(replay::parseOutage("10:5"));
  const replay::ReplayResult r = replay::runReplay(cfg, opt, {});
  // Fixes at 10.525 .. 14.525 s fall inside [10, 15): five.
  EXPECT_EQ(r.gnss_in_outage, 5u);
  ASSERT_EQ(r.drifts.size(), 1u);
  EXPECT_EQ(r.drifts[0].reference_epochs, 5);
  EXPECT_TRUE(std::isfinite(r.drifts[0].max_h_err_m));
  ASSERT_TRUE(r.outage_summary.has_value());
  ASSERT_EQ(r.outage_summary->windows.size(), 1u);
  EXPECT_THROW(replay::parseOutage("10"), std::invalid_argument);
  fs::remove_all(L.dir);
}

}  // namespace
