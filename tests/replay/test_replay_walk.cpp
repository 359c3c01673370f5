// End to end: the real walk_0827 log (handheld consumer MEMS + RTK, ../shared/data beside the
// checkout) replayed from the committed scenarios/replay/walk_0827.yaml through ekf15_full.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "replay/replay.hpp"
#include "tests/study/test_files.hpp"

namespace {

namespace fs = std::filesystem;

fs::path sourceDir() {
  if (const char* s = std::getenv("INSMC_SOURCE_DIR")) return s;
  return fs::current_path();
}

// Skips (with the reason) unless the data folder is beside the checkout.
#define REQUIRE_WALK_DATA()                                                                             \
  if (!fs::is_directory(sourceDir() / ".." / "shared" / "data" / "walk_0827"))                          \
  GTEST_SKIP() << "../shared/data/walk_0827 is not beside the checkout (" << sourceDir().string() << ")"

replay::ReplayConfig walkConfig(const char* name = "walk_0827.yaml") {
  return replay::loadReplayConfig((sourceDir() / "scenarios" / "replay" / name).string());
}

// Error budget of a filter that follows the RTK fixes, per horizontal axis, at the reference epochs
// (the solution just before each 4 Hz fix, i.e. 0.25 s of prediction):
//   - the fixes are weighted at the filter's receiver-sigma floor, 0.17 m (nav/filter_config.hpp;
//     the config's own 5 cm floor for the unknown lever arm lies below it); a filter that takes
//     every fix at that weight stays within about that sigma of them;
//   - RTK fixed (Q = 1, the reference epochs) is good to 1-2 cm (sdn/sde ~1 cm in the file);
//   - 0.25 s of prediction: 0.05 m/s of velocity error x 0.25 s + 1/2 x (1 deg of tilt = 0.17 m/s^2)
//     x 0.25^2 s^2 = 1.8 cm.
// Root-sum-square 0.17 m per axis, 0.24 m horizontal RMS (x sqrt 2). A filter that does not follow
// the fixes (gated out and coasting) is metres off within seconds (consumer MEMS free-inertial,
// references.md: 2-3 m after 10 s). The bound, 0.25 m, is that budget and a tenth of the coasting
// level, so it separates the two.
constexpr double kFollowRmsBound = 0.25;  // [m]

// Drift budget of a 10 s outage started after ~35 s of RTK-aided walking, from the closed form
// dp(T) = dv0 T + 1/2 (b_a + g dtheta) T^2 + 1/6 g b_g T^3 with the residuals a converged filter
// leaves: dv0 = 0.05 m/s (the fixes' velocity sigma), b_a = 5 mg (the config's accelerometer
// Gauss-Markov sigma), tilt dtheta = 0.5 deg (consumer MEMS carried in the hand; not observable
// better at walking accelerations), b_g = 50 deg/h (the config's gyro sigma):
//   0.5 + 0.5 x (0.049 + 0.086) x 100 + 9.81 x 2.4e-4 x 1000 / 6 = 0.5 + 6.7 + 0.4 = 7.6 m.
// The heading term (walking speed 1.2 m/s x ~1 deg x 10 s = 0.2 m) is small at walking pace. The
// bound is that budget rounded up: 8 m. (The vehicle anchor of references.md, 2-3 m at 10 s, has
// 1-2 mg and a car's level mounting; the hand-held tilt dominates here.)
constexpr double kOutageDriftBound = 8.0;  // [m]

TEST(ReplayWalk0827, GivenTheCommittedConfigWhenReplayedThenTheSolutionFollowsTheRtkFixes) {
  REQUIRE_WALK_DATA();
  // Given
  const replay::ReplayConfig cfg = walkConfig();
  // When
  const replay::ReplayResult r = replay::runReplay(cfg, {}, {});
  // Then
  ASSERT_TRUE(r.started);
  ASSERT_TRUE(r.has_reference);
  // The whole walk after the alignment is compared: ~290 RTK-fixed epochs.
  EXPECT_GE(r.gps_available.count, 250);
  EXPECT_LT(r.gps_available.h_rms, kFollowRmsBound);
  // A filter that follows takes the fixes: a diverged one gates nearly all out (17 of 475 in the
  // first attempt with the bare sensor noise); at least half must be accepted.
  EXPECT_GT(r.gnss_accepted, (r.gnss_accepted + r.gnss_rejected) / 2);
  // The log itself is clean apart from timing jitter.
  EXPECT_EQ(r.issues.count("malformed"), 0u);
}

TEST(ReplayWalk0827, GivenA10sOutageWhileWalkingWhenReplayedThenTheDriftStaysWithinTheBudget) {
  REQUIRE_WALK_DATA();
  const replay::ReplayConfig cfg = walkConfig();
  replay::ReplayOptions opt;
  opt.extra_outages.push_back(replay::parseOutage("50:10"));  // 50-60 s into the log: walking, RTK fixed
  const replay::ReplayResult r = replay::runReplay(cfg, opt, {});
  ASSERT_EQ(r.drifts.size(), 1u);
  // 4 Hz for 10 s: 40 fixes removed, ~40 reference epochs inside (those that are RTK fixed).
  EXPECT_EQ(r.gnss_in_outage, 40u);
  EXPECT_GE(r.drifts[0].reference_epochs, 30);
  EXPECT_LT(r.drifts[0].max_h_err_m, kOutageDriftBound);
}

// The datasheet path (issue 13, part 7): scenarios/replay/walk_0827_datasheet.yaml has no filter
// noise, q_scale or p0 key; the filter follows from the uncalibrated datasheet profile and the
// log's own measured motion (sim/effective_error.hpp). It must follow the fixes as the hand-tuned
// config does (same budget), and in an outage its own covariance must cover its drift.
TEST(ReplayWalk0827, GivenTheDatasheetConfig_WhenReplayed_ThenItFollowsTheRtkFixesWithinTheSameBudget) {
  REQUIRE_WALK_DATA();
  // Given
  const replay::ReplayConfig cfg = walkConfig("walk_0827_datasheet.yaml");
  ASSERT_FALSE(cfg.filter.gyro_arw.has_value());
  ASSERT_EQ(cfg.filter.q_scale_attitude, 1.0);
  ASSERT_EQ(cfg.filter.q_scale_velocity, 1.0);
  // When
  const replay::ReplayResult r = replay::runReplay(cfg, {}, {});
  // Then
  ASSERT_TRUE(r.started);
  EXPECT_GE(r.gps_available.count, 250);
  EXPECT_LT(r.gps_available.h_rms, kFollowRmsBound);
  EXPECT_GT(r.gnss_accepted, (r.gnss_accepted + r.gnss_rejected) / 2);
  EXPECT_EQ(r.covariance.repairs(), 0u);
}

TEST(ReplayWalk0827, GivenTheDatasheetConfigAndA10sOutage_WhenReplayed_ThenTheFiltersCovarianceCoversItsDrift) {
  REQUIRE_WALK_DATA();
  // Given
  const replay::ReplayConfig cfg = walkConfig("walk_0827_datasheet.yaml");
  replay::ReplayOptions opt;
  opt.extra_outages.push_back(replay::parseOutage("50:10"));
  // When
  const replay::ReplayResult r = replay::runReplay(cfg, opt, {});
  // Then: the 2-dof horizontal NEES at the outage's last reference epoch is chi-square(2) for a
  // consistent filter; one log, so the bound is its 99 % quantile (a 1 % false alarm).
  ASSERT_EQ(r.drifts.size(), 1u);
  ASSERT_GE(r.drifts[0].reference_epochs, 30);
  const double bound = boost::math::quantile(boost::math::chi_squared(2.0), 0.99);  // 9.21
  EXPECT_LT(r.drifts[0].end_nees_h, bound) << "drift " << r.drifts[0].end_h_err_m << " m against sigma_h "
                                           << r.drifts[0].end_sigma_h_m << " m";
}

// Input faults at the input (replay/imu_log.hpp): one corrupted line of the real log, of each kind
// a user has met, is caught where it is, reported with its line, and the rest of the replay is the
// clean one's. Measured before: an accelerometer value of 1e20, a gyro of 1e10 or a 1e5 s clock
// jump turned 11,446 of 18,321 solution rows into NaN while the summary still printed 0.143 m;
// 50 g or 50 rad/s was accepted silently (RMS 7.4 m and 44 m); one row stamped +1e6 s dropped the
// remaining 11,454 rows as backwards. The log's sensor is configured as the mpu6050 profile:
// +-250 deg/s and +-2 g full scale (the walk peaks at 114 deg/s and 1.35 g).
TEST(ReplayWalk0827, GivenOneCorruptedImuLine_WhenReplayed_ThenItIsCaughtAtItsLineAndTheSolutionIsTheCleanOnes) {
  REQUIRE_WALK_DATA();
  const replay::ReplayConfig clean_cfg = walkConfig();
  const replay::ReplayResult clean = replay::runReplay(clean_cfg, {}, {});
  std::vector<std::string> lines;
  {
    std::ifstream in(clean_cfg.imu_file);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_GT(lines.size(), 10000u);
  constexpr std::size_t kLine = 9001;  // 1-based, 52 s into the walk
  const auto field = [](std::string line, int col, const std::string& value) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    f[static_cast<std::size_t>(col)] = value;
    std::string out;
    for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    return out;
  };
  struct Fault {
    std::string name, kind;
    std::function<void(std::vector<std::string>&)> apply;
  };
  const std::vector<Fault> faults = {
      {"accelerometer 1e20", "out_of_range", [&](auto& v) { v[kLine - 1] = field(v[kLine - 1], 1, "1e20"); }},
      {"gyro 1e10", "out_of_range", [&](auto& v) { v[kLine - 1] = field(v[kLine - 1], 6, "1e10"); }},
      {"accelerometer 50 g", "out_of_range", [&](auto& v) { v[kLine - 1] = field(v[kLine - 1], 2, "50"); }},
      {"gyro 50 rad/s", "out_of_range", [&](auto& v) { v[kLine - 1] = field(v[kLine - 1], 4, "50"); }},
      {"one time stamp +1e6 s", "time_outlier",
       [&](auto& v) { v[kLine - 1] = field(v[kLine - 1], 0, std::to_string(std::stod(v[kLine - 1]) + 1e6)); }},
      {"the clock jumps by 1e5 s and runs on", "clock_jump",
       [&](auto& v) {
         for (std::size_t i = kLine - 1; i < v.size(); ++i) {
           char t[64];
           std::snprintf(t, sizeof t, "%.7f", std::stod(v[i]) + 1e5);
           v[i] = field(v[i], 0, t);
         }
       }},
  };
  const std::filesystem::path d = testfiles::freshDir("walk_faults");
  for (const Fault& f : faults) {
    // Given the log with the fault
    std::vector<std::string> bad = lines;
    f.apply(bad);
    const std::filesystem::path file = d / "imu.csv";
    {
      std::ofstream out(file);
      for (const auto& l : bad) out << l << "\n";
    }
    replay::ReplayConfig cfg = clean_cfg;
    cfg.imu_file = file.string();
    // When it is replayed
    std::string csv;
    const replay::ReplayResult r = replay::runReplay(cfg, {}, [&](std::string_view s) { csv.append(s); });
    // Then the fault is one problem of its kind, at its line
    EXPECT_EQ(r.issues.count(f.kind), 1u) << f.name << ": " << r.issues.summary();
    bool at_line = false;
    for (const auto& e : r.issues.first()) at_line |= e.kind == f.kind && e.line == kLine;
    EXPECT_TRUE(at_line) << f.name << ": " << r.issues.summary();
    // And no solution row is NaN, and the errors are the clean replay's within 2 %
    EXPECT_EQ(csv.find("nan"), std::string::npos) << f.name;
    EXPECT_EQ(r.nonfinite_rows, 0u) << f.name;
    EXPECT_EQ(r.gps_available.count, clean.gps_available.count) << f.name;
    EXPECT_NEAR(r.gps_available.h_rms / clean.gps_available.h_rms, 1.0, 0.02) << f.name;
  }
}

}  // namespace
