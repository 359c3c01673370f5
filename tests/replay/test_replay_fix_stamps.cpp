// How the replay engine places a GNSS fix against the IMU epochs, for logs whose fixes are stamped
// at IMU epochs (as `insmc export` writes them): on the analytic east drive of
// tests/replay/analytic_east.hpp, i2Nav text at 100 Hz, 1 Hz fixes.
//
// Requirements:
//   - a fix stamped up to kMinSplit (1 us) after an IMU epoch belongs to that epoch: applied there,
//     before that epoch's row, as one stamped on it. A time stamp's rounding must not move it to the
//     next epoch (RTKLIB's calendar time read as seconds since 1970 resolves 0.24 us: the exported
//     .pos of a 0.2 s latency read its fixes 0.1 us late, the row at each fix epoch showed the
//     solution before the fix and the filter started one epoch later).
//   - gnss_log.latency_s: stamps are arrival times, the time of validity latency_s earlier; the
//     alignment carries the start fix from its validity to now with its velocity, as the Monte
//     Carlo's does (mc/trial.cpp): without it the start is v x latency behind.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "replay/replay.hpp"
#include "replay/replay_config.hpp"
#include "tests/replay/analytic_east.hpp"
#include "tests/study/test_files.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kSow0 = 345600.0;

std::string config(const std::string& gnss_file, double latency_s) {
  char text[1024];
  std::snprintf(text, sizeof text, R"(imu_log: {file: imu.txt, format: i2nav}
gnss_log: {file: %s, format: i2nav, latency_s: %.17g}
imu: {profile: navigation, rate_hz: 100, mounting_rpy_deg: [180, 0, -90]}
alignment: {level_s: 0, roll_deg: 0, pitch_deg: 0, tilt_sigma_deg: 0.001, azimuth_deg: 90}
filter: {estimators: [ekf15_full], azimuth: given, azimuth_sigma_deg: 0.001}
output: {interval_s: 0}
)",
                gnss_file.c_str(), latency_s);
  return text;
}

// GNSS text of the drive: fixes valid at whole seconds s = 1..n, stamped at s + stamp_offset, each
// `wobble_m` north or south of the truth alternately (so that every update moves the solution).
void writeFixes(const testanalytic::EastDrive& d, const fs::path& file, int n, double stamp_offset, double wobble_m) {
  std::ofstream g(file);
  const nav::earth::Radii r = nav::earth::radii(d.lat);
  char line[512];
  for (int s = 1; s <= n; ++s) {
    const double lat = d.lat + (s % 2 ? wobble_m : -wobble_m) / (r.M + d.h);
    std::snprintf(line, sizeof line, "%.9f %.15f %.15f %.6f 0.5 0.5 0.5 0 15 0 0.05 0.05 0.05\n", kSow0 + s + stamp_offset,
                  lat * kRadToDeg, d.lon(s) * kRadToDeg, d.h);
    g << line;
  }
}

struct Row {
  double t, lat, lon;
};
std::vector<Row> rows(const std::string& csv) {
  std::vector<Row> out;
  std::size_t p = csv.find('\n') + 1;
  while (p < csv.size()) {
    Row r{};
    std::sscanf(csv.c_str() + p, "%lf,%lf,%lf", &r.t, &r.lat, &r.lon);
    out.push_back(r);
    p = csv.find('\n', p) + 1;
  }
  return out;
}

std::vector<Row> run(const fs::path& dir, const std::string& gnss_file, double latency_s) {
  const replay::ReplayConfig cfg = replay::loadReplayConfigFromString(config(gnss_file, latency_s), (dir / "c.yaml").string(),
                                                                      dir.string());
  std::string csv;
  const replay::ReplayResult r = replay::runReplay(cfg, {}, [&](std::string_view s) { csv.append(s); });
  EXPECT_TRUE(r.started);
  EXPECT_EQ(r.issues.count(), 0u) << r.issues.summary();
  return rows(csv);
}

TEST(ReplayFixStamps, GivenFixesStampedAFractionOfAMicrosecondAfterImuEpochs_WhenReplayed_ThenEachIsAppliedAtThatEpochAsIfStampedOnIt) {
  // Given the drive's IMU at 100 Hz and two GNSS logs of the same fixes: stamped on IMU epochs, and
  // 0.2 us later (a time stamp's rounding)
  const fs::path d = testfiles::freshDir("replay_fix_stamps_late");
  const testanalytic::EastDrive drive;
  testanalytic::writeI2navLogs(drive, d, kSow0, 30.0, 100.0, 0.5, 0.05);
  writeFixes(drive, d / "on_epoch.txt", 30, 0.0, 0.3);
  writeFixes(drive, d / "late.txt", 30, 2e-7, 0.3);
  // When both are replayed
  const std::vector<Row> a = run(d, "on_epoch.txt", 0.0), b = run(d, "late.txt", 0.0);
  // Then the filter starts at the same epoch and every row agrees: the late stamps only carry the
  // start fix back by 0.2 us (3 um at 15 m/s); a fix applied at the next epoch instead would leave
  // its epoch's row before the update, 0.3 m of wobble times the gain away
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 2000u);
  const nav::earth::Radii r = nav::earth::radii(drive.lat);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t, b[i].t) << "row " << i;
    EXPECT_NEAR((a[i].lat - b[i].lat) / kRadToDeg * r.M, 0.0, 2e-4) << "t = " << a[i].t;
    EXPECT_NEAR((a[i].lon - b[i].lon) / kRadToDeg * r.N * std::cos(drive.lat), 0.0, 2e-4) << "t = " << a[i].t;
  }
}

TEST(ReplayFixStamps, GivenFixesStampedOnArrival_WhenLatencyIsConfigured_ThenTheStartFixIsCarriedOverItToNow) {
  // Given fixes valid at whole seconds but stamped 0.1 s later, on their arrival
  const fs::path d = testfiles::freshDir("replay_fix_stamps_latency");
  const testanalytic::EastDrive drive;
  testanalytic::writeI2navLogs(drive, d, kSow0, 30.0, 100.0, 0.001, 0.001);
  writeFixes(drive, d / "arrival.txt", 30, 0.1, 0.0);
  // When replayed with latency_s 0.1, and without
  const std::vector<Row> with = run(d, "arrival.txt", 0.1), without = run(d, "arrival.txt", 0.0);
  // Then with it the filter starts where the vehicle is at the start (1.1 s), to a millimetre;
  // without it 0.1 s x 15 m/s = 1.5 m behind
  const nav::earth::Radii r = nav::earth::radii(drive.lat);
  const double east_m = r.N * std::cos(drive.lat) / kRadToDeg;  // per degree of longitude
  ASSERT_FALSE(with.empty());
  ASSERT_FALSE(without.empty());
  EXPECT_NEAR(with.front().t, kSow0 + 1.1, 1e-6);
  EXPECT_NEAR((with.front().lon - drive.lon(1.1) * kRadToDeg) * east_m, 0.0, 1e-3);
  EXPECT_NEAR((without.front().lon - drive.lon(1.1) * kRadToDeg) * east_m, -1.5, 1e-3);
}

}  // namespace
