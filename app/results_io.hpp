// Result files of `insmc run` and `insmc trial`, and the run itself as one function the command
// line and the tests share (results/README.md documents every file and column).
//
// Files: summary.json (aggregates, provenance, the paper's Table 1 for paper_drive), epochs.csv
// (one row per output epoch and estimator), trials.csv (one row per trial, streamed in trial
// order), outage_curves.csv (drift percentiles at every epoch into each outage), trajectory.csv
// and gps_fixes.csv (trial 0 in east/north/up metres, for the report), trial_<K>.csv (`insmc
// trial`: every IMU epoch of one trial). Units are in the column
// names (_m, _mps, _deg, _s); positions are geodetic degrees / metres, errors estimate minus truth
// in l = east, north, up.
//
// Atomicity: every file is written as DIR/.NAME.tmp and renamed over DIR/NAME only once it is
// complete and flushed (std::filesystem::rename is atomic within one file system on POSIX), so a
// reader never sees a half-written NAME and a failed write leaves no NAME at all.
//
// Determinism: the numbers in epochs.csv, trials.csv and summary.json come from the engine's
// trial-ordered fold (mc/montecarlo.hpp) and are printed shortest-round-trip (std::to_chars), so
// they are byte-identical for any thread count; only wall_s, cpu_s, threads and the speed figure
// in summary.json's "run" object depend on the machine.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "mc/montecarlo.hpp"
#include "sim/scenario.hpp"

namespace app {

// ---- Provenance ----

// FNV-1a 64-bit (offset basis 14695981039346656037, prime 1099511628211) of the bytes.
std::uint64_t fnv1a64(std::string_view bytes);
std::string hex64(std::uint64_t v);  // 16 lower-case hex digits
// FNV-1a 64 of a file's bytes as hex. Throws std::runtime_error naming the file if unreadable.
std::string fileFnv1a64Hex(const std::filesystem::path& file);
// `git -C dir rev-parse HEAD`, or "unknown" if git or the repository is not there.
std::string gitCommit(const std::filesystem::path& dir);
// The project's source directory: $INSMC_SOURCE_DIR if set, else the one this was built from.
std::filesystem::path sourceDir();

// ---- The Python scripts of analysis/report/ ----

// The interpreter that sees the python3-numpy and python3-matplotlib scripts/deps installs:
// $INSMC_PYTHON if set, else Debian's /usr/bin/python3 (a python3 earlier on PATH, from pyenv or a
// venv, may not see them).
std::string reportPython();
// Runs `python <source dir>/analysis/report/<script> args...` without a shell (so paths need no
// quoting) and waits; its output and errors go to this process's. Returns "" on success, else
// "<script path> failed (exit N)" (or "cannot start ...", "signal N").
std::string runReportScript(const std::string& python, const std::string& script, const std::vector<std::string>& args);

// ---- Atomic files ----

// A file being written: the text goes to DIR/.NAME.tmp; commit() flushes, closes and renames it to
// DIR/NAME. Destroyed without commit() (an exception), the temporary is removed. Throws
// std::runtime_error naming the file on any I/O failure.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();
  std::ostream& stream() { return out_; }
  void commit();
  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temporary() const { return tmp_; }

 private:
  std::filesystem::path target_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

void writeFileAtomic(const std::filesystem::path& target, std::string_view content);

// ---- Formatting ----

// Shortest text that reads back to the same double; "nan", "inf", "-inf" for the rest.
std::string fmt(double v);
// A double for JSON: itself if finite, else null (JSON has no NaN or infinity).
nlohmann::json jsonNumber(double v);

// ---- epochs.csv ----

const std::vector<std::string>& epochsCsvColumns();
// One row per epoch (outer) and estimator (inner, scenario order).
void writeEpochsCsv(std::ostream& out, const std::vector<std::string>& estimator_names,
                    const std::vector<analysis::EpochStatisticsSummary>& summaries);

// ---- trials.csv ----

std::vector<std::string> trialsCsvColumns(const std::vector<std::string>& estimator_names, std::size_t outages);
std::string trialsCsvRow(const mc::TrialRow& row);  // with the trailing newline
std::string csvLine(const std::vector<std::string>& fields);  // joined with ',' plus '\n'

// ---- outage_curves.csv ----

const std::vector<std::string>& outageCurvesCsvColumns();
// One row per estimator (outer), outage window and epoch into it (inner).
void writeOutageCurvesCsv(std::ostream& out, const std::vector<std::string>& estimator_names,
                          const std::vector<analysis::OutageSummary>& summaries);

// ---- trajectory.csv and gps_fixes.csv (trial 0, for the report's trajectory figures) ----

const std::vector<std::string>& trajectoryCsvColumns();
const std::vector<std::string>& gpsFixesCsvColumns();
// Runs trial `trial` again at the output rate (mc::runTrial is a pure function of the scenario,
// seed and trial, so it is the run's trial) and writes DIR/trajectory.csv (one row per output
// epoch and estimator: truth and estimate as east/north/up metres from the truth's first sample,
// and the sensor-error states' estimate minus truth with the filter's sigma) and DIR/gps_fixes.csv
// (the fixes that trial's receiver delivered, regenerated by sim::GpsSynthesizer, same origin).
// Both atomic. Returns the number of trajectory rows.
std::size_t writeTrialTrajectory(const sim::Scenario& sc, const sim::Trajectory& truth, const mc::TrialOptions& opt,
                                 std::uint32_t trial, const std::filesystem::path& dir);

// ---- summary.json ----

nlohmann::json insideFractionsJson(const analysis::InsideFractions& f);
nlohmann::json epochSummaryJson(const analysis::EpochStatisticsSummary& s);  // aggregates only
nlohmann::json outageSummaryJson(const analysis::OutageSummary& s);

// The paper's Table 1 (Marei & Ibrahim): per estimator its data rate, the truth start, the median
// end point over the trials and the median end-point / RMS horizontal errors.
struct Table1Row {
  std::string estimator, rate;
  double start_lat_deg = 0, start_lon_deg = 0;
  double median_end_lat_deg = 0, median_end_lon_deg = 0;
  double median_end_err_m = 0, median_rms_err_m = 0;
};
nlohmann::json table1Json(const std::vector<Table1Row>& rows);
std::string table1Text(const std::vector<Table1Row>& rows);

// ---- The run ----

struct RunConfig {
  std::filesystem::path scenario;
  std::optional<int> trials;            // overrides the scenario's trials
  int threads = 1;
  std::optional<std::uint64_t> seed;    // overrides the scenario's seed
  std::optional<std::filesystem::path> out_dir;  // default results/<scenario name>
  int decimation = 0;                   // covariance decimation override (> 0)
  int recovery_hold_epochs = 5;         // ANEES inside for this many epochs = recovered
};

struct RunOutput {
  std::filesystem::path out_dir;
  nlohmann::json summary;
  std::string report;  // the short text summary for stdout
};

// Loads the scenario (sim::ScenarioError propagates), generates the truth once, runs the Monte
// Carlo and writes trials.csv, epochs.csv, outage_curves.csv, trajectory.csv, gps_fixes.csv and
// summary.json (in that order) into the out dir.
// `progress` (may be empty) is called after every folded block.
RunOutput runScenario(const RunConfig& cfg, const std::function<void(int done, int total)>& progress);

// The scenario with the overrides applied, as runScenario and runSingleTrial see it.
sim::Scenario loadWithOverrides(const std::filesystem::path& file, std::optional<int> trials,
                                std::optional<std::uint64_t> seed);

// ---- insmc trial ----

const std::vector<std::string>& trialCsvColumns();
// Runs trial k alone at every IMU epoch and writes its CSV to `file` (atomic). Returns the rows.
std::size_t runSingleTrial(const sim::Scenario& sc, std::uint32_t k, int decimation, const std::filesystem::path& file);

}  // namespace app
