// Tests of the insmc result writers (study/run.hpp): atomic files, the FNV-1a content hash,
// the CSV / JSON columns, and an end-to-end run of a tiny scenario through study::runScenario (the
// function `insmc run` calls) on 1 and 2 threads, whose files must be byte-identical.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

#include "study/run.hpp"
#include "nav/earth.hpp"
#include "sim/scenario_io.hpp"

#include "tests/study/test_files.hpp"

namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& tag) { return testfiles::freshDir("test_" + tag); }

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
  fs::path tmp;
  {
    study::AtomicFile f(target);
    f.stream() << "a,b\n";
    f.stream().flush();
    // The half-written content lives only in the hidden temporary, DIR/.NAME.<16 hex digits>.tmp.
    EXPECT_FALSE(fs::exists(target));
    tmp = f.temporary();
    EXPECT_TRUE(fs::exists(tmp));
    EXPECT_EQ(tmp.parent_path(), dir);
    const std::string name = tmp.filename().string();
    EXPECT_EQ(name.rfind(".data.csv.", 0), 0u) << name;
    EXPECT_EQ(name.size(), std::string(".data.csv.").size() + 16 + 4) << name;
    EXPECT_EQ(name.substr(name.size() - 4), ".tmp") << name;
    f.stream() << "1,2\n";
    f.commit();
  }
  EXPECT_EQ(slurp(target), "a,b\n1,2\n");
  EXPECT_FALSE(fs::exists(tmp));
  fs::remove_all(dir);
}

TEST(AtomicFile, GivenAnExistingTargetWhenANewVersionIsBeingWrittenThenReadersStillSeeTheOldCompleteOne) {
  const fs::path dir = freshDir("atomic2");
  const fs::path target = dir / "summary.json";
  study::writeFileAtomic(target, "old\n");
  {
    study::AtomicFile f(target);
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
    study::AtomicFile f(target);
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
    study::AtomicFile f(target);
    f.stream() << "t_s\n";
    EXPECT_THROW(f.commit(), std::runtime_error);
  }
  EXPECT_TRUE(fs::is_directory(target));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path(), target) << "left behind: " << e.path();
  fs::remove_all(dir);
}

TEST(AtomicFile, GivenAnUnwritableDirectoryThenOpeningThrowsAndNothingIsCreated) {
  const fs::path dir = freshDir("atomic5");
  study::writeFileAtomic(dir / "plainfile", "x");
  // The parent "directory" is a regular file.
  EXPECT_THROW(study::AtomicFile(dir / "plainfile" / "out.csv"), std::runtime_error);
  EXPECT_EQ(slurp(dir / "plainfile"), "x");
  fs::remove_all(dir);
}

// ---- Content hash ----

TEST(ContentHash, GivenThePublishedFnv1a64VectorsThenTheHashMatchesThem) {
  // Test vectors of the FNV reference (Fowler, Noll, Vo; isthe.com/chongo/tech/comp/fnv).
  EXPECT_EQ(study::hex64(study::fnv1a64("")), "cbf29ce484222325");
  EXPECT_EQ(study::hex64(study::fnv1a64("a")), "af63dc4c8601ec8c");
  EXPECT_EQ(study::hex64(study::fnv1a64("foobar")), "85944171f73967e8");
}

TEST(ContentHash, GivenAFileThenItsHashIsThatOfItsBytesStableAndChangesWithOneByte) {
  const fs::path dir = freshDir("hash");
  const std::string text = "name: x\nseed: 1\n";
  study::writeFileAtomic(dir / "a.yaml", text);
  const std::string h1 = study::fileFnv1a64Hex(dir / "a.yaml");
  EXPECT_EQ(h1, study::fileFnv1a64Hex(dir / "a.yaml"));
  EXPECT_EQ(h1, study::hex64(study::fnv1a64(text)));
  study::writeFileAtomic(dir / "a.yaml", "name: x\nseed: 2\n");
  EXPECT_NE(h1, study::fileFnv1a64Hex(dir / "a.yaml"));
  EXPECT_THROW(study::fileFnv1a64Hex(dir / "missing.yaml"), std::runtime_error);
  fs::remove_all(dir);
}

// ---- Formatting and columns ----

TEST(Format, GivenDoublesThenTheTextReadsBackToTheSameValue) {
  for (const double v : {0.1, 1.0 / 3.0, -2.5e-300, 6378137.0, 30.093283}) EXPECT_EQ(std::stod(study::fmt(v)), v);
  EXPECT_EQ(study::fmt(std::nan("")), "nan");
}

TEST(Columns, GivenTwoEstimatorsAndTwoOutagesThenTrialsCsvHasTrialSeedAndNineColumnsPerEstimator) {
  const std::vector<std::string> cols = study::trialsCsvColumns({"ekf15_full", "ins_only"}, 2);
  const std::vector<std::string> expected = {
      "trial", "seed",
      "ekf15_full.end_h_err_m", "ekf15_full.end_v_err_m", "ekf15_full.rms_h_err_m", "ekf15_full.mean_nees",
      "ekf15_full.outage0_end_h_err_m", "ekf15_full.outage1_end_h_err_m", "ekf15_full.max_heading_z", "ekf15_full.heading_settle_s",
      "ins_only.end_h_err_m", "ins_only.end_v_err_m", "ins_only.rms_h_err_m", "ins_only.mean_nees",
      "ins_only.outage0_end_h_err_m", "ins_only.outage1_end_h_err_m", "ins_only.max_heading_z", "ins_only.heading_settle_s"};
  EXPECT_EQ(cols, expected);

  mc::TrialRow row;
  row.trial = 3;
  row.seed = 9;
  row.estimators.resize(2);
  for (auto& e : row.estimators) e.outage_end_h_err_m = {1.5, 2.5};
  row.estimators[0].end_h_err_m = 0.25;
  const std::vector<std::string> f = splitLine(lines(study::trialsCsvRow(row)).at(0));
  ASSERT_EQ(f.size(), cols.size());
  EXPECT_EQ(f[0], "3");
  EXPECT_EQ(f[1], "9");
  EXPECT_EQ(f[2], "0.25");
  EXPECT_EQ(f[6], "1.5");
}

TEST(Columns, GivenTheEpochsCsvHeaderThenEveryRequiredColumnIsThereWithItsUnit) {
  const auto& c = study::epochsCsvColumns();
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
  study::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);

  study::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.threads = 1;
  cfg.out_dir = dir / "t1";
  int last_done = 0;
  const study::RunOutput r1 = study::runScenario(cfg, [&](int done, int total) {
    EXPECT_EQ(total, 4);
    EXPECT_GT(done, last_done);
    last_done = done;
  });
  EXPECT_EQ(last_done, 4);
  cfg.threads = 2;
  cfg.out_dir = dir / "t2";
  const study::RunOutput r2 = study::runScenario(cfg, {});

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
  EXPECT_EQ(j1["scenario"]["content_hash"], study::hex64(study::fnv1a64(kTinyScenario)));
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
  EXPECT_EQ(splitLine(el[0]), study::epochsCsvColumns());
  for (std::size_t i = 1; i < el.size(); ++i) {
    const auto f = splitLine(el[i]);
    ASSERT_EQ(f.size(), study::epochsCsvColumns().size()) << el[i];
    EXPECT_EQ(f[2], "4");
  }
  const auto last = splitLine(el.back());
  EXPECT_EQ(last[0], "60");

  // trials.csv: one row per trial in trial order.
  const std::vector<std::string> tl = lines(slurp(dir / "t1" / "trials.csv"));
  ASSERT_EQ(tl.size(), 5u);
  EXPECT_EQ(splitLine(tl[0]), study::trialsCsvColumns({"ekf15_full", "ins_only", "gps_only"}, 1));
  for (int k = 0; k < 4; ++k) EXPECT_EQ(splitLine(tl[static_cast<std::size_t>(k) + 1])[0], std::to_string(k));

  // No temporaries left behind: the one hidden file is the lock r1 still holds (study/result_dir.hpp).
  for (const auto& e : fs::directory_iterator(dir / "t1")) {
    if (e.path().filename() != study::ResultDir::kLockName) {
      EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    }
  }
  fs::remove_all(dir);
}

TEST(EndToEnd, GivenTrialKRunAloneAtEveryImuEpochThenItsEndErrorIsTheOneTheRunRecorded) {
  const fs::path dir = freshDir("trialk");
  study::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);
  study::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.threads = 2;
  cfg.out_dir = dir / "run";
  study::runScenario(cfg, {});
  const std::vector<std::string> tl = lines(slurp(dir / "run" / "trials.csv"));
  const double run_end_h = std::stod(splitLine(tl.at(3))[2]);  // trial 2, ekf15_full.end_h_err_m

  const sim::Scenario sc = study::loadWithOverrides(dir / "tiny.yaml", std::nullopt, std::nullopt);
  study::runSingleTrial(sc, 2, 0, dir / "trial_2.csv");
  const std::vector<std::string> rl = lines(slurp(dir / "trial_2.csv"));
  const std::vector<std::string> head = splitLine(rl.at(0));
  EXPECT_EQ(head, study::trialCsvColumns());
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

// ---- The report's inputs: trajectory.csv, gps_fixes.csv, outage_curves.csv ----

namespace {

// A CSV as header name -> column index plus rows of fields.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error("no column " + name);
    return static_cast<std::size_t>(it - header.begin());
  }
  std::vector<std::vector<std::string>> where(const std::string& column, const std::string& value) const {
    std::vector<std::vector<std::string>> out;
    for (const auto& r : rows)
      if (r.at(col(column)) == value) out.push_back(r);
    return out;
  }
};

Csv readCsv(const fs::path& p) {
  const std::vector<std::string> l = lines(slurp(p));
  Csv c;
  if (l.empty()) return c;
  c.header = splitLine(l[0]);
  for (std::size_t i = 1; i < l.size(); ++i) c.rows.push_back(splitLine(l[i]));
  return c;
}

}  // namespace

TEST(ReportInputs, GivenARunThenTrajectoryCsvIsTrialZeroOfTheRunForEveryEstimator) {
  // Given the tiny scenario run with 4 trials on 2 threads.
  const fs::path dir = freshDir("traj");
  study::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);
  study::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.threads = 2;
  cfg.out_dir = dir / "run";
  const study::RunOutput out = study::runScenario(cfg, {});
  const Csv traj = readCsv(dir / "run" / "trajectory.csv");
  const Csv trials = readCsv(dir / "run" / "trials.csv");
  // Then it has the documented columns and one row per output epoch from the end of the 20 s
  // alignment (the estimators' first epoch) to 60 s, and per estimator.
  EXPECT_EQ(traj.header, study::trajectoryCsvColumns());
  EXPECT_EQ(out.summary["trajectory_trial"], 0);
  for (const std::string est : {"ekf15_full", "ins_only", "gps_only"}) {
    const auto rows = traj.where("estimator", est);
    ASSERT_EQ(rows.size(), 41u) << est;
    // And its last horizontal error is, to the last digit, trial 0's end error in trials.csv
    // (the rerun is the same pure function of (seed, trial) the Monte Carlo ran).
    EXPECT_EQ(rows.back().at(traj.col("err_h_m")), trials.rows.at(0).at(trials.col(est + ".end_h_err_m"))) << est;
    EXPECT_EQ(rows.back().at(0), "60");
    // And the truth starts at the origin (the car is parked through the alignment) and ends
    // where summary.json's truth ends.
    EXPECT_EQ(rows.front().at(0), "20");
    EXPECT_NEAR(std::stod(rows.front().at(traj.col("true_e_m"))), 0.0, 1e-6);
    EXPECT_NEAR(std::stod(rows.front().at(traj.col("true_n_m"))), 0.0, 1e-6);
    const auto& t = out.summary["truth"];
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    const Eigen::Vector3d end = nav::earth::enuOffset(
        t["start_lat_deg"].get<double>() * kDeg, t["start_lon_deg"].get<double>() * kDeg, t["start_h_m"].get<double>(),
        t["end_lat_deg"].get<double>() * kDeg, t["end_lon_deg"].get<double>() * kDeg, t["end_h_m"].get<double>());
    // Degrees through JSON and back: 1e-9 m is far above their rounding.
    EXPECT_NEAR(std::stod(rows.back().at(traj.col("true_n_m"))), end.y(), 1e-6);
    EXPECT_NEAR(std::stod(rows.back().at(traj.col("true_e_m"))), end.x(), 1e-6);
    EXPECT_GT(end.norm(), 50.0);  // the car moved: 5 m/s for 20 s plus the ramps
  }
  // And the sensor-error columns exist only for the filter that carries them.
  EXPECT_NE(traj.where("estimator", "ekf15_full").back().at(traj.col("gyro_sigma_x_dph")), "nan");
  EXPECT_EQ(traj.where("estimator", "gps_only").back().at(traj.col("gyro_err_x_dph")), "nan");
  fs::remove_all(dir);
}

TEST(ReportInputs, GivenOneTrialThenTrajectorySensorErrorsAndSigmasAreTheEpochStatisticsOfThatTrial) {
  // Given a run of a single trial: its epochs.csv mean (RMS sigma) of each sensor channel is that
  // trial's value, so the rerun's per-epoch columns must equal them digit for digit.
  const fs::path dir = freshDir("traj1");
  study::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);
  study::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.trials = 1;
  cfg.out_dir = dir / "run";
  study::runScenario(cfg, {});
  const Csv traj = readCsv(dir / "run" / "trajectory.csv");
  const Csv ep = readCsv(dir / "run" / "epochs.csv");
  const auto tr = traj.where("estimator", "ekf15_full");
  const auto er = ep.where("estimator", "ekf15_full");
  ASSERT_EQ(tr.size(), er.size());
  ASSERT_EQ(tr.size(), 41u);  // 20 .. 60 s
  std::size_t compared = 0;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    ASSERT_EQ(tr[k].at(0), er[k].at(0));
    EXPECT_EQ(tr[k].at(traj.col("err_h_m")), er[k].at(ep.col("rms_pos_h_m")));
    for (const char* axis : {"x", "y", "z"}) {
      const std::string a = axis;
      EXPECT_EQ(tr[k].at(traj.col("gyro_err_" + a + "_dph")), er[k].at(ep.col("mean_gyro_" + a + "_dph")));
      EXPECT_EQ(tr[k].at(traj.col("gyro_sigma_" + a + "_dph")), er[k].at(ep.col("sigma_gyro_" + a + "_dph")));
      EXPECT_EQ(tr[k].at(traj.col("accel_err_" + a + "_mg")), er[k].at(ep.col("mean_accel_" + a + "_mg")));
      EXPECT_EQ(tr[k].at(traj.col("accel_sigma_" + a + "_mg")), er[k].at(ep.col("sigma_accel_" + a + "_mg")));
      compared += 4;
    }
  }
  EXPECT_EQ(compared, 41u * 12u);
  EXPECT_NE(tr.back().at(traj.col("gyro_err_x_dph")), "nan");
  fs::remove_all(dir);
}

TEST(ReportInputs, GivenARunThenGpsFixesAreTrialZerosFixesOutsideTheOutageInTheTrajectorysFrame) {
  const fs::path dir = freshDir("fixes");
  study::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);
  study::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.out_dir = dir / "run";
  study::runScenario(cfg, {});
  const Csv fx = readCsv(dir / "run" / "gps_fixes.csv");
  const Csv traj = readCsv(dir / "run" / "trajectory.csv");
  EXPECT_EQ(fx.header, study::gpsFixesCsvColumns());
  // Then: 1 Hz fixes valid at 1 .. 60 s except the 8 inside the outage [35, 43) s.
  ASSERT_EQ(fx.rows.size(), 52u);
  std::size_t compared = 0;
  for (const auto& r : fx.rows) {
    const double t = std::stod(r.at(0));
    EXPECT_FALSE(t >= 35.0 && t < 43.0) << t;
    // And fix minus truth (the trajectory's truth at the same second) is the error the receiver
    // model drew: both files share the origin. 1 mm covers the frame rotation between the
    // origin's ENU and the local ENU over the < 200 m drive (2e-5 rad x 10 m).
    const auto rows = traj.where("t_s", r.at(0));
    if (t < 20.0) {  // during the alignment: no estimator epochs yet
      EXPECT_TRUE(rows.empty()) << t;
      continue;
    }
    ASSERT_FALSE(rows.empty()) << t;
    ++compared;
    for (int i = 0; i < 3; ++i) {
      const double fix = std::stod(r.at(fx.col(std::string(1, "enu"[i]) + "_m")));
      const double tru = std::stod(rows[0].at(traj.col(std::string("true_") + "enu"[i] + "_m")));
      EXPECT_NEAR(fix - tru, std::stod(r.at(fx.col(std::string("err_") + "enu"[i] + "_m"))), 1e-3) << t << " " << i;
    }
  }
  EXPECT_EQ(compared, 52u - 19u);  // the fixes at 20 .. 60 s
  fs::remove_all(dir);
}

TEST(ReportInputs, GivenARunThenOutageCurvesHoldEveryOutageEpochAndMatchTheCheckpointsInSummaryJson) {
  const fs::path dir = freshDir("curves");
  study::writeFileAtomic(dir / "tiny.yaml", kTinyScenario);
  study::RunConfig cfg;
  cfg.scenario = dir / "tiny.yaml";
  cfg.out_dir = dir / "run";
  const study::RunOutput out = study::runScenario(cfg, {});
  const Csv cv = readCsv(dir / "run" / "outage_curves.csv");
  EXPECT_EQ(cv.header, study::outageCurvesCsvColumns());
  const auto& ests = out.summary["estimators"];
  ASSERT_EQ(ests.size(), 3u);
  for (const auto& e : ests) {
    const auto rows = cv.where("estimator", e["name"].get<std::string>());
    // Then the 8 s outage from 35 s has 8 curve epochs, 0 .. 7 s into it, each with all 4 trials.
    ASSERT_EQ(rows.size(), 8u);
    const auto& w = e["outages"]["windows"][0];
    const auto& curve = w["curve"];
    ASSERT_EQ(curve["offset_s"].size(), 8u);
    for (std::size_t j = 0; j < 8; ++j) {
      EXPECT_EQ(std::stod(rows[j].at(cv.col("offset_s"))), static_cast<double>(j));
      EXPECT_EQ(std::stod(rows[j].at(cv.col("t_s"))), 35.0 + static_cast<double>(j));
      EXPECT_EQ(rows[j].at(cv.col("count")), "4");
      // And summary.json's curve is the CSV's.
      EXPECT_EQ(study::fmt(curve["p95_m"][j].get<double>()), rows[j].at(cv.col("p95_m")));
    }
    // And its last epoch is the "end" checkpoint of summary.json.
    const auto& c = w["checkpoints"].back();
    ASSERT_EQ(c["checkpoint"], "end");
    EXPECT_EQ(study::fmt(c["horizontal"]["p50_m"].get<double>()), rows.back().at(cv.col("p50_m")));
    EXPECT_EQ(study::fmt(c["horizontal"]["max_m"].get<double>()), rows.back().at(cv.col("max_m")));
  }
  fs::remove_all(dir);
}
