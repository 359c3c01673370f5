// A Monte Carlo run as one function the command line and the tests share: load the scenario, make
// the truth once, run the trials and write every result file of study/run_files.hpp; and one trial
// alone at every IMU epoch (`insmc trial`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "study/result_dir.hpp"
#include "study/run_files.hpp"

namespace study {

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
  std::vector<RunWarning> warnings;  // also in summary.json; the command prints them and exits 4
  // The out dir's lock (study/result_dir.hpp), held until the last copy of this goes, so the
  // report built afterwards belongs to the run. Null on an MPI worker rank.
  std::shared_ptr<ResultDir> result_dir;
};

// Loads the scenario (sim::ScenarioError propagates), locks the out dir (ResultDirBusy if a live
// run holds it) and removes the previous run's files there, generates the truth once, runs the
// Monte Carlo and writes trials.csv, epochs.csv, outage_curves.csv, trajectory.csv, gps_fixes.csv
// and summary.json (in that order, summary.json with the run id and manifest) into the out dir.
// `progress` (may be empty) is called after every folded block.
RunOutput runScenario(const RunConfig& cfg, const std::function<void(int done, int total)>& progress);

// What a Monte Carlo run could not give statistics for is an error (std::runtime_error naming
// the scenario: no trial's filters started, an estimator with no valid epoch); what it could, but a
// reader must know, a warning (some trials not started, non-finite estimates, failed NEES solves),
// each with its count. Nothing is left out of a statistic without being counted here. Used by
// run, sweep and gate.
std::vector<RunWarning> runWarnings(const sim::Scenario& sc, const mc::MonteCarloResult& mcr);

// The scenario with the overrides applied, as runScenario and runSingleTrial see it.
sim::Scenario loadWithOverrides(const std::filesystem::path& file, std::optional<int> trials,
                                std::optional<std::uint64_t> seed);

// ---- insmc trial ----

const std::vector<std::string>& trialCsvColumns();
// Runs trial k alone at every IMU epoch and writes its CSV to `file` (atomic). Returns the rows.
std::size_t runSingleTrial(const sim::Scenario& sc, std::uint32_t k, int decimation, const std::filesystem::path& file);

}  // namespace study
