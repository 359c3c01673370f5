// Runs that cannot produce statistics fail loudly, and runs that can but lost something say what
// (study/run.cpp runWarnings): a filter that never starts is an error naming the reason; some
// trials not started, failed NEES solves and non-finite estimates are warnings, counted, in
// summary.json, and the counts match the files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/scenario_io.hpp"
#include "study/run.hpp"
#include "tests/study/test_files.hpp"

namespace {

namespace fs = std::filesystem;
using testfiles::freshDir;
using testfiles::writeFile;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A car that waits for its whole drive: no GPS speed ever reaches filter.alignment_speed_mps.
const char* kNeverMoves = R"(name: never_moves
alignment_s: 20
segments:
  - wait: {duration_s: 30}
trials: 3
filter:
  estimators: [ekf15_full, gps_only]
)";

// A drive whose top speed, 1.85 m/s, is just below the 2 m/s the GPS azimuth needs: only a fix
// whose velocity noise (0.1 m/s) pushes it over starts a trial's filters.
const char* kBarelyMoves = R"(name: barely_moves
alignment_s: 20
segments:
  - accelerate: {speed_mps: 1.85, accel_mps2: 1}
  - cruise: {duration_s: 8}
  - brake: {accel_mps2: 1}
  - wait: {duration_s: 5}
trials: 20
seed: 1
filter:
  estimators: [ekf15_full]
)";

// A filter told an absurd angle random walk: its attitude covariance outgrows its ceiling at once.
const char* kAbsurdNoise = R"(name: absurd_noise
alignment_s: 20
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - cruise: {duration_s: 60}
trials: 4
filter:
  estimators: [ekf15_full, gps_only]
  gyro_arw_dps_rthz: 1e150
)";

TEST(RunFailures, GivenAFilterThatNeverStarts_WhenRun_ThenItIsAnErrorNamingTheReasonAndNothingLooksComplete) {
  // Given a drive that never moves, with the azimuth to come from the GPS course
  const fs::path d = freshDir("never_starts");
  study::RunConfig cfg;
  cfg.scenario = writeFile(d / "never_moves.yaml", kNeverMoves);
  cfg.out_dir = d / "out";
  // When it is run, then it fails with the reason a user can act on
  try {
    study::runScenario(cfg, {});
    FAIL() << "a run whose filters never start must not succeed";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("never started in any of the 3 trials"), std::string::npos) << what;
    EXPECT_NE(what.find("alignment_speed_mps"), std::string::npos) << what;
  }
  // And the directory holds no complete run
  EXPECT_FALSE(fs::exists(d / "out" / "summary.json"));
  // And `insmc trial` of such a trial fails too, writing nothing
  const sim::Scenario sc = sim::loadScenario(cfg.scenario.string());
  EXPECT_THROW(study::runSingleTrial(sc, 0, 0, d / "trial_0.csv"), std::runtime_error);
  EXPECT_FALSE(fs::exists(d / "trial_0.csv"));
}

TEST(RunFailures, GivenSomeTrialsThatNeverStart_WhenRun_ThenTheyAreAWarningWhoseCountMatchesTrialsCsv) {
  // Given a drive at the edge of the alignment speed
  const fs::path d = freshDir("some_start");
  study::RunConfig cfg;
  cfg.scenario = writeFile(d / "barely_moves.yaml", kBarelyMoves);
  cfg.out_dir = d / "out";
  cfg.threads = 2;
  // When it is run
  const study::RunOutput out = study::runScenario(cfg, {});
  // Then the trials that never started are one warning, with their count
  ASSERT_EQ(out.warnings.size(), 1u);
  const study::RunWarning& w = out.warnings[0];
  EXPECT_EQ(w.code, "trials_not_started");
  EXPECT_GT(w.count, 0);
  EXPECT_LT(w.count, 20);
  // And summary.json lists it
  const nlohmann::json j = nlohmann::json::parse(slurp(d / "out" / "summary.json"));
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_EQ(j["warnings"][0]["code"], "trials_not_started");
  EXPECT_EQ(j["warnings"][0]["count"], w.count);
  // And exactly that many rows of trials.csv are NaN, and the statistics count only the others
  std::istringstream rows(slurp(d / "out" / "trials.csv"));
  std::string line;
  std::getline(rows, line);  // header
  int nan_rows = 0;
  while (std::getline(rows, line)) nan_rows += line.find("nan") != std::string::npos ? 1 : 0;
  EXPECT_EQ(nan_rows, w.count);
  EXPECT_EQ(j["estimators"][0]["epochs"]["trials"], 20 - w.count);
}

TEST(RunFailures, GivenACovarianceThatOutgrowsItsCeiling_WhenRun_ThenItsRepairsAreAWarningWithTheirCount) {
  // Given a filter whose covariance outgrows what any working filter has (nav/covariance_health.hpp)
  const fs::path d = freshDir("cov_repaired");
  study::RunConfig cfg;
  cfg.scenario = writeFile(d / "absurd_noise.yaml", kAbsurdNoise);
  cfg.out_dir = d / "out";
  // When it is run
  const study::RunOutput out = study::runScenario(cfg, {});
  // Then the repairs are a warning of that estimator alone, with their count
  ASSERT_EQ(out.warnings.size(), 1u) << out.warnings[0].message;
  EXPECT_EQ(out.warnings[0].code, "covariance_repaired");
  EXPECT_EQ(out.warnings[0].estimator, "ekf15_full");
  EXPECT_GT(out.warnings[0].count, 0);
  // And the guard kept the covariance one: no NEES solve failed, no estimate went non-finite
  std::int64_t failed = 0;
  for (const auto& [group, n] : out.summary["estimators"][0]["epochs"]["nees_failed"].items()) failed += n.get<std::int64_t>();
  EXPECT_EQ(failed, 0);
}

}  // namespace
