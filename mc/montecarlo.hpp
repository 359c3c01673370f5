// The Monte Carlo engine: N seeded trials of one scenario on OpenMP, streamed into statistics.
//
// Trials run in blocks: a block of trials runs in parallel (dynamic schedule), each trial keeping
// its own output-epoch records; then the block's records are folded into the accumulators in trial
// order. The fold order is fixed, so every sum and every statistic is bit-identical for any
// thread count, and memory is bounded by the block, not by N (analysis/consistency.hpp).
//
// Across MPI ranks (mc/cluster.hpp) the blocks go round-robin to the ranks; each worker rank sends
// its blocks' records to rank 0, which folds every block in trial order as above. The statistics
// are therefore the same bytes for any number of ranks and threads, and only rank 0 holds them.
//
// Trial k draws every random number from streams keyed by (seed, k, source) (sim/random.hpp), so
// its data is the same whatever else runs, and `insmc trial --trial K` reproduces it alone.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "analysis/consistency.hpp"
#include "analysis/trial_consistency.hpp"
#include "mc/trial.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace mc {

struct RunOptions {
  int trials = 100;
  int threads = 1;
  TrialOptions trial;
  int block = 0;  // trials per parallel block; 0: 4 per thread
  // Output epochs [s from the scenario start] at which each trial row records the horizontal error
  // (TrialEstimatorRow::probe_h_err_m), for per-trial statistics at chosen times (insmc gate).
  std::vector<double> probe_times;
  // The trial-mean consistency windows (analysis/trial_consistency.hpp) close this long after each
  // outage ends [s].
  double after_outage_window_s = 40.0;
  // Run every trial in this process even in an MPI run (a sweep hands whole points to ranks).
  bool local_only = false;
  // Called after each folded block with the number of trials done (from the calling thread).
  std::function<void(int done, int total)> progress;
};

// One trial's row of trials.csv, per estimator.
inline constexpr double kHeadingSettleDeg = 3.0;
inline constexpr double kHeadingSettleHoldS = 10.0;

struct TrialEstimatorRow {
  double end_h_err_m = analysis::kNaN;   // horizontal error at the last output epoch
  double end_v_err_m = analysis::kNaN;   // vertical error (signed) at the last output epoch
  double rms_h_err_m = analysis::kNaN;   // RMS of the horizontal error over the output epochs
  double mean_nees = analysis::kNaN;     // mean whole-state NEES over the output epochs
  // The largest |up attitude error| / its sigma over the output epochs (the square root of the
  // heading NEES); NaN if the estimator has none or any epoch's was not finite.
  double max_heading_z = analysis::kNaN;
  // Heading convergence: the time from the filters' start to the first output epoch from which
  // the |up attitude error| stays within kHeadingSettleDeg for kHeadingSettleHoldS (+inf: never;
  // NaN: no attitude, or a non-finite error before it converged).
  double heading_settle_s = analysis::kNaN;
  std::vector<double> outage_end_h_err_m;  // horizontal error at the end of each outage window
  std::vector<double> probe_h_err_m;       // horizontal error at each RunOptions::probe_times (NaN: no epoch there)
  // The trial's NEES / NIS sums per consistency window (analysis/trial_consistency.hpp), in the
  // order of consistencyWindows(scenario outages, RunOptions::after_outage_window_s).
  std::vector<analysis::TrialWindowValues> windows;
  // Output epochs whose estimate or covariance held a non-finite value: their records carry NaN,
  // which the statistics cannot use; counted so that no statistic skips them silently.
  std::int64_t nonfinite_epochs = 0;
  std::int64_t covariance_repairs = 0;  // nav::CovarianceHealth::repairs() of the trial's filter
  std::int64_t fix_time_rejections = 0;  // fixes refused for their time of validity (TrialRun)
  // The estimator's yaw bank (TrialRun::yaw_bank): whether it has one, when it resolved after the
  // start [s] (+inf: never; NaN: no bank) and whether it reset the heading.
  bool yaw_bank = false;
  double yaw_bank_resolved_s = analysis::kNaN;
  bool yaw_bank_reset = false;
  // The stop detector against the truth (estimators with one): output epochs where the car stood
  // (true speed below 1 mm/s) and the last window said stationary or moving, and epochs where it
  // moved and the window said stationary (false stops; they can zero a velocity that is not zero).
  std::int64_t stop_detected = 0, stop_missed = 0, stop_false = 0;
  std::int64_t nhc_rejections = 0, zupt_refusals = 0;  // TrialRun's, this trial's
  // Odometer readings the filter did not apply (TrialRun::odometer_rejections) and those the
  // sensor lost (its dropout; counted for the estimators that read the odometer).
  std::int64_t odometer_rejections = 0, odometer_dropouts = 0;
  nav::NavState end_estimate;            // for the paper's Table 1
};

struct TrialRow {
  int trial = 0;
  std::uint64_t seed = 0;
  bool started = false;             // the filters started (mc::TrialRun); a trial that did not has NaN rows
  double start_t = analysis::kNaN;  // [s]
  std::string not_started_reason;
  std::vector<TrialEstimatorRow> estimators;
};

struct EstimatorResult {
  EstimatorSpec spec;
  analysis::EpochStatistics epochs;
  analysis::OutageStatistics outages;
  analysis::TrialMeanStatistics trial_means;  // per window: the whole run, each outage, after each
  std::int64_t nonfinite_epochs = 0;  // summed over the trials (TrialEstimatorRow::nonfinite_epochs)
  std::int64_t covariance_repairs = 0;  // summed over the trials
  std::int64_t trials_with_repairs = 0;
  std::int64_t fix_time_rejections = 0;  // summed over the trials
  std::int64_t stop_detected = 0, stop_missed = 0, stop_false = 0;  // summed over the trials (TrialEstimatorRow)
  std::int64_t nhc_rejections = 0, zupt_refusals = 0;               // summed over the trials
  std::int64_t odometer_rejections = 0, odometer_dropouts = 0;      // summed over the trials
  // TrialEstimatorRow::heading_settle_s and max_heading_z of every started trial, in trial order
  // (NaN and +inf kept; tallyHeadingZ counts the latter).
  std::vector<double> heading_settle_s{};
  std::vector<double> heading_z{};
  // Yaw bank (trials that started, estimators with one): trials, resolved, heading reset, and the
  // resolution times (+inf: never) in trial order.
  std::int64_t trials_yaw_bank = 0, trials_yaw_bank_resolved = 0, trials_yaw_bank_reset = 0;
  std::vector<double> yaw_bank_resolved_s{};
};

struct MonteCarloResult {
  std::vector<EstimatorResult> estimators;
  int trials = 0;
  int threads = 0;
  int ranks = 1;      // processes the trials ran on
  bool root = true;   // false on MPI worker ranks: they hold no statistics and write nothing
  std::uint64_t seed = 0;
  std::size_t imu_epochs = 0;  // IMU epochs run, summed over trials
  int trials_not_started = 0;  // trials whose filters never started
  int first_not_started = -1;  // the first such trial, and why
  std::string first_not_started_reason;
  double wall_s = 0.0;         // wall time of the trials [s]
  double cpu_s = 0.0;          // thread time summed over trials [s]
  nav::NavState truth_start, truth_end;
};

// The trials' largest |heading error| / sigma (EstimatorResult::heading_z) against a bound: how
// many trials have a finite one, how many of those exceed the bound, how many are NaN, and the
// largest (NaN when none is finite).
struct HeadingZTally {
  std::int64_t trials = 0, beyond = 0, nan = 0;
  double max = analysis::kNaN;
};
HeadingZTally tallyHeadingZ(const std::vector<double>& heading_z, double bound);

// The scenario's GPS outages as analysis spans (the windows of the outage and trial-mean statistics).
std::vector<analysis::OutageSpan> outageSpans(const sim::Scenario& sc);

// The analysis records of one trial epoch (errors, sigmas, NEES, NIS).
analysis::EpochRecord toRecord(const TrialEpoch& ep, std::int64_t trial);

// Runs the trials. `on_trial` receives each trial's row in trial order (for trials.csv), on rank 0
// only. A failed trial ends the run with std::runtime_error naming the trial (and its rank).
MonteCarloResult runMonteCarlo(const sim::Scenario& sc, const sim::Trajectory& truth, const RunOptions& opt,
                               const std::function<void(const TrialRow&)>& on_trial);

}  // namespace mc
