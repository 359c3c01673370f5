// Tests of the insmc result writers (app/results_io.hpp): atomic files, the FNV-1a content hash,
// the CSV / JSON columns, and an end-to-end run of a tiny scenario through app::runScenario (the
// function `insmc run` calls) on 1 and 2 threads, whose files must be byte-identical.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "app/results_io.hpp"
#include "nav/earth.hpp"
#include "sim/scenario_io.hpp"

namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("insmc_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> splitLine(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string l;
  while (std::getline(ss, l)) out.push_back(l);
  return out;
}

}  // namespace

// ---- Atomic writes ----

TEST(AtomicFile, GivenAnOpenFileWhenNotYetCommittedThenTheTargetDoesNotExistAndAfterCommitItIsComplete) {
  const fs::path dir = freshDir("atomic1");
  const fs::path target = dir / "data.csv";
  {
    app::AtomicFile f(target);
    f.stream() << "a,b\n";
    f.stream().flush();
    // The half-written content lives only in the hidden temporary.
    EXPECT_FALSE(fs::exists(target));
    EXPECT_TRUE(fs::exists(dir / ".data.csv.tmp"));
    f.stream() << "1,2\n";
    f.commit();
  }
  EXPECT_EQ(slurp(target), "a,b\n1,2\n");
  EXPECT_FALSE(fs::exists(dir / ".data.csv.tmp"));
  fs::remove_all(dir);
}

TEST(AtomicFile, GivenAnExistingTargetWhenANewVersionIsBeingWrittenThenReadersStillSeeTheOldCompleteOne) {
  const fs::path dir = freshDir("atomic2");
  const fs::path target = dir / "summary.json";
  app::writeFileAtomic(target, "old\n");
  {
    app::AtomicFile f(target);
    f.stream() << "new, partial";
    f.stream().flush();
    EXPECT_EQ(slurp(target), "old\n");
    f.stream() << " and complete\n";
    f.commit();
  }
  EXPECT_EQ(slurp(target), "new, partial and complete\n");
  fs::remove_all(dir);
}

TEST(AtomicFile, GivenAWriteAbandonedByAnExceptionThenNoFileIsLeft) {
  const fs::path dir = freshDir("atomic3");
  const fs::path target = dir / "trials.csv";
  try {
    app::AtomicFile f(target);
    f.stream() << "trial,seed\n0,1\n";
    throw std::runtime_error("trial failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir)) << "the temporary must be removed too";
  fs::remove_all(dir);
}

TEST(AtomicFile, GivenARenameThatFailsWhenCommittingThenItThrowsAndLeavesNoFileThatLooksComplete) {
  const fs::path dir = freshDir("atomic4");
  const fs::path target = dir / "epochs.csv";
  fs::create_directories(target / "occupied");  // a non-empty directory cannot be renamed over
  {
    app::AtomicFile f(target);
    f.stream() << "t_s\n";
    EXPECT_THROW(f.commit(), std::runtime_error);
  }
  EXPECT_TRUE(fs::is_directory(target));
  EXPECT_FALSE(fs::exists(dir / ".epochs.csv.tmp"));
  fs::remove_all(dir);
}

TEST(AtomicFile, GivenAnUnwritableDirectoryThenOpeningThrowsAndNothingIsCreated) {
  const fs::path dir = freshDir("atomic5");
  app::writeFileAtomic(dir / "plainfile", "x");
  // The parent "directory" is a regular file.
  EXPECT_THROW(app::AtomicFile(dir / "plainfile" / "out.csv"), std::runtime_error);
  EXPECT_EQ(slurp(dir / "plainfile"), "x");
  fs::remove_all(dir);
}

// ---- Content hash ----

TEST(ContentHash, GivenThePublishedFnv1a64VectorsThenTheHashMatchesThem) {
  // Test vectors of the FNV reference (Fowler, Noll, Vo; isthe.com/chongo/tech/comp/fnv).
  EXPECT_EQ(app::hex64(app::fnv1a64("")), "cbf29ce484222325");
  EXPECT_EQ(app::hex64(app::fnv1a64("a")), "af63dc4c8601ec8c");
  EXPECT_EQ(app::hex64(app::fnv1a64("foobar")), "85944171f73967e8");
}

TEST(ContentHash, GivenAFileThenItsHashIsThatOfItsBytesStableAndChangesWithOneByte) {
  const fs::path dir = freshDir("hash");
  const std::string text = "name: x\nseed: 1\n";
  app::writeFileAtomic(dir / "a.yaml", text);
  const std::string h1 = app::fileFnv1a64Hex(dir / "a.yaml");
  EXPECT_EQ(h1, app::fileFnv1a64Hex(dir / "a.yaml"));
  EXPECT_EQ(h1, app::hex64(app::fnv1a64(text)));
  app::writeFileAtomic(dir / "a.yaml", "name: x\nseed: 2\n");
  EXPECT_NE(h1, app::fileFnv1a64Hex(dir / "a.yaml"));
  EXPECT_THROW(app::fileFnv1a64Hex(dir / "missing.yaml"), std::runtime_error);
  fs::remove_all(dir);
}

// ---- Formatting and columns ----

TEST(Format, GivenDoublesThenTheTextReadsBackToTheSameValue) {
  for (const double v : {0.1, 1.0 / 3.0, -2.5e-300, 6378137.0, 30.093283}) EXPECT_EQ(std::stod(app::fmt(v)), v);
  EXPECT_EQ(app::fmt(std::nan("")), "nan");
}

TEST(Columns, GivenTwoEstimatorsAndTwoOutagesThenTrialsCsvHasTrialSeedAndSevenColumnsPerEstimator) {
  const std::vector<std::string> cols = app::trialsCsvColumns({"ekf15_full", "ins_only"}, 2);
  const std::vector<std::string> expected = {
      "trial", "seed",
      "ekf15_full.end_h_err_m", "ekf15_full.end_v_err_m", "ekf15_full.rms_h_err_m", "ekf15_full.mean_nees",
      "ekf15_full.outage0_end_h_err_m", "ekf15_full.outage1_end_h_err_m",
      "ins_only.end_h_err_m", "ins_only.end_v_err_m", "ins_only.rms_h_err_m", "ins_only.mean_nees",
      "ins_only.outage0_end_h_err_m", "ins_only.outage1_end_h_err_m"};
  EXPECT_EQ(cols, expected);

  mc::TrialRow row;
  row.trial = 3;
  row.seed = 9;
  row.estimators.resize(2);
  for (auto& e : row.estimators) e.outage_end_h_err_m = {1.5, 2.5};
  row.estimators[0].end_h_err_m = 0.25;
  const std::vector<std::string> f = splitLine(lines(app::trialsCsvRow(row)).at(0));
  ASSERT_EQ(f.size(), cols.size());
  EXPECT_EQ(f[0], "3");
  EXPECT_EQ(f[1], "9");
  EXPECT_EQ(f[2], "0.25");
  EXPECT_EQ(f[6], "1.5");
}

TEST(Columns, GivenTheEpochsCsvHeaderThenEveryRequiredColumnIsThereWithItsUnit) {
  const auto& c = app::epochsCsvColumns();
  for (const char* name : {"t_s", "estimator", "trials", "rms_pos_h_m", "rms_pos_v_m", "mean_pos_e_m", "mean_pos_n_m",
                           "mean_pos_u_m", "sigma_pos_h_m", "rms_vel_mps", "rms_att_deg", "anees_state", "anees_state_lo",
                           "anees_state_hi", "anees_pos", "anees_vel", "anees_att", "anis", "anis_lo", "anis_hi", "in_outage"})
    EXPECT_NE(std::find(c.begin(), c.end(), name), c.end()) << name;
}

// ---- End to end ----

namespace {

// 20 s alignment, a 40 s drive with an 8 s outage in the cruise; 60 s in all.
const char* kTinyScenario = R"(name: tiny
start: {lat_deg: 30.0, lon_deg: 31.0, h_m: 100, azimuth_deg: 10}
alignment_s: 20
segments:
  - accelerate: {speed_mps: 5, accel_mps2: 1}
  - cruise: {duration_s: 20}
  - brake: {accel_mps2: 1}
  - wait: {duration_s: 8}
imu: {profile: mpu6050, rate_hz: 50}
gps:
  rate_hz: 1
  outages:
    - {start_s: 35, duration_s: 8}
trials: 4
seed: 7
filter:
  estimators: [ekf15_full, ins_only, gps_only]
  azimuth: given
  azimuth_sigma_deg: 2
)";

nlohmann::json withoutMachineFields(nlohmann::json j) {
  j.erase("run");  // threads, wall_s, cpu_s, imu_epochs_per_s_per_core
  return j;
}

}  // namespace

TEST(EndToEnd, GivenATinyScenarioWhenRunOnOneAndTwoThreadsThenEveryResultIsByteIdentical) {
  const fs::path dir = freshDir("e2e");
  app::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);

  app::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.threads = 1;
  cfg.out_dir = dir / "t1";
  int last_done = 0;
  const app::RunOutput r1 = app::runScenario(cfg, [&](int done, int total) {
    EXPECT_EQ(total, 4);
    EXPECT_GT(done, last_done);
    last_done = done;
  });
  EXPECT_EQ(last_done, 4);
  cfg.threads = 2;
  cfg.out_dir = dir / "t2";
  const app::RunOutput r2 = app::runScenario(cfg, {});

  for (const char* f : {"epochs.csv", "trials.csv"}) {
    ASSERT_TRUE(fs::exists(dir / "t1" / f)) << f;
    EXPECT_EQ(slurp(dir / "t1" / f), slurp(dir / "t2" / f)) << f;
  }
  const nlohmann::json j1 = nlohmann::json::parse(slurp(dir / "t1" / "summary.json"));
  const nlohmann::json j2 = nlohmann::json::parse(slurp(dir / "t2" / "summary.json"));
  EXPECT_EQ(withoutMachineFields(j1).dump(), withoutMachineFields(j2).dump());
  EXPECT_EQ(j1["run"]["threads"], 1);
  EXPECT_EQ(j2["run"]["threads"], 2);
  EXPECT_EQ(j1, r1.summary);

  // Provenance and contents.
  EXPECT_EQ(j1["scenario"]["name"], "tiny");
  EXPECT_EQ(j1["scenario"]["content_hash"], app::hex64(app::fnv1a64(kTinyScenario)));
  EXPECT_EQ(j1["trials"], 4);
  EXPECT_EQ(j1["seed"], 7);
  ASSERT_EQ(j1["estimators"].size(), 3u);
  const auto& w = j1["estimators"][0]["outages"]["windows"];
  ASSERT_EQ(w.size(), 1u);
  // 8 s outage: no 10 s checkpoint fits; the end checkpoint is there with all 4 trials.
  ASSERT_EQ(w[0]["checkpoints"].size(), 1u);
  EXPECT_EQ(w[0]["checkpoints"][0]["checkpoint"], "end");
  EXPECT_EQ(w[0]["checkpoints"][0]["horizontal"]["count"], 4);

  // epochs.csv: header, then 61 epochs (t = 0 .. 60 s) x 3 estimators, unless an estimator has
  // no record at an epoch (it then has no row); the trials column counts all 4 trials.
  const std::vector<std::string> el = lines(slurp(dir / "t1" / "epochs.csv"));
  ASSERT_GE(el.size(), 2u);
  EXPECT_EQ(splitLine(el[0]), app::epochsCsvColumns());
  for (std::size_t i = 1; i < el.size(); ++i) {
    const auto f = splitLine(el[i]);
    ASSERT_EQ(f.size(), app::epochsCsvColumns().size()) << el[i];
    EXPECT_EQ(f[2], "4");
  }
  const auto last = splitLine(el.back());
  EXPECT_EQ(last[0], "60");

  // trials.csv: one row per trial in trial order.
  const std::vector<std::string> tl = lines(slurp(dir / "t1" / "trials.csv"));
  ASSERT_EQ(tl.size(), 5u);
  EXPECT_EQ(splitLine(tl[0]), app::trialsCsvColumns({"ekf15_full", "ins_only", "gps_only"}, 1));
  for (int k = 0; k < 4; ++k) EXPECT_EQ(splitLine(tl[static_cast<std::size_t>(k) + 1])[0], std::to_string(k));

  // No temporaries left behind.
  for (const auto& e : fs::directory_iterator(dir / "t1")) EXPECT_NE(e.path().filename().string()[0], '.');
  fs::remove_all(dir);
}

TEST(EndToEnd, GivenTrialKRunAloneAtEveryImuEpochThenItsEndErrorIsTheOneTheRunRecorded) {
  const fs::path dir = freshDir("trialk");
  app::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);
  app::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.threads = 2;
  cfg.out_dir = dir / "run";
  app::runScenario(cfg, {});
  const std::vector<std::string> tl = lines(slurp(dir / "run" / "trials.csv"));
  const double run_end_h = std::stod(splitLine(tl.at(3))[2]);  // trial 2, ekf15_full.end_h_err_m

  const sim::Scenario sc = app::loadWithOverrides(dir / "tiny.yaml", std::nullopt, std::nullopt);
  app::runSingleTrial(sc, 2, 0, dir / "trial_2.csv");
  const std::vector<std::string> rl = lines(slurp(dir / "trial_2.csv"));
  const std::vector<std::string> head = splitLine(rl.at(0));
  EXPECT_EQ(head, app::trialCsvColumns());
  // The last ekf15_full row, at t = 60 s (the last output epoch of the run).
  std::vector<std::string> f;
  for (const auto& l : rl)
    if (l.find(",ekf15_full,") != std::string::npos) f = splitLine(l);
  ASSERT_EQ(f.size(), head.size());
  EXPECT_DOUBLE_EQ(std::stod(f[0]), 60.0);
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const double lat_t = std::stod(f[3]) * kDeg, lon_t = std::stod(f[4]) * kDeg, h_t = std::stod(f[5]);
  const double lat_e = std::stod(f[12]) * kDeg, lon_e = std::stod(f[13]) * kDeg;
  const nav::earth::Radii r = nav::earth::radii(lat_t);
  const double h_err = std::hypot((lat_e - lat_t) * (r.M + h_t), (lon_e - lon_t) * (r.N + h_t) * std::cos(lat_t));
  // Degrees printed shortest-round-trip and converted back lose at most a few ulps of 1e-9 m.
  EXPECT_NEAR(h_err, run_end_h, 1e-6);
  EXPECT_GT(run_end_h, 0.0);
  fs::remove_all(dir);
}
