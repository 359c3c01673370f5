// Statistical regression gates (`insmc gate GATES.yaml`): checks that fail on a real regression of
// the filter and not on Monte Carlo noise.
//
// A gates file lists checks; each runs one scenario's Monte Carlo (trials, seed, one estimator) and
// asserts on it:
//   anees_inside_min / anis_inside_min: whole-state ANEES and ANIS inside their 95 % chi-square
//     bounds (Bar-Shalom et al. 2001, sec. 5.4) on at least this fraction of epochs ('binomial':
//     the binomial 2.5 % limit of study/sweep.hpp, with anees_effective_epochs as the ANEES's n);
//     anees_groups: the NEES groups that ANEES check applies to, each on its own (default
//     [state]; for example [position, velocity, attitude]);
//   rms_sigma_tolerance: the horizontal RMS (mean over epochs of the across-trial RMS) within
//     this fraction of the filter's mean sigma (the same mean of its RMS sigma), |RMS / sigma - 1|;
//   outage_p95: horizontal drift at `at_s` into an outage, the upper end of a percentile-bootstrap
//     95 % confidence interval of its P95 over the trials below max_m (B resamples of the per-trial
//     values, std::mt19937_64 with a fixed seed: deterministic);
//   trial_mean_nees / trial_mean_nis: the mean over trials of each trial's time-averaged NEES (per
//     window: the whole run, each outage, the `after_outage_s` after GPS returns) and NIS, over
//     its dof, against 1 (analysis/trial_consistency.hpp): it fails when the ratio is, with
//     confidence, further than `tolerance` from 1, i.e. (|M - 1| - tolerance) / se > t_{1 - a/2, N - 1}
//     with a = family_alpha / m over the check's m such tests (Bonferroni). Its power grows with
//     the trials, unlike the inside fractions;
//   rms_h_max_m: RMS horizontal error over all trials and epochs below a bound;
//   heading_converged: {within_s, min_fraction}: the fraction of started trials whose heading
//     converged (mc::TrialEstimatorRow::heading_settle_s: within 3 deg for 10 s) no later than
//     within_s after the start, at least min_fraction (a requirement's own figure, for example the
//     99 % of issue 15; a NaN settle time counts as not converged and is named in the detail);
//   heading_z_max: Z: no started trial's largest |heading error| / sigma
//     (mc::TrialEstimatorRow::max_heading_z) above Z (issue 15 asks 5); a trial whose heading z is
//     NaN (a non-finite heading or sigma) fails it and is counted in the detail;
//   baseline: no significant worsening against a committed baseline (results/baselines/*.json), by
//     a one-sided paired t test (boost::math::students_t) on the per-trial differences current minus
//     baseline, paired by trial index on the same seed, against a practical margin:
//     H0: mean difference <= margin_pct % of the baseline mean; the check fails when p < alpha.
//     Identical code gives identical trials, so the differences are exactly zero unless the filter
//     changed; a change smaller than the margin does not fail however many trials show it. With a
//     trial_mean assertion the baseline also holds each trial's NEES / NIS ratio of every window it
//     tests, and those are tested two-sided (a covariance that grew is as much a change of the
//     filter's consistency as one that shrank): H0: |mean difference| <= margin;
//   run health: every check also fails when its run carried warnings (study/run.hpp runWarnings:
//     trials whose filters never started, non-finite estimates, failed NEES solves).
//
// Units: SI (m, s); the YAML keys carry their units. Errors in the file: sim::ScenarioError
// "FILE:LINE: key '...': message" (exit 2).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "study/sweep.hpp"

namespace study {

struct OutageAssertion {
  int outage = 0;       // window index in the scenario's gps.outages
  double at_s = 0.0;    // seconds into the outage (clipped to its last epoch without GPS)
  double max_m = 0.0;   // bound on the bootstrap upper end of the P95
  int line = 0;
};

// trial_mean_nees: {windows: [all, outage0, after0, ...] or 'every', groups: [state, ...], tolerance}
// trial_mean_nis: {tolerance} (the "all" window).
struct TrialMeanAssertion {
  std::vector<std::string> windows;  // names from analysis::consistencyWindows; empty: every window
  std::vector<std::size_t> groups;   // analysis trial-mean group indices (NeesGroup, or kNisGroup)
  double tolerance = 0.0;            // |E[ratio] - 1| allowed before the filter counts as inconsistent
  int line = 0;
};

struct BaselineAssertion {
  std::filesystem::path file;
  double margin_pct = 5.0;
  double alpha = 0.01;
  int line = 0;
};

struct GateCheck {
  std::string name;
  std::filesystem::path scenario;
  std::vector<KeyOverride> overrides;  // `set:`, plus the estimator list reduced to `estimator`
  std::optional<int> trials;
  std::optional<std::uint64_t> seed;
  std::string estimator;
  std::optional<double> anees_inside_min, anis_inside_min;  // NaN: the binomial limit
  std::optional<std::int64_t> anees_effective_epochs;        // n of the ANEES binomial limit (sweep.hpp)
  std::vector<std::size_t> anees_groups;                     // analysis::NeesGroup indices; empty: state
  std::optional<double> rms_sigma_tolerance;                 // |mean RMS_h / mean sigma_h - 1| bound
  std::vector<OutageAssertion> outage_p95;
  std::optional<TrialMeanAssertion> trial_mean_nees, trial_mean_nis;
  double family_alpha = 0.05;    // over the check's trial-mean tests, Bonferroni
  double after_outage_s = 40.0;  // length of the window after each outage [s]
  std::optional<double> rms_h_max_m;
  struct HeadingConverged {
    double within_s = 0.0, min_fraction = 0.0;
  };
  std::optional<HeadingConverged> heading_converged;
  std::optional<double> heading_z_max;
  std::optional<BaselineAssertion> baseline;
  int line = 0;
};

struct GateSpec {
  std::string name;
  std::filesystem::path file;
  int bootstrap_resamples = 2000;
  std::uint64_t bootstrap_seed = 20261214;
  std::vector<GateCheck> checks;
};

GateSpec loadGates(const std::filesystem::path& file);

struct GateOptions {
  int threads = 1;
  bool update_baseline = false;
  // TEST ONLY (hidden flag --test-fault-q-scale): multiplies the filter's velocity and attitude
  // process noise (mc::TrialOptions::fault_q_scale) so tests can prove the gates catch a fault.
  double fault_q_scale = 1.0;
};

// One line of the table.
struct AssertionResult {
  std::string check, assertion;
  double figure = 0.0, bound = 0.0;
  std::string unit;
  bool pass = false;
  std::string detail;  // how the figure was obtained (t, p, CI, ...)
};

// ---- Statistics (exposed for the tests) ----

// Percentile-bootstrap two-sided `level` interval of the type-7 P`p` of `values` (finite values
// only) from `resamples` resamples drawn with std::mt19937_64(seed).
struct BootstrapInterval {
  double estimate = 0.0, lower = 0.0, upper = 0.0;
  std::size_t n = 0;
};
BootstrapInterval bootstrapPercentile(const std::vector<double>& values, double p, int resamples, std::uint64_t seed,
                                      double level = 0.95);

// One-sided paired t test of H0: mean(current - baseline) <= margin (an absolute margin).
struct PairedTest {
  std::size_t n = 0;
  double mean_diff = 0.0, sd_diff = 0.0, margin = 0.0;
  double t = 0.0, p = 1.0;  // p: probability under H0 (at the margin) of a t this large
  std::size_t unpaired = 0;  // pairs with a value on one side only (a lost figure): the gate fails on them
};
PairedTest pairedWorseningTest(const std::vector<double>& current, const std::vector<double>& baseline, double margin);
// Two-sided: H0: |mean(current - baseline)| <= margin; t = (|mean| - margin) / (sd / sqrt(n)), p one-sided
// on that excess.
PairedTest pairedChangeTest(const std::vector<double>& current, const std::vector<double>& baseline, double margin);

// ---- The run ----

struct GateOutput {
  std::vector<AssertionResult> results;
  bool passed = false;
  std::vector<std::filesystem::path> baselines_written;
  nlohmann::json json;
  std::string table;
};

// Runs every check; writes gate.json into out_dir (atomic, the directory locked and its previous
// gate.json removed first: study/result_dir.hpp) and, with update_baseline, the baselines.
GateOutput runGates(const GateSpec& spec, const GateOptions& opt, const std::filesystem::path& out_dir);

}  // namespace study
