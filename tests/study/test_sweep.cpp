// Tests of the sweep (study/sweep.hpp): expansion of a sweep file into point scenarios through the
// scenario loader (units, ranges), FILE:LINE errors, common random numbers across points, point
// evaluation as a pure function of (file, index), the consistency rule and the recommendation.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <boost/math/distributions/binomial.hpp>

#include "study/result_dir.hpp"
#include "study/run.hpp"
#include "study/sweep.hpp"
#include "sim/scenario_io.hpp"

#include "tests/study/test_files.hpp"

namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& tag) { return testfiles::freshDir("sweep_" + tag); }

using testfiles::writeFile;

std::string base() { return (study::sourceDir() / "scenarios" / "urban_outages.yaml").string(); }

std::string errorOf(const fs::path& sweep) {
  try {
    study::loadSweep(sweep);
  } catch (const sim::ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(SweepLoad, GivenATwoByThreeGridWhenLoadedThenSixPointsFirstParameterOutermostWithSiValuesInTheScenario) {
  const fs::path d = freshDir("grid");
  const fs::path f = writeFile(d / "g.yaml", "base: " + base() +
                                                 "\ntrials: 3\nseed: 9\n"
                                                 "grid:\n"
                                                 "  filter.gyro_gm_tau_h: [1, 2]\n"
                                                 "  filter.q_scale_velocity,filter.q_scale_attitude: [0.5, 1, 4]\n");
  const study::SweepSpec s = study::loadSweep(f);
  ASSERT_EQ(s.points.size(), 6u);
  EXPECT_EQ(s.name, "g");
  EXPECT_EQ(s.estimator, "ekf15_full");  // the base's first estimator
  const double tau[] = {3600, 3600, 3600, 7200, 7200, 7200};
  const double q[] = {0.5, 1, 4, 0.5, 1, 4};
  for (int i = 0; i < 6; ++i) {
    const sim::Scenario sc = study::pointScenario(s, i);
    ASSERT_TRUE(sc.filter.gyro_gm_tau.has_value());
    EXPECT_DOUBLE_EQ((*sc.filter.gyro_gm_tau)(0), tau[i]) << "point " << i;  // _h converted by the scenario loader
    EXPECT_DOUBLE_EQ(sc.filter.q_scale_velocity, q[i]);
    EXPECT_DOUBLE_EQ(sc.filter.q_scale_attitude, q[i]);
    EXPECT_EQ(sc.trials, 3);
    EXPECT_EQ(sc.seed, 9u);  // every point the same seed: common random numbers
  }
}

TEST(SweepLoad, GivenAListWildcardWhenLoadedThenEveryOutageGetsTheValue) {
  const fs::path d = freshDir("wild");
  const fs::path f = writeFile(d / "w.yaml", "base: " + base() + "\npoints:\n  - {\"gps.outages[*].duration_s\": 5}\n  - {\"gps.outages[*].duration_s\": 8}\n");
  const study::SweepSpec s = study::loadSweep(f);
  ASSERT_EQ(s.points.size(), 2u);
  const sim::Scenario sc = study::pointScenario(s, 1);
  ASSERT_EQ(sc.gps.outages.size(), 3u);
  for (const auto& w : sc.gps.outages) EXPECT_DOUBLE_EQ(w.duration, 8.0);
  EXPECT_DOUBLE_EQ(sc.gps.outages[2].start, 490.0);  // the rest of the window untouched
}

TEST(SweepLoad, GivenBadFilesWhenLoadedThenTheErrorNamesTheSweepFileLineAndKey) {
  const fs::path d = freshDir("bad");
  // An unknown top-level key, with its line.
  EXPECT_NE(errorOf(writeFile(d / "a.yaml", "base: " + base() + "\ngird:\n  filter.q_scale_velocity: [1]\n"))
                .find("a.yaml:2: key 'gird'"),
            std::string::npos)
      << errorOf(d / "a.yaml");
  // A value the scenario loader rejects (q scales must be > 0): named at the value's line.
  const std::string e2 = errorOf(writeFile(d / "b.yaml", "base: " + base() + "\ngrid:\n  filter.q_scale_velocity:\n    - 1\n    - -2\n"));
  EXPECT_NE(e2.find("b.yaml:5: key 'grid.filter.q_scale_velocity[1]'"), std::string::npos) << e2;
  EXPECT_NE(e2.find("must be > 0"), std::string::npos) << e2;
  // An unknown scenario key (no unit suffix): the scenario loader's unknown-key check.
  const std::string e3 = errorOf(writeFile(d / "c.yaml", "base: " + base() + "\ngrid:\n  filter.gyro_gm_tau: [10]\n"));
  EXPECT_NE(e3.find("c.yaml:3: key 'grid.filter.gyro_gm_tau[0]'"), std::string::npos) << e3;
  EXPECT_NE(e3.find("gyro_gm_tau"), std::string::npos) << e3;
  // A list index the base does not have.
  const std::string e4 = errorOf(writeFile(d / "e.yaml", "base: " + base() + "\npoints:\n  - {\"gps.outages[7].duration_s\": 5}\n"));
  EXPECT_NE(e4.find("e.yaml:3:"), std::string::npos) << e4;
  EXPECT_NE(e4.find("no [7]"), std::string::npos) << e4;
  // Both grid and points, a duplicate key, points with different keys, a missing base.
  EXPECT_NE(errorOf(writeFile(d / "f.yaml", "base: " + base() + "\ngrid: {seed: [1]}\npoints: [{seed: 1}]\n")).find("exactly one"),
            std::string::npos);
  EXPECT_NE(errorOf(writeFile(d / "g.yaml", "base: " + base() + "\ngrid:\n  seed: [1]\n  seed: [2]\n")).find("g.yaml:4: key 'grid.seed': duplicate"),
            std::string::npos)
      << errorOf(d / "g.yaml");
  EXPECT_NE(errorOf(writeFile(d / "h.yaml", "base: " + base() + "\npoints:\n  - {seed: 1}\n  - {trials: 2}\n")).find("h.yaml:4:"),
            std::string::npos);
  EXPECT_NE(errorOf(writeFile(d / "i.yaml", "grid: {seed: [1]}\n")).find("key 'base'"), std::string::npos);
  // The estimator tabulated must be run.
  EXPECT_NE(errorOf(writeFile(d / "j.yaml", "base: " + base() + "\nestimator: ekf9_full\ngrid: {filter.q_scale_velocity: [1]}\n"))
                .find("j.yaml:2: key 'estimator'"),
            std::string::npos)
      << errorOf(d / "j.yaml");
}

// Common random numbers: two points whose filters are identical (the grid lists a value twice) see the same trials, so every figure is the same to the bit; and a point evaluated
// alone, on 1 or 2 threads, gives the same row (a pure function of file and index, for MPI ranks).
TEST(SweepEvaluate, GivenPointsWithTheSameFilterWhenEvaluatedThenTheirFiguresAreBitIdenticalOnAnyThreadCount) {
  const fs::path d = freshDir("crn");
  const fs::path f = writeFile(d / "crn.yaml", "base: " + base() +
                                                   "\ntrials: 4\nset: {filter.estimators: [ekf15_full]}\n"
                                                   "grid:\n  filter.q_scale_velocity: [1, 1, 4]\n");
  const study::SweepSpec s = study::loadSweep(f);
  const study::SweepRow r0 = study::evaluatePoint(s, 0, 1), r1 = study::evaluatePoint(s, 1, 2), r2 = study::evaluatePoint(s, 2, 2);
  EXPECT_EQ(r0.anees_mean, r1.anees_mean);
  EXPECT_EQ(r0.anis_mean, r1.anis_mean);
  EXPECT_EQ(r0.rms_h_m, r1.rms_h_m);
  ASSERT_EQ(r0.outages.size(), 3u);
  for (std::size_t w = 0; w < 3; ++w) EXPECT_EQ(r0.outages[w].end_p95_m, r1.outages[w].end_p95_m);
  // A different filter on the same noise: the figures move (the sweep is not blind to its parameter).
  EXPECT_NE(r0.anees_mean, r2.anees_mean);
  EXPECT_EQ(r0.trials, 4);
  EXPECT_EQ(r0.state_dof, 15);
  EXPECT_EQ(r0.anees_epochs, 599);  // one ANEES per output epoch after the first
}

// The trial-mean rule (study/sweep.hpp): on urban_outages the matched filter passes it, while R 10 %
// too large, which the inside fractions of 40 trials barely see, moves the NIS by its own factor and
// fails it; the row carries the ratios and the figures move the right way.
TEST(SweepRule, GivenTheTrialMeanRule_WhenRTenPercentTooLarge_ThenThePointIsNotConsistent) {
  const fs::path d = freshDir("trial_mean");
  const fs::path f = writeFile(d / "tm.yaml", "base: " + base() +
                                                  "\ntrials: 40\nset: {filter.estimators: [ekf15_full]}\n"
                                                  "grid:\n  filter.r_scale_position,filter.r_scale_velocity: [1, 1.1]\n"
                                                  "consistency:\n  min_inside_fraction: binomial\n  effective_epochs: 25\n"
                                                  "  trial_mean: {nees_tolerance: 0.05, nis_tolerance: 0.02}\n");
  const study::SweepSpec s = study::loadSweep(f);
  ASSERT_TRUE(s.consistency.trial_mean.has_value());
  const study::SweepRow matched = study::evaluatePoint(s, 0, 2), r11 = study::evaluatePoint(s, 1, 2);
  EXPECT_TRUE(matched.trial_mean_consistent) << matched.nees_trial_mean << " " << matched.nis_trial_mean;
  EXPECT_TRUE(matched.consistent);
  EXPECT_EQ(matched.warnings, 0);
  EXPECT_FALSE(r11.trial_mean_consistent) << r11.nis_trial_mean << " +- " << r11.nis_trial_mean_se;
  EXPECT_FALSE(r11.consistent);
  EXPECT_LT(r11.nis_trial_mean, matched.nis_trial_mean - 0.05);  // a larger R: innovations smaller than it says
  EXPECT_FALSE(matched.worst_window.empty());
}

TEST(SweepRule, GivenEpochCountsWhenTheBinomialLimitIsComputedThenAConsistentFilterFallsBelowItAtMostTwoAndAHalfPercentOfTheTime) {
  for (const std::int64_t n : {50, 498, 599, 3600}) {
    const double f = study::binomialLowerFraction(n, 0.95);
    const double k = std::round(f * static_cast<double>(n));
    const boost::math::binomial_distribution<double> b(static_cast<double>(n), 0.95);
    // P(inside < k) <= 2.5 % and k is the largest such count (P(inside < k + 1) > 2.5 %).
    EXPECT_LE(k < 1 ? 0.0 : boost::math::cdf(b, k - 1), 0.025) << n;
    EXPECT_GT(boost::math::cdf(b, k), 0.025) << n;
  }
  EXPECT_EQ(study::binomialLowerFraction(0, 0.95), 1.0);
}

TEST(SweepRule, GivenRowsWhenRecommendingThenTheConsistentPointWithTheLowestScoreWinsAndNoneWhenNoneIsConsistent) {
  std::vector<study::SweepRow> rows(4);
  const double score[] = {30.0, 10.0, 20.0, 15.0};
  const bool consistent[] = {true, false, true, true};
  for (int i = 0; i < 4; ++i) {
    rows[static_cast<std::size_t>(i)].index = i;
    rows[static_cast<std::size_t>(i)].score_m = score[i];
    rows[static_cast<std::size_t>(i)].consistent = consistent[i];
  }
  ASSERT_TRUE(study::recommend(rows).has_value());
  EXPECT_EQ(*study::recommend(rows), 3);  // point 1 has the lowest score but is not consistent
  for (auto& r : rows) r.consistent = false;
  EXPECT_FALSE(study::recommend(rows).has_value());
}

TEST(SweepWrite, GivenEvaluatedRowsWhenWrittenThenCsvRowsMatchTheHeaderAndJsonNamesTheRecommendation) {
  const fs::path d = freshDir("write");
  const fs::path f = writeFile(d / "w.yaml", "base: " + base() +
                                                 "\nname: wsweep\ntrials: 3\nset: {filter.estimators: [ekf15_full]}\n"
                                                 "grid:\n  filter.r_scale_position,filter.r_scale_velocity: [0.25, 1]\n");
  const study::SweepSpec s = study::loadSweep(f);
  std::vector<study::SweepRow> rows;
  for (int i = 0; i < 2; ++i) rows.push_back(study::evaluatePoint(s, i, 2));
  const study::SweepOutput out = study::writeSweep(s, rows, d / "out");
  std::ifstream csv(d / "out" / "sweep.csv");
  std::string header, line;
  std::getline(csv, header);
  const auto commas = [](const std::string& x) { return std::count(x.begin(), x.end(), ','); };
  int n = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(commas(line), commas(header)) << line;
    ++n;
  }
  EXPECT_EQ(n, 2);
  EXPECT_NE(header.find("filter.r_scale_position+filter.r_scale_velocity"), std::string::npos);
  std::ifstream js(d / "out" / "sweep.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["rows"].size(), 2u);
  // sweep.json, written last, names the run and lists sweep.csv with its size and hash
  EXPECT_EQ(study::checkResultDir(d / "out", "sweep.json"), "");
  ASSERT_EQ(j["run"]["files"].size(), 1u);
  EXPECT_EQ(j["run"]["files"][0]["name"], "sweep.csv");
  if (out.recommended) {
    EXPECT_EQ(j["recommended"]["point"].get<int>(), *out.recommended);
  } else {
    EXPECT_TRUE(j["recommended"].is_null());
  }
  // R a quarter of the truth's: the ANIS is about 4 times its dof, far outside; the rule says so.
  EXPECT_FALSE(rows[0].consistent);
  EXPECT_GT(rows[0].anis_mean, 2.0 * 6.0);
}
