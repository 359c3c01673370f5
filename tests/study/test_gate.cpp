// Tests of the regression gates (study/gate.hpp): the bootstrap interval's coverage, the paired test
// against table values, FILE:LINE errors, and the proof that the gates can fail: a small gates file
// passes on the correct filter and fails with a deliberate fault (the filter's velocity and attitude
// process noise ten times too large, mc::TrialOptions::fault_q_scale, test-only).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "study/gate.hpp"
#include "study/result_dir.hpp"
#include "study/run.hpp"
#include "sim/scenario_io.hpp"

#include "tests/study/test_files.hpp"

namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& tag) { return testfiles::freshDir("gate_" + tag); }

using testfiles::writeFile;

std::string urban() { return (study::sourceDir() / "scenarios" / "urban_outages.yaml").string(); }

const study::AssertionResult* find(const study::GateOutput& out, const std::string& prefix) {
  for (const auto& r : out.results)
    if (r.assertion.rfind(prefix, 0) == 0) return &r;
  return nullptr;
}

}  // namespace

// Coverage: for exponential(1) samples of 200 the true P95 is ln 20; the upper end of a 95 %
// two-sided interval lies above it in 97.5 % of samples. Over 100 independent samples the count is
// Binomial(100, 0.975): below 93 with probability < 0.3 % (3 sigma), so >= 93 is required.
TEST(GateBootstrap, GivenSamplesOfAKnownDistributionWhenTheP95IntervalIsBootstrappedThenItsUpperEndCoversTheTrueP95) {
  const double truth = std::log(20.0);
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> ex(1.0);
  int covered = 0;
  for (int rep = 0; rep < 100; ++rep) {
    std::vector<double> v(200);
    for (auto& x : v) x = ex(rng);
    const study::BootstrapInterval b = study::bootstrapPercentile(v, 0.95, 2000, 1000 + static_cast<std::uint64_t>(rep));
    EXPECT_LE(b.lower, b.estimate);
    EXPECT_GE(b.upper, b.estimate);
    if (b.upper >= truth) ++covered;
  }
  EXPECT_GE(covered, 93);
}

TEST(GateBootstrap, GivenTheSameSeedWhenBootstrappedTwiceThenTheIntervalIsIdenticalAndNonFiniteValuesAreDropped) {
  std::vector<double> v = {1, 5, 2, 8, 3, std::nan(""), 4, 9, 7, 6};
  const study::BootstrapInterval a = study::bootstrapPercentile(v, 0.95, 2000, 42), b = study::bootstrapPercentile(v, 0.95, 2000, 42);
  EXPECT_EQ(a.upper, b.upper);
  EXPECT_EQ(a.lower, b.lower);
  EXPECT_EQ(a.n, 9u);
  EXPECT_LE(a.upper, 9.0);  // a resample's percentile never exceeds the sample maximum
}

// d = {1, 2, 3, 4, 5}, margin 0: mean 3, sd sqrt(2.5), t = 3 / (sqrt(2.5) / sqrt 5) = 4.243 with 4 dof;
// Student t tables: t(0.99, 4) = 3.747, t(0.995, 4) = 4.604, so 0.005 < p < 0.01.
TEST(GatePairedTest, GivenATableExampleWhenTestedThenTAndPMatchTheStudentTTables) {
  const study::PairedTest t = study::pairedWorseningTest({2, 4, 6, 8, 10}, {1, 2, 3, 4, 5}, 0.0);
  EXPECT_NEAR(t.t, 3.0 / (std::sqrt(2.5) / std::sqrt(5.0)), 1e-12);
  EXPECT_GT(t.p, 0.005);
  EXPECT_LT(t.p, 0.01);
  // The margin is subtracted: a worsening of 3 against a margin of 3 is not significant.
  EXPECT_GT(study::pairedWorseningTest({2, 4, 6, 8, 10}, {1, 2, 3, 4, 5}, 3.0).p, 0.4);
}

TEST(GatePairedTest, GivenIdenticalValuesWhenTestedThenNoWorseningAndAConstantShiftAboveTheMarginIsOne) {
  const std::vector<double> base = {1.0, 2.0, 3.0};
  EXPECT_EQ(study::pairedWorseningTest(base, base, 0.0).p, 1.0);
  EXPECT_EQ(study::pairedWorseningTest({1.5, 2.5, 3.5}, base, 0.1).p, 0.0);
  EXPECT_EQ(study::pairedWorseningTest({1.05, 2.05, 3.05}, base, 0.1).p, 1.0);
}

TEST(GateLoad, GivenBadGatesFilesWhenLoadedThenTheErrorNamesFileLineAndKey) {
  const fs::path d = freshDir("bad");
  const auto err = [](const fs::path& f) -> std::string {
    try {
      study::loadGates(f);
    } catch (const sim::ScenarioError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const std::string head = "checks:\n  - name: a\n    scenario: " + urban() + "\n    estimator: ekf15_full\n";
  std::string e = err(writeFile(d / "a.yaml", head + "    rms_max_m: 3\n"));
  EXPECT_NE(e.find("a.yaml:5: key 'checks[0].rms_max_m'"), std::string::npos) << e;
  e = err(writeFile(d / "b.yaml", head + "    outage_p95:\n      - {outage: 9, at_s: 5, max_m: 3}\n"));
  EXPECT_NE(e.find("b.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("3 outages"), std::string::npos) << e;
  e = err(writeFile(d / "c.yaml", head + "    anees_inside_min: 1.5\n"));
  EXPECT_NE(e.find("c.yaml:5: key 'checks[0].anees_inside_min'"), std::string::npos) << e;
  e = err(writeFile(d / "e.yaml", head));
  EXPECT_NE(e.find("at least one assertion"), std::string::npos) << e;
  e = err(writeFile(d / "f.yaml", head + "    rms_h_max_m: 3\n    set: {filter.q_scale_velocity: 0}\n"));
  EXPECT_NE(e.find("f.yaml:6: key 'checks[0].set.filter.q_scale_velocity'"), std::string::npos) << e;
  e = err(writeFile(d / "g.yaml", head + "    anees_inside_min: 0.9\n    anees_groups: [position, yaw]\n"));
  EXPECT_NE(e.find("g.yaml:6: key 'checks[0].anees_groups': unknown NEES group 'yaw'"), std::string::npos) << e;
  e = err(writeFile(d / "h.yaml", head + "    anees_groups: [position]\n    rms_h_max_m: 3\n"));
  EXPECT_NE(e.find("h.yaml:5: key 'checks[0].anees_groups': applies to anees_inside_min"), std::string::npos) << e;
}

// Given the matched ekf15_full on urban_outages, when a check asks for the position, velocity and
// attitude blocks' ANEES and for the RMS within 15 % of its sigma, then each block is its own
// assertion and they pass; asked for the RMS within 0.1 % of its sigma, that assertion fails.
TEST(GateBlocks, GivenBlockAneesAndRmsOverSigmaChecks_ThenEachIsAnAssertionThatCanFail) {
  const fs::path d = freshDir("blocks");
  const auto gates = [&](const std::string& name, double tol) {
    return writeFile(d / (name + ".yaml"), "name: " + name + "\nchecks:\n  - name: urban\n    scenario: " + urban() +
                                                "\n    trials: 30\n    estimator: ekf15_full\n    anees_inside_min: binomial\n"
                                                "    anees_effective_epochs: 25\n    anees_groups: [position, velocity, attitude]\n"
                                                "    rms_sigma_tolerance: " + std::to_string(tol) + "\n");
  };
  study::GateOptions opt;
  opt.threads = 2;
  const study::GateOutput ok = study::runGates(study::loadGates(gates("ok", 0.15)), opt, d / "ok");
  EXPECT_TRUE(ok.passed) << ok.table;
  for (const char* what : {"ANEES(position) inside >=", "ANEES(velocity) inside >=", "ANEES(attitude) inside >=",
                           "|RMS_h / sigma_h - 1| <="}) {
    const study::AssertionResult* a = find(ok, what);
    ASSERT_NE(a, nullptr) << what;
    EXPECT_TRUE(a->pass) << what;
  }
  EXPECT_EQ(find(ok, "ANEES(state) inside >="), nullptr);
  const study::GateOutput tight = study::runGates(study::loadGates(gates("tight", 0.001)), opt, d / "tight");
  EXPECT_FALSE(tight.passed);
  EXPECT_FALSE(find(tight, "|RMS_h / sigma_h - 1| <=")->pass) << tight.table;
}

// The gates can fail. On urban_outages (truth errors limited to what the filter models) the correct
// ekf15_full passes every assertion; with its velocity and attitude Q ten times too large it is
// pessimistic: its ANEES falls below the lower chi-square bound on most epochs and the consistency
// assertions, and the whole gate, fail. The baseline is made by the gate itself, from the
// correct filter, as --update-baseline does.
TEST(GateCanFail, GivenTheCorrectFilterThenTheGatesPassAndGivenAProcessNoiseFaultThenTheyFail) {
  const fs::path d = freshDir("fault");
  const fs::path f = writeFile(d / "small.yaml",
                               "name: small\n"
                               "checks:\n"
                               "  - name: urban\n"
                               "    scenario: " + urban() + "\n"
                               "    trials: 30\n"
                               "    estimator: ekf15_full\n"
                               "    anees_inside_min: binomial\n"
                               "    anees_effective_epochs: 25\n"  // as scenarios/gates/ci.yaml (measured there)
                               "    anis_inside_min: binomial\n"
                               "    outage_p95:\n"
                               "      - {outage: 2, at_s: 30, max_m: 41.6}\n"
                               "      - {outage: 2, at_s: 60, max_m: 187}\n"
                               "    baseline: {file: small_baseline.json, margin_pct: 5, alpha: 0.01}\n");
  const study::GateSpec spec = study::loadGates(f);
  study::GateOptions opt;
  opt.threads = 2;
  opt.update_baseline = true;
  const study::GateOutput made = study::runGates(spec, opt, d / "made");
  ASSERT_TRUE(made.passed) << made.table;
  ASSERT_EQ(made.baselines_written.size(), 1u);
  ASSERT_TRUE(fs::exists(d / "small_baseline.json"));

  opt.update_baseline = false;
  const study::GateOutput ok = study::runGates(spec, opt, d / "ok");
  EXPECT_TRUE(ok.passed) << ok.table;
  // Identical code, identical trials: no difference at all against the baseline.
  const study::AssertionResult* rms = find(ok, "no worsening of rms_h_m");
  ASSERT_NE(rms, nullptr);
  EXPECT_EQ(rms->figure, 1.0);  // p
  // The 30 s point of the 60 s outage is not an outage end: it came from the probe pass.
  EXPECT_NE(find(ok, "outage 2 (60 s) drift P95 at 30 s"), nullptr);
  EXPECT_TRUE(fs::exists(d / "ok" / "gate.json"));
  // gate.json is the run's marker and its only file: a run id, an empty manifest, no lock left
  EXPECT_EQ(study::checkResultDir(d / "ok", "gate.json"), "");
  EXPECT_EQ(ok.json["run"]["files"], nlohmann::json::array());
  EXPECT_FALSE(fs::exists(d / "ok" / study::ResultDir::kLockName));

  // A real worsening against the baseline fails; one below the margin does not. The current run
  // is made 11 % worse than the baseline by scaling the baseline's values by 0.9, 1 % by 0.99.
  const auto scaledBaseline = [&](double factor) {
    std::ifstream in(d / "small_baseline.json");
    nlohmann::json j = nlohmann::json::parse(in);
    for (auto& [name, list] : j["metrics"].items())
      for (auto& e : list)
        if (!e["value"].is_null()) e["value"] = e["value"].get<double>() * factor;
    study::writeFileAtomic(d / "small_baseline.json", j.dump());
  };
  const std::string original = [&] {
    std::ifstream in(d / "small_baseline.json");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  scaledBaseline(0.9);
  const study::GateOutput worse = study::runGates(spec, opt, d / "worse");
  EXPECT_FALSE(worse.passed);
  ASSERT_NE(find(worse, "no worsening of rms_h_m"), nullptr);
  EXPECT_FALSE(find(worse, "no worsening of rms_h_m")->pass) << worse.table;
  study::writeFileAtomic(d / "small_baseline.json", original);
  scaledBaseline(0.99);
  const study::GateOutput slight = study::runGates(spec, opt, d / "slight");
  EXPECT_TRUE(slight.passed) << slight.table;
  study::writeFileAtomic(d / "small_baseline.json", original);

  opt.fault_q_scale = 10.0;
  const study::GateOutput bad = study::runGates(spec, opt, d / "bad");
  EXPECT_FALSE(bad.passed) << bad.table;
  const study::AssertionResult* anees = find(bad, "ANEES(state) inside");
  ASSERT_NE(anees, nullptr);
  EXPECT_FALSE(anees->pass) << bad.table;
  std::ifstream js(d / "bad" / "gate.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_FALSE(j["passed"].get<bool>());
  EXPECT_EQ(j["test_fault_q_scale"].get<double>(), 10.0);

  // A baseline is never written from a faulty run.
  opt.update_baseline = true;
  EXPECT_THROW(study::runGates(spec, opt, d / "bad2"), std::runtime_error);
}

// Given the matched ekf15_full on urban_outages (heading given, largest heading z about 4 over
// 200 trials; over 30 about 3.5), when a check asks that no trial's heading error exceed 5 sigma
// and that every heading converge within 60 s, then both pass; asked for 1 sigma (which a
// Gaussian error exceeds in 32 % of epochs) and for convergence within a tenth of a second, both
// fail, and the details count the trials.
TEST(GateHeading, GivenHeadingZAndConvergenceChecks_ThenEachPassesOnAConsistentFilterAndCanFail) {
  const fs::path d = freshDir("heading");
  const auto gates = [&](const std::string& name, double z, double within_s) {
    return writeFile(d / (name + ".yaml"), "name: " + name + "\nchecks:\n  - name: urban\n    scenario: " + urban() +
                                                "\n    trials: 30\n    estimator: ekf15_full\n    heading_z_max: " + std::to_string(z) +
                                                "\n    heading_converged: {within_s: " + std::to_string(within_s) +
                                                ", min_fraction: 1}\n");
  };
  study::GateOptions opt;
  opt.threads = 2;
  const study::GateOutput ok = study::runGates(study::loadGates(gates("ok", 5.0, 60.0)), opt, d / "ok");
  EXPECT_TRUE(ok.passed) << ok.table;
  const study::AssertionResult* z = find(ok, "largest heading |error| / sigma <=");
  ASSERT_NE(z, nullptr);
  EXPECT_TRUE(z->pass);
  EXPECT_GT(z->figure, 1.0);
  EXPECT_NE(z->detail.find("0 of 30 trials beyond 5 sigma"), std::string::npos) << z->detail;
  const study::GateOutput tight = study::runGates(study::loadGates(gates("tight", 1.0, 0.1)), opt, d / "tight");
  EXPECT_FALSE(tight.passed);
  EXPECT_FALSE(find(tight, "largest heading |error| / sigma <=")->pass) << tight.table;
  EXPECT_FALSE(find(tight, "heading converged within 0.1 s >=")->pass) << tight.table;
}
