// End to end: the real walk_0827 log (handheld consumer MEMS + RTK, ../shared/data beside the
// checkout) replayed from the committed scenarios/replay/walk_0827.yaml through ekf15_full.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "replay/replay.hpp"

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

replay::ReplayConfig walkConfig() {
  return replay::loadReplayConfig((sourceDir() / "scenarios" / "replay" / "walk_0827.yaml").string());
}

// Error budget of a filter that follows the RTK fixes, per horizontal axis, at the reference epochs
// (the solution just before each 4 Hz fix, i.e. 0.25 s of prediction):
//   - the fixes are weighted at the 5 cm floor of the config (the unknown IMU-antenna lever arm of a
//     hand-held unit), so the filter sits within ~5 cm of them;
//   - RTK fixed (Q = 1, the reference epochs) is good to 1-2 cm (sdn/sde ~1 cm in the file);
//   - 0.25 s of prediction: 0.05 m/s of velocity error x 0.25 s + 1/2 x (1 deg of tilt = 0.17 m/s^2)
//     x 0.25^2 s^2 = 1.8 cm.
// Root-sum-square 5.7 cm per axis, 8 cm horizontal RMS (x sqrt 2). A filter that does not follow
// the fixes (gated out and coasting) is metres off within seconds (consumer MEMS free-inertial,
// references.md: 2-3 m after 10 s). The bound, 0.25 m, is three times the following budget and a
// tenth of the coasting level, so it separates the two.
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

}  // namespace
