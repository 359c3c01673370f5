// Trial-mean consistency: a test of a filter's NEES and NIS whose power grows with the number of
// trials, for regression gates and sweeps.
//
// Why not the per-epoch ANEES band alone. The fraction of epochs whose ANEES lies inside its 95 %
// chi-square band (analysis/consistency.hpp) is a weak test: neighbouring epochs' NEES are
// correlated over tens of seconds, so the fraction scatters like a binomial of ~25 epochs, and a
// filter whose covariance is 20-40 % off still passes. The statistic here uses every epoch of
// every trial and stays valid under that correlation.
//
// The statistic. For trial i and a time window W (the whole run, one outage, the seconds after GPS
// returns), the trial's normalised time average is
//   r_i = sum_{k in W} nees_ik / sum_{k in W} dof_ik
// (for the NEES of one group dof is constant, so r_i is the time-averaged NEES over its dof; for
// the NIS, fixes of 6 and 3 rows mix, and the ratio of sums weighs them by their dof). A
// consistent filter has E[nees_ik] = dof_ik at every epoch, so E[r_i] = 1 exactly, whatever the
// correlation between epochs. Trials are independent (their own random streams), so the r_i are
// i.i.d. and their mean M over N trials has the standard error s / sqrt(N), with s the
// trial-to-trial standard deviation: the spread of the data itself measures the effect of the
// correlation, which no chi-square dof count N x epochs x dof / (correlation length) could without
// knowing that length. But s is also what a diverging trial inflates: a few trials with NEES 1e6
// would widen the band until a grossly inconsistent filter passed. Under H0 the spread has a hard
// upper limit whatever the correlation: each NEES value has variance 2 dof, and the variance of an
// average of correlated values is at most the largest single variance (Cauchy-Schwarz), so
// sd(r_i) <= sqrt(2 / dof_min). The test therefore uses s* = min(s, sqrt(2 / dof_min)): when s is
// below the limit it is the ordinary t test; when it is above, the limit is itself at least the
// true sd under H0, so the test stays conservative there while a diverging filter fails by far.
// The test of H0: E[r] = 1 is Student's t with N - 1 dof:
//   t = (M - 1) / (s* / sqrt(N)),  consistent at level alpha when |t| <= t_{1 - alpha/2, N-1}
// (two-sided: a filter too pessimistic, M < 1, fails as surely as an optimistic one). The
// per-trial averages over hundreds of epochs are near Gaussian, and with N >= 30 the t test holds
// to well within its level (central limit theorem); `interval` gives the band [lower, upper]
// that M must lie in. A gate that makes m such tests sets alpha = family_alpha / m (Bonferroni).
//
// Determinism and memory: each trial's sums are made on its own (TrialWindowSums, in the trial's
// thread) and folded in increasing trial index, so every result is bit-identical for any thread or
// rank count; the storage is a fixed number of sums per (window, group), independent of the
// number of trials and epochs.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "analysis/consistency.hpp"

namespace analysis {

// A window of record times [start, end) [s] with a name for reports ("all", "outage0", "after0").
struct TimeWindow {
  std::string name;
  double start = 0.0;
  double end = 0.0;
};

// The windows of a run with the given outages: "all" (every epoch), then per outage i "outage<i>"
// (its span) and "after<i>" (the `after_s` seconds after GPS returns, clipped at the next outage's
// start; omitted when that leaves nothing).
std::vector<TimeWindow> consistencyWindows(const std::vector<OutageSpan>& outages, double after_s = 40.0);

// Index of the NIS beside the NEES groups in the per-window statistics.
inline constexpr std::size_t kNisGroup = kNeesGroups;
inline constexpr std::size_t kTrialMeanGroups = kNeesGroups + 1;
const char* trialMeanGroupName(std::size_t g);  // the NeesGroup names, then "nis"

// One trial's sums in one (window, group): r_i = value_sum / dof_sum.
struct TrialWindowValue {
  double value_sum = 0.0;
  std::int64_t dof_sum = 0;
  std::int64_t values = 0;
  std::int64_t failed = 0;  // NEES solves that failed (dof > 0, no value): counted, never skipped silently
  std::int64_t dof_min = 0;  // smallest dof of a value (0: none)
  double ratio() const { return values > 0 ? value_sum / static_cast<double>(dof_sum) : kNaN; }
};
using TrialWindowValues = std::array<TrialWindowValue, kTrialMeanGroups>;

// The sums of one trial over every window: add its records in time order, then values().
class TrialWindowSums {
 public:
  explicit TrialWindowSums(const std::vector<TimeWindow>& windows);
  void add(const EpochRecord& r);
  const std::vector<TrialWindowValues>& values() const { return values_; }  // [window][group]

 private:
  const std::vector<TimeWindow>* windows_;
  std::vector<TrialWindowValues> values_;
};

// Result of one (window, group).
struct TrialMeanStats {
  std::int64_t trials = 0;       // trials with at least one value in the window
  std::int64_t values = 0;       // NEES / NIS values summed over those trials
  std::int64_t failed = 0;       // failed NEES solves, summed over every trial
  double mean_dof = kNaN;        // mean dof per value: mean_ratio x mean_dof is the time-averaged NEES
  double mean_ratio = kNaN;      // M, the mean over trials of r_i (1 for a consistent filter)
  double sd_ratio = kNaN;        // s, the trial-to-trial standard deviation of r_i
  double sd_limit = kNaN;        // sqrt(2 / dof_min): the largest sd(r_i) a consistent filter can have
  double standard_error = kNaN;  // min(s, sd_limit) / sqrt(N)
  double t = kNaN;               // (M - 1) / standard_error

  // The band [1 - c se, 1 + c se] with c = t_{1 - alpha/2, N - 1} (Boost.Math); empty (NaN) for N < 2.
  ChiSquareInterval interval(double alpha) const;
  // Two-sided p value of t (NaN for N < 2).
  double pValue() const;
  bool consistent(double alpha) const { return interval(alpha).contains(mean_ratio); }
  // With a practical tolerance: the largest |M - 1| that passes, tolerance + t_{1 - alpha/2, N-1} se
  // (NaN for N < 2), and whether M passes (no failed solve, N >= 2, |M - 1| <= reach).
  double reach(double tolerance, double alpha) const;
  bool consistentWithin(double tolerance, double alpha) const;
};

struct TrialMeanWindowSummary {
  TimeWindow window;
  std::array<TrialMeanStats, kTrialMeanGroups> groups{};
};

// The across-trial statistics, folded one trial at a time in increasing trial index (so every sum
// is bit-identical for any thread or rank count; the engine folds its trial rows in that order).
class TrialMeanStatistics {
 public:
  // Throws std::runtime_error for a window with end < start or a NaN bound.
  explicit TrialMeanStatistics(std::vector<TimeWindow> windows);

  // One trial's values (from a TrialWindowSums over the same windows; throws on a size mismatch).
  void addTrial(const std::vector<TrialWindowValues>& trial);

  std::vector<TrialMeanWindowSummary> summary() const;
  const std::vector<TimeWindow>& windows() const { return windows_; }

 private:
  struct Across {  // the ratio's mean and squared deviations by Welford's update
    std::int64_t trials = 0, values = 0, failed = 0, dof_sum = 0, dof_min = 0;
    double mean = 0.0, m2 = 0.0;
  };
  std::vector<TimeWindow> windows_;
  std::vector<std::array<Across, kTrialMeanGroups>> across_;
};

}  // namespace analysis
