// Filter-tuning sweeps (`insmc sweep SWEEP.yaml`): one base scenario, a set of parameters varied as a
// grid or as a list of points, the Monte Carlo of every point on the same seeds, one row per point.
//
// Model: a point is the base scenario file with some of its keys replaced (YAML node merge, so the
// units, ranges and checks are the scenario loader's own, sim/scenario_io.hpp). Every point runs the
// same trials with the same seed, so trial k of every point sees the same sensor and GPS noise
// (common random numbers) and differences between points are differences of the filter.
//
// Structure, so points can later be spread over MPI ranks (issue 8): loadSweep() expands the file
// into N points; evaluatePoint(spec, i, threads) is a pure function of (sweep file, i) returning one
// plain SweepRow; writeSweep() writes the rows. On one machine the points run one after the other
// and the trials of a point run on OpenMP threads (mc::RunOptions::threads): on 2 cores that keeps
// both busy without nesting.
//
// Units: SI inside; sweep keys carry units like scenario keys (the varied keys ARE scenario keys).
// Errors: sim::ScenarioError "FILE:LINE: key '...': message" for the sweep file and for any point
// the scenario loader rejects (naming the sweep file's line of that value).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "sim/scenario.hpp"
#include "study/result_dir.hpp"

namespace study {

// One replacement of scenario keys. `paths` are dotted scenario key paths ("filter.q_scale_velocity",
// "gps.outages[1].duration_s", "gps.outages[*].duration_s" for every outage); all get `value`.
struct KeyOverride {
  std::vector<std::string> paths;
  YAML::Node value;
  std::string file;  // where the value was written, for messages
  int line = 0;
  std::string key;   // as written in that file
};

// Loads `scenario_file` with the overrides merged into its YAML before the scenario loader reads it.
// A rejected value throws sim::ScenarioError naming `overrides[i].file:line` and the loader's reason.
sim::Scenario loadScenarioWithOverrides(const std::filesystem::path& scenario_file,
                                        const std::vector<KeyOverride>& overrides);

// The text of a YAML value as it would be printed in a table ("0.5", "[1, 1, 2]", "mpu6050").
std::string yamlValueText(const YAML::Node& v);

struct SweepParameter {
  std::string key;  // as written (one or more comma-separated scenario paths)
  std::vector<std::string> paths;
};

struct SweepPoint {
  int index = 0;
  std::vector<KeyOverride> overrides;    // one per parameter, parameter order
  std::vector<std::string> value_text;   // the same values as text, parameter order
  std::vector<double> value_number;      // numeric value per parameter, NaN if not a number
};

// Acceptance rule for "consistent": whole-state ANEES and ANIS inside their 95 % bounds on at least
// a minimum fraction of their epochs. Default (`min_inside_fraction: binomial`): the fewest inside
// epochs a consistent filter shows in 97.5 % of runs, k / n with k the smallest count with
// P(Binomial(n, 0.95) <= k) > 2.5 %. For the ANIS n is the epoch count: a consistent filter's
// innovations are white, so its epochs are independent. For the ANEES they are not (the error
// state is correlated over tens of seconds; urban_outages' inside indicator still has
// autocorrelation 0.36 at 10 s), so n is `effective_epochs` when given: on urban_outages the
// spread of the inside fraction over 10 seeds (86.3-98.7 %, sd 4.4 %) equals a binomial one with
// n = 25. Without it, n is the epoch count, which rejects a consistent filter on ~1 seed in 3.
// With `trial_mean: {nees_tolerance, nis_tolerance, family_alpha}` a point is consistent only if, in
// addition, the whole-state trial-mean NEES of every window (the run, each outage, the 40 s after it)
// and the trial-mean NIS pass the tolerance test of study/gate.hpp at family_alpha / m (Bonferroni).
// A point whose run had warnings (study/run.hpp runWarnings) is never consistent.
struct TrialMeanRule {
  double nees_tolerance = 0.05;
  double nis_tolerance = 0.02;
  double family_alpha = 0.05;
};

struct ConsistencyRule {
  std::optional<double> min_fraction;           // fixed fraction for both; unset: the binomial limits
  std::optional<std::int64_t> effective_epochs;  // n for the ANEES limit; unset: the epoch count
  std::optional<TrialMeanRule> trial_mean;
};

// The 2.5 % quantile of Binomial(epochs, p) / epochs (rounded down to a whole epoch count); 1 for no epochs.
double binomialLowerFraction(std::int64_t epochs, double p = 0.95);

struct SweepSpec {
  std::string name;  // results/<name>/
  std::filesystem::path file;
  std::filesystem::path base;  // the base scenario file
  std::string estimator;       // whose figures the rows hold
  int trials = 0;              // the base's unless given
  std::uint64_t seed = 0;      // the base's unless given
  bool grid = true;            // grid (Cartesian product, first parameter outermost) or list of points
  std::vector<KeyOverride> fixed;  // `set:` applied to every point
  std::vector<SweepParameter> parameters;
  std::vector<SweepPoint> points;
  ConsistencyRule consistency;
};

// Reads and checks the sweep file and expands it; every point is loaded once here, so a value the
// scenario loader rejects is reported before anything runs. Throws sim::ScenarioError.
SweepSpec loadSweep(const std::filesystem::path& file);

// The point's scenario: base + set + the point's values, with the sweep's trials and seed.
sim::Scenario pointScenario(const SweepSpec& spec, int index);

struct OutageFigure {
  double start_s = 0.0, duration_s = 0.0;
  double end_p50_m = 0.0, end_p95_m = 0.0, end_max_m = 0.0;  // horizontal drift at the outage end
};

// One point's figures (for one estimator). Plain data: a rank can send it as JSON (rowJson).
struct SweepRow {
  int index = 0;
  std::vector<std::string> value_text;
  std::vector<double> value_number;
  int trials = 0;
  std::uint64_t seed = 0;
  int state_dof = 0;                 // NEES dof of the whole state (15 or 9)
  double anees_mean = 0.0;           // mean over epochs of the whole-state ANEES
  double anees_inside = 0.0;         // fraction of epochs with ANEES inside its 95 % bounds
  std::int64_t anees_epochs = 0;
  double anis_mean = 0.0;            // mean over epochs of the ANIS (per-update dof 6)
  double anis_inside = 0.0;
  std::int64_t anis_epochs = 0;
  double min_fraction_anees = 0.0;   // the rule's thresholds for this point (they depend on the epoch counts)
  double min_fraction_anis = 0.0;
  // Trial-mean consistency over the whole run (analysis/trial_consistency.hpp): NEES / dof and
  // NIS / dof with their standard errors; worst_window: the window whose whole-state ratio is
  // furthest from 1, with that ratio.
  double nees_trial_mean = 0.0, nees_trial_mean_se = 0.0;
  double nis_trial_mean = 0.0, nis_trial_mean_se = 0.0;
  // The blocks' whole-run ratios, in analysis::NeesGroup order after the state (position, velocity,
  // attitude, gyro, accel; NaN where the estimator has no such block).
  std::array<double, 5> block_trial_mean{};
  std::string worst_window;
  double worst_window_ratio = 0.0;
  bool trial_mean_consistent = false;  // the TrialMeanRule's test (false when the rule has none)
  int warnings = 0;                    // warnings of the point's run (runWarnings)
  bool consistent = false;
  double rms_h_m = 0.0;              // RMS horizontal error over all trials and epochs
  std::vector<OutageFigure> outages;  // scenario order
  double score_m = 0.0;              // end P95 of the longest outage: what the recommendation minimises
  double wall_s = 0.0;               // machine-dependent
};

// Runs point i. `threads` OpenMP threads for its trials; `fault_q_scale` is the test-only fault.
SweepRow evaluatePoint(const SweepSpec& spec, int index, int threads, double fault_q_scale = 1.0);

// Every point, in point order, on rank 0; spread over the MPI ranks of the run (point i on rank
// i mod R, mc/cluster.hpp), or all here in one process. `on_row` (rank 0) sees each row as it
// arrives. Worker ranks return no rows.
std::vector<SweepRow> runSweepPoints(const SweepSpec& spec, int threads,
                                     const std::function<void(const SweepRow&, std::size_t done)>& on_row);
// A row as bytes for an MPI message, and back.
std::vector<char> encodeRow(const SweepRow& row);
SweepRow decodeRow(const std::vector<char>& bytes);

// The recommended point: consistent, lowest score_m (ties: lowest index). nullopt if none is.
std::optional<int> recommend(const std::vector<SweepRow>& rows);

nlohmann::json rowJson(const SweepSpec& spec, const SweepRow& row);
std::vector<std::string> sweepCsvColumns(const SweepSpec& spec, std::size_t outages);

struct SweepOutput {
  std::filesystem::path dir;
  std::optional<int> recommended;
  std::string report;  // text table + recommendation for stdout
};

// Writes DIR/sweep.csv and DIR/sweep.json atomically (csv first; sweep.json, with the run id and
// the manifest, says it completed) into a result directory the caller holds (locked before the
// points ran, study/result_dir.hpp).
SweepOutput writeSweep(const SweepSpec& spec, const std::vector<SweepRow>& rows, ResultDir& dir);
// The same, locking and clearing DIR itself.
SweepOutput writeSweep(const SweepSpec& spec, const std::vector<SweepRow>& rows, const std::filesystem::path& dir);

}  // namespace study
