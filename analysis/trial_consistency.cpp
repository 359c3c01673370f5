#include "analysis/trial_consistency.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <boost/math/distributions/students_t.hpp>

namespace analysis {

std::vector<TimeWindow> consistencyWindows(const std::vector<OutageSpan>& outages, double after_s) {
  std::vector<TimeWindow> w = {{"all", -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()}};
  for (std::size_t i = 0; i < outages.size(); ++i) {
    const OutageSpan& o = outages[i];
    const double back = o.start + o.duration;
    w.push_back({"outage" + std::to_string(i), o.start, back});
    double end = back + after_s;
    if (i + 1 < outages.size()) end = std::min(end, outages[i + 1].start);
    if (end > back) w.push_back({"after" + std::to_string(i), back, end});
  }
  return w;
}

const char* trialMeanGroupName(std::size_t g) {
  return g < kNeesGroups ? toString(static_cast<NeesGroup>(g)) : "nis";
}

ChiSquareInterval TrialMeanStats::interval(double alpha) const {
  if (trials < 2 || !std::isfinite(standard_error) || !(alpha > 0.0 && alpha < 1.0)) return {};
  const boost::math::students_t dist(static_cast<double>(trials - 1));
  const double c = boost::math::quantile(boost::math::complement(dist, alpha / 2.0));
  return {1.0 - c * standard_error, 1.0 + c * standard_error};
}

double TrialMeanStats::reach(double tolerance, double alpha) const {
  const ChiSquareInterval band = interval(alpha);
  return std::isfinite(band.upper) ? tolerance + (band.upper - 1.0) : kNaN;
}

bool TrialMeanStats::consistentWithin(double tolerance, double alpha) const {
  const double r = reach(tolerance, alpha);
  return failed == 0 && std::isfinite(r) && std::abs(mean_ratio - 1.0) <= r;
}

double TrialMeanStats::pValue() const {
  if (trials < 2 || !std::isfinite(t)) return std::isinf(t) ? 0.0 : kNaN;
  const boost::math::students_t dist(static_cast<double>(trials - 1));
  return 2.0 * boost::math::cdf(boost::math::complement(dist, std::abs(t)));
}

TrialWindowSums::TrialWindowSums(const std::vector<TimeWindow>& windows)
    : windows_(&windows), values_(windows.size()) {}

void TrialWindowSums::add(const EpochRecord& r) {
  const std::vector<TimeWindow>& ws = *windows_;
  for (std::size_t w = 0; w < ws.size(); ++w) {
    if (!(r.t >= ws[w].start && r.t < ws[w].end)) continue;
    for (std::size_t g = 0; g < kTrialMeanGroups; ++g) {
      const ChiSquareValue& v = g < kNeesGroups ? r.nees[g] : r.nis;
      if (!v.present()) continue;
      TrialWindowValue& x = values_[w][g];
      if (!std::isfinite(v.value)) {
        ++x.failed;
        continue;
      }
      x.value_sum += v.value;
      x.dof_sum += v.dof;
      x.dof_min = x.values == 0 ? v.dof : std::min<std::int64_t>(x.dof_min, v.dof);
      ++x.values;
    }
  }
}

TrialMeanStatistics::TrialMeanStatistics(std::vector<TimeWindow> windows) : windows_(std::move(windows)) {
  for (const TimeWindow& w : windows_)
    if (std::isnan(w.start) || std::isnan(w.end) || w.end < w.start)
      throw std::runtime_error("TrialMeanStatistics: window '" + w.name + "' must have start <= end");
  across_.assign(windows_.size(), {});
}

void TrialMeanStatistics::addTrial(const std::vector<TrialWindowValues>& trial) {
  if (trial.size() != windows_.size())
    throw std::runtime_error("TrialMeanStatistics::addTrial: " + std::to_string(trial.size()) + " windows, expected " +
                             std::to_string(windows_.size()));
  for (std::size_t w = 0; w < windows_.size(); ++w)
    for (std::size_t g = 0; g < kTrialMeanGroups; ++g) {
      const TrialWindowValue& r = trial[w][g];
      Across& a = across_[w][g];
      a.failed += r.failed;
      if (r.values == 0) continue;
      const double ratio = r.ratio();
      a.dof_min = a.trials == 0 ? r.dof_min : std::min(a.dof_min, r.dof_min);
      ++a.trials;
      a.values += r.values;
      a.dof_sum += r.dof_sum;
      const double d = ratio - a.mean;
      a.mean += d / static_cast<double>(a.trials);
      a.m2 += d * (ratio - a.mean);
    }
}

std::vector<TrialMeanWindowSummary> TrialMeanStatistics::summary() const {
  std::vector<TrialMeanWindowSummary> out(windows_.size());
  for (std::size_t w = 0; w < windows_.size(); ++w) {
    out[w].window = windows_[w];
    for (std::size_t g = 0; g < kTrialMeanGroups; ++g) {
      const Across& a = across_[w][g];
      TrialMeanStats& s = out[w].groups[g];
      s.trials = a.trials;
      s.values = a.values;
      s.failed = a.failed;
      if (a.trials == 0) continue;
      const double n = static_cast<double>(a.trials);
      s.mean_dof = static_cast<double>(a.dof_sum) / static_cast<double>(a.values);
      s.mean_ratio = a.mean;
      if (a.trials < 2) continue;
      s.sd_ratio = std::sqrt(a.m2 / (n - 1.0));
      s.sd_limit = std::sqrt(2.0 / static_cast<double>(a.dof_min));
      s.standard_error = std::min(s.sd_ratio, s.sd_limit) / std::sqrt(n);
      s.t = s.standard_error > 0.0 ? (s.mean_ratio - 1.0) / s.standard_error
                                   : (s.mean_ratio == 1.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), s.mean_ratio - 1.0));
    }
  }
  return out;
}

}  // namespace analysis
