// Tests of study::ResultDir (study/result_dir.hpp): one run per result directory. Real runs of a
// tiny scenario through study::runScenario (what `insmc run` calls) meet a second run at the same
// time, a run killed between its renames, a lock whose holder died, a stale report and a user's
// own file; the marker's manifest must match the files exactly afterwards.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "study/files.hpp"
#include "study/result_dir.hpp"
#include "study/run.hpp"

#include "tests/study/test_files.hpp"

namespace fs = std::filesystem;

namespace {

// 10 s alignment and a 20 s drive with a 5 s outage; 2 trials: a run takes a fraction of a second.
const char* kScenario = R"(name: lockdrive
start: {lat_deg: 30.0, lon_deg: 31.0, h_m: 100, azimuth_deg: 10}
alignment_s: 10
segments:
  - accelerate: {speed_mps: 5, accel_mps2: 1}
  - cruise: {duration_s: 10}
  - brake: {accel_mps2: 1}
imu: {profile: mpu6050, rate_hz: 50}
gps:
  rate_hz: 1
  outages:
    - {start_s: 15, duration_s: 5}
trials: 2
seed: 5
filter:
  estimators: [ekf15_full, ins_only]
  azimuth: given
  azimuth_sigma_deg: 2
)";

// The files a run writes besides summary.json, in the order it commits them.
const std::vector<std::string> kRunFiles = {"trials.csv", "epochs.csv", "outage_curves.csv", "trajectory.csv",
                                            "gps_fixes.csv"};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// name -> content of every entry of the directory (hidden files included).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = slurp(e.path());
  return m;
}

std::set<std::string> names(const fs::path& dir) {
  std::set<std::string> s;
  for (const auto& e : fs::directory_iterator(dir)) s.insert(e.path().filename().string());
  return s;
}

// A scratch directory with the scenario in it, removed afterwards (a forked child leaves by _exit,
// so only the test's own process removes it).
struct Fixture {
  explicit Fixture(const std::string& tag)
      : root(testfiles::freshDir("result_dir_" + tag)),
        scenario(testfiles::writeFile(root / "lockdrive.yaml", kScenario)),
        out(root / "out") {}
  Fixture(const Fixture&) = delete;
  Fixture& operator=(const Fixture&) = delete;
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
  fs::path root, scenario, out;
};

study::RunOutput run(const Fixture& f, std::uint64_t seed = 5,
                     const std::function<void(int, int)>& progress = {}) {
  study::RunConfig cfg;
  cfg.scenario = f.scenario;
  cfg.seed = seed;
  cfg.out_dir = f.out;
  return study::runScenario(cfg, progress);
}

nlohmann::json summaryOf(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

// The directory holds exactly one complete run: the marker's manifest matches its files, and
// every file of insmc's there (all but `own`, the user's) is the marker or in the manifest.
void expectExactlyOneRun(const fs::path& dir, const std::set<std::string>& own = {}) {
  EXPECT_EQ(study::checkResultDir(dir, "summary.json"), "");
  std::set<std::string> expected = own;
  expected.insert("summary.json");
  const nlohmann::json summary = summaryOf(dir);
  for (const auto& e : summary["run"]["files"]) expected.insert(e["name"].get<std::string>());
  EXPECT_EQ(names(dir), expected);
}

}  // namespace

// ---- The manifest ----

TEST(ResultDir, GivenARunThenSummaryJsonNamesTheRunAndListsEveryOtherFileWithItsSizeAndHash) {
  const Fixture f("manifest");
  // When a run completes
  const study::RunOutput out = run(f);
  // Then summary.json's run object has a 16-hex-digit run id and the five data files in commit order,
  const nlohmann::json j = summaryOf(f.out);
  EXPECT_TRUE(std::regex_match(j["run"]["run_id"].get<std::string>(), std::regex("[0-9a-f]{16}")));
  ASSERT_EQ(j["run"]["files"].size(), kRunFiles.size());
  for (std::size_t i = 0; i < kRunFiles.size(); ++i) {
    const auto& e = j["run"]["files"][i];
    EXPECT_EQ(e["name"], kRunFiles[i]);
    // each with the size and the FNV-1a 64 of its bytes, computed here independently
    const std::string bytes = slurp(f.out / kRunFiles[i]);
    EXPECT_EQ(e["bytes"].get<std::uintmax_t>(), bytes.size()) << kRunFiles[i];
    EXPECT_EQ(e["fnv1a64"], study::hex64(study::fnv1a64(bytes))) << kRunFiles[i];
  }
  // and the summary the run returns is the file's, the run's machine-dependent keys still there.
  EXPECT_EQ(j, out.summary);
  EXPECT_TRUE(j["run"].contains("threads") && j["run"].contains("wall_s"));
  // And while the lock is held its file is there; once released nothing hidden is left.
  EXPECT_TRUE(fs::exists(f.out / study::ResultDir::kLockName));
}

TEST(ResultDir, GivenACompleteRunWhenReleasedThenTheDirectoryHoldsItsFilesAloneAndTwoRunsHaveDifferentIds) {
  const Fixture f("release");
  std::string first_id;
  {
    const study::RunOutput out = run(f);
    first_id = out.summary["run"]["run_id"];
  }
  expectExactlyOneRun(f.out);  // no lock file, no temporary
  const study::RunOutput again = run(f);
  EXPECT_NE(again.summary["run"]["run_id"].get<std::string>(), first_id);
}

TEST(ResultDir, GivenAManifestWhenAFileIsTruncatedOrReplacedThenTheCheckSaysWhichAndHow) {
  const Fixture f("check");
  run(f);
  ASSERT_EQ(study::checkResultDir(f.out, "summary.json"), "");
  const std::string epochs = slurp(f.out / "epochs.csv");
  // Given a truncated epochs.csv, the check names it and its size
  testfiles::writeFile(f.out / "epochs.csv", epochs.substr(0, epochs.size() / 2));
  std::string why = study::checkResultDir(f.out, "summary.json");
  EXPECT_NE(why.find("epochs.csv"), std::string::npos) << why;
  EXPECT_NE(why.find("bytes"), std::string::npos) << why;
  // Given a file of the same size but other bytes (another run's), the hash tells
  std::string other = epochs;
  other[other.size() - 2] = other[other.size() - 2] == '1' ? '2' : '1';
  testfiles::writeFile(f.out / "epochs.csv", other);
  why = study::checkResultDir(f.out, "summary.json");
  EXPECT_NE(why.find("FNV-1a"), std::string::npos) << why;
  // Given a missing file, it is named
  testfiles::writeFile(f.out / "epochs.csv", epochs);
  fs::remove(f.out / "gps_fixes.csv");
  why = study::checkResultDir(f.out, "summary.json");
  EXPECT_NE(why.find("gps_fixes.csv"), std::string::npos) << why;
  // And without the marker there is no complete run
  fs::remove(f.out / "summary.json");
  EXPECT_NE(study::checkResultDir(f.out, "summary.json").find("missing"), std::string::npos);
}

// ---- (a) Two runs at once ----

TEST(ResultDir, GivenALiveRunWhenASecondRunStartsIntoItsDirectoryThenItIsRefusedWritingNothingAndTheFirstCompletes) {
  const Fixture f("two_runs");
  std::promise<void> running, tried;
  std::shared_future<void> tried_f = tried.get_future().share();
  bool first_block = true;
  // Given a first run, paused after its first block of trials (its directory locked and half written)
  std::thread first([&] {
    run(f, 1, [&](int, int) {
      if (!first_block) return;
      first_block = false;
      running.set_value();
      tried_f.wait();
    });
  });
  running.get_future().wait();
  const std::map<std::string, std::string> before = snapshot(f.out);
  // When a second run with another seed starts into the same directory
  std::string message;
  try {
    run(f, 2);
  } catch (const study::ResultDirBusy& e) {
    message = e.what();
  }
  // Then it is refused at once, naming the directory and the holder (this process and its command)
  EXPECT_NE(message.find(f.out.string()), std::string::npos) << message;
  EXPECT_NE(message.find("pid " + std::to_string(::getpid())), std::string::npos) << message;
  EXPECT_NE(message.find("test_result_dir"), std::string::npos) << message;
  // and it wrote nothing there
  EXPECT_EQ(snapshot(f.out), before);
  tried.set_value();
  first.join();
  // And the first run completed with a consistent directory of its own seed only
  expectExactlyOneRun(f.out);
  EXPECT_EQ(summaryOf(f.out)["seed"], 1);
  std::istringstream rows(slurp(f.out / "trials.csv"));
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line.rfind("trial,seed,", 0), 0u);
  int n = 0;
  for (; std::getline(rows, line); ++n) EXPECT_EQ(line.rfind(std::to_string(n) + ",1,", 0), 0u) << line;
  EXPECT_EQ(n, 2);
}

// ---- (e) A lock whose holder died, and one whose holder lives in another process ----

TEST(ResultDir, GivenAnotherProcessHoldingTheDirectoryThenARunIsRefusedAndOnceItIsKilledTheNextRunProceeds) {
  const Fixture f("dead_holder");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  // Given a child process that holds the directory
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    study::ResultDir rd(f.out, "summary.json");
    const char c = 'x';
    if (::write(ready[1], &c, 1) != 1) ::_exit(2);
    for (;;) ::pause();
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  // When a run starts into it, it is refused, naming the child's pid
  try {
    run(f);
    ADD_FAILURE() << "the run was not refused";
  } catch (const study::ResultDirBusy& e) {
    EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(child)), std::string::npos) << e.what();
  }
  // When the holder is killed outright (no destructor runs: its lock file stays behind)
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(fs::exists(f.out / study::ResultDir::kLockName));
  // Then the kernel released its lock: the next run proceeds and leaves one consistent run
  EXPECT_NO_THROW(run(f));
  expectExactlyOneRun(f.out);
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST(ResultDir, GivenTwoResultDirsOfOneProcessOnOneDirectoryThenTheSecondIsRefused) {
  const Fixture f("same_process");
  study::ResultDir first(f.out, "summary.json");
  EXPECT_THROW(study::ResultDir(f.out, "summary.json"), study::ResultDirBusy);
  EXPECT_THROW(study::ResultDir(f.out / "." / "", "sweep.json"), study::ResultDirBusy);  // the same directory
}

// ---- (b) Killed between renames ----

TEST(ResultDir, GivenARunKilledBetweenItsRenamesThenTheDirectoryDoesNotLookCompleteAndTheNextRunLeavesExactlyOne) {
  const Fixture f("killed");
  // Given a complete run (seed 1)
  run(f, 1);
  ASSERT_EQ(study::checkResultDir(f.out, "summary.json"), "");
  // When a second run starts, commits trials.csv and a file of its own, and dies before the rest
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    study::ResultDir rd(f.out, "summary.json", {"report.html"});
    rd.clean();
    study::writeFileAtomic(f.out / "trials.csv", "trial,seed\n0,2\n");
    study::writeFileAtomic(f.out / "scratch_of_the_dead_run.csv", "x\n");
    study::AtomicFile half(f.out / "epochs.csv");
    half.stream() << "t_s,estimator\n0,ekf";
    half.stream().flush();
    ::_exit(0);  // no destructor, no commit: as if killed here
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  // Then the directory does not look complete: the first run's marker went before anything else,
  EXPECT_FALSE(fs::exists(f.out / "summary.json"));
  EXPECT_NE(study::checkResultDir(f.out, "summary.json"), "");
  // its other files too, and what is left is the dead run's (with its journal in the lock file)
  EXPECT_FALSE(fs::exists(f.out / "epochs.csv"));
  EXPECT_EQ(slurp(f.out / "trials.csv"), "trial,seed\n0,2\n");
  const std::string journal = slurp(f.out / study::ResultDir::kLockName);
  EXPECT_NE(journal.find("file scratch_of_the_dead_run.csv"), std::string::npos) << journal;
  // When the next run goes into it
  run(f, 3);
  // Then it holds exactly that one run: the dead run's files and its temporary are gone
  expectExactlyOneRun(f.out);
  EXPECT_EQ(summaryOf(f.out)["seed"], 3);
}

TEST(ResultDir, GivenARunThatFailsAfterCommittingDataThenItsJournalStaysAndTheNextRunRemovesWhatItWrote) {
  const Fixture f("failed");
  {
    // Given a run that commits a data file of its own and then throws (no marker)
    study::ResultDir rd(f.out, "summary.json");
    rd.clean();
    study::writeFileAtomic(f.out / "partial_result.csv", "a\n1\n");
  }
  // Then the lock file stays, unlocked, naming the file; the directory has no complete run
  EXPECT_NE(slurp(f.out / study::ResultDir::kLockName).find("file partial_result.csv"), std::string::npos);
  // When a real run follows, that file goes
  run(f);
  expectExactlyOneRun(f.out);
}

TEST(ResultDir, GivenARunThatWroteNothingIntoANewDirectoryThenNothingIsLeft) {
  const Fixture f("nothing");
  { study::ResultDir rd(f.out, "gate.json"); }
  EXPECT_FALSE(fs::exists(f.out));
}

// ---- (c) A stale report, (d) a user's file ----

TEST(ResultDir, GivenAReportOfThePreviousRunWhenReRunWithoutReportThenItsFilesAreGoneAndTheUsersFilesStay) {
  const Fixture f("stale_report");
  run(f, 1);
  // Given the report of that run, as analysis/report/report.py writes it (report_files.json lists
  // its files), and the user's own notes and figure beside it
  testfiles::writeFile(f.out / "report.html", "<html>seed 1</html>\n");
  testfiles::writeFile(f.out / "fig2_errors_ekf15_full.png", "png");
  testfiles::writeFile(f.out / "fig4_outage_drift.png", "png");
  testfiles::writeFile(f.out / "report_files.json",
                       R"({"script": "report.py", "files": ["report.html", "fig2_errors_ekf15_full.png", "fig4_outage_drift.png"]})");
  testfiles::writeFile(f.out / "notes.txt", "my notes on this run\n");
  testfiles::writeFile(f.out / "my_figure.png", "mine");
  fs::create_directories(f.out / "trials.csv.d");  // a directory of the user's
  // When the run is repeated without --report
  run(f, 2);
  // Then the old report and its PNGs are gone, and the user's files are there, unchanged
  for (const char* n : {"report.html", "fig2_errors_ekf15_full.png", "fig4_outage_drift.png", "report_files.json"})
    EXPECT_FALSE(fs::exists(f.out / n)) << n;
  EXPECT_EQ(slurp(f.out / "notes.txt"), "my notes on this run\n");
  EXPECT_EQ(slurp(f.out / "my_figure.png"), "mine");
  expectExactlyOneRun(f.out, {"notes.txt", "my_figure.png", "trials.csv.d"});
}

TEST(ResultDir, GivenAReportFromBeforeReportFilesJsonThenItsLinkedPngsAreRemovedWithItAndNoOthers) {
  const Fixture f("legacy_report");
  run(f, 1);
  // Given a report.html that links the PNGs it wrote, and no report_files.json
  testfiles::writeFile(f.out / "report.html",
                       "<a href=\"fig1_position_time.png\">x</a> <a href=\"fig3_consistency_ins_only.png\">y</a>\n");
  testfiles::writeFile(f.out / "fig1_position_time.png", "png");
  testfiles::writeFile(f.out / "fig3_consistency_ins_only.png", "png");
  testfiles::writeFile(f.out / "fig9_unlinked.png", "not the report's");
  run(f, 2);
  EXPECT_FALSE(fs::exists(f.out / "report.html"));
  EXPECT_FALSE(fs::exists(f.out / "fig1_position_time.png"));
  EXPECT_FALSE(fs::exists(f.out / "fig3_consistency_ins_only.png"));
  EXPECT_TRUE(fs::exists(f.out / "fig9_unlinked.png"));
}

TEST(ResultDir, GivenTemporariesOfDeadRunsThenTheNextRunRemovesThemAndNoOtherHiddenFile) {
  const Fixture f("stale_tmp");
  fs::create_directories(f.out);
  testfiles::writeFile(f.out / ".trials.csv.tmp", "from before run ids");
  testfiles::writeFile(f.out / ".epochs.csv.0123456789abcdef.tmp", "a dead run's");
  testfiles::writeFile(f.out / ".hidden_notes", "mine");
  run(f);
  EXPECT_FALSE(fs::exists(f.out / ".trials.csv.tmp"));
  EXPECT_FALSE(fs::exists(f.out / ".epochs.csv.0123456789abcdef.tmp"));
  expectExactlyOneRun(f.out, {".hidden_notes"});
}

// ---- Temporaries per run and per process ----

TEST(ResultDir, GivenAnOpenResultDirThenAtomicFilesIntoItUseTheRunIdAndOthersAFreshIdEach) {
  const Fixture f("tmp_names");
  study::ResultDir rd(f.out, "summary.json");
  // A file of the run: DIR/.NAME.<run id>.tmp
  study::AtomicFile a(f.out / "trials.csv");
  EXPECT_EQ(a.temporary().filename().string(), ".trials.csv." + rd.runId() + ".tmp");
  // Files elsewhere (insmc trial's CSV): a fresh id each, so two writers of one file never share a temporary
  study::AtomicFile b(f.root / "trial_3.csv"), c(f.root / "trial_3.csv");
  EXPECT_NE(b.temporary(), c.temporary());
  EXPECT_TRUE(std::regex_match(b.temporary().filename().string(), std::regex(R"(\.trial_3\.csv\.[0-9a-f]{16}\.tmp)")));
  b.stream() << "b\n";
  c.stream() << "c\n";
  b.commit();
  c.commit();
  EXPECT_EQ(slurp(f.root / "trial_3.csv"), "c\n");  // the last complete one wins, nothing torn
  // And only the run's committed files make its manifest
  a.stream() << "trial\n";
  a.commit();
  const nlohmann::json m = rd.manifest();
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0]["name"], "trials.csv");
}

TEST(ResultDir, GivenRunIdsThenTheyAreSixteenHexDigitsAndDistinct) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) ids.insert(study::newRunId());
  EXPECT_EQ(ids.size(), 1000u);
  for (const auto& id : ids) EXPECT_TRUE(std::regex_match(id, std::regex("[0-9a-f]{16}"))) << id;
}
