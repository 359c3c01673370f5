#include "study/gate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include <boost/math/distributions/students_t.hpp>
#include <yaml-cpp/yaml.h>

#include "analysis/consistency.hpp"
#include "analysis/trial_consistency.hpp"
#include "study/files.hpp"
#include "study/result_dir.hpp"
#include "study/run.hpp"
#include "mc/montecarlo.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace study {

namespace fs = std::filesystem;
using sim::yamlio::MapReader;
using sim::yamlio::Range;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kBaselineFormat = "insmc-gate-baseline-1";

std::string fmtFixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string fmtG(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// A fraction key: a number in (0, 1] or 'binomial' (returned as NaN).
std::optional<double> fractionKey(MapReader& m, const std::string& key) {
  if (!m.has(key)) return std::nullopt;
  const YAML::Node v = m.take(key);
  if (v.IsScalar() && v.Scalar() == "binomial") return kNaN;
  try {
    const double x = v.as<double>();
    if (x > 0.0 && x <= 1.0) return x;
  } catch (const YAML::Exception&) {
  }
  m.fail(key, "must be 'binomial' or a fraction in (0, 1]");
}

GateCheck readCheck(const MapReader::Item& item, const std::string& file, const fs::path& dir) {
  MapReader m(item.node, file, item.path, item.line);
  GateCheck c;
  c.line = item.line;
  const auto name = m.string("name");
  if (!name) m.failMissing("name");
  c.name = *name;
  const auto sc = m.string("scenario");
  if (!sc) m.failMissing("scenario");
  c.scenario = (dir / *sc).lexically_normal();
  if (!fs::exists(c.scenario)) m.fail("scenario", "no such scenario file: " + c.scenario.string());
  if (auto n = m.integer("trials", 2, 10'000'000)) c.trials = static_cast<int>(*n);
  c.seed = m.unsignedInteger("seed");
  const auto est = m.string("estimator");
  if (!est) m.failMissing("estimator");
  c.estimator = *est;
  const auto& names = sim::estimatorNames();
  if (std::find(names.begin(), names.end(), c.estimator) == names.end()) m.fail("estimator", "unknown estimator '" + c.estimator + "'");
  if (m.has("set")) {
    const int line = m.keyLine("set");
    const YAML::Node set = m.take("set");
    if (!set.IsMap()) sim::yamlio::fail(file, line, m.keyPath("set"), "expected a mapping of scenario key -> value");
    for (auto it = set.begin(); it != set.end(); ++it) {
      KeyOverride o;
      o.key = m.keyPath("set") + "." + it->first.Scalar();
      o.paths = {it->first.Scalar()};
      o.value = it->second;
      o.file = file;
      o.line = it->first.Mark().line + 1;
      c.overrides.push_back(o);
    }
  }
  // One estimator is all a check reads; the others would only cost time (their data is the same).
  KeyOverride only;
  only.key = m.keyPath("estimator");
  only.paths = {"filter.estimators"};
  only.value = YAML::Load("[" + c.estimator + "]");
  only.file = file;
  only.line = m.keyLine("estimator");
  c.overrides.push_back(only);

  c.anees_inside_min = fractionKey(m, "anees_inside_min");
  c.anis_inside_min = fractionKey(m, "anis_inside_min");
  c.anees_effective_epochs = m.integer("anees_effective_epochs", 1, 100'000'000);
  if (m.has("anees_groups")) {
    const int line = m.keyLine("anees_groups");
    const YAML::Node g = m.take("anees_groups");
    if (!g.IsSequence() || g.size() == 0)
      sim::yamlio::fail(file, line, m.keyPath("anees_groups"), "must be a list of NEES groups (state, position, ...)");
    for (const auto& x : g) {
      const std::string group = x.as<std::string>();
      std::size_t k = 0;
      while (k < analysis::kNeesGroups && group != analysis::toString(static_cast<analysis::NeesGroup>(k))) ++k;
      if (k == analysis::kNeesGroups)
        sim::yamlio::fail(file, line, m.keyPath("anees_groups"), "unknown NEES group '" + group + "'");
      c.anees_groups.push_back(k);
    }
    if (!c.anees_inside_min)
      sim::yamlio::fail(file, line, m.keyPath("anees_groups"), "applies to anees_inside_min, which is not set");
  }
  c.rms_sigma_tolerance = m.number("rms_sigma_tolerance", Range::open(0.0, 1.0));
  if (auto x = m.number("family_alpha", Range::open(0.0, 0.5))) c.family_alpha = *x;
  if (auto x = m.number("after_outage_s", Range::positive())) c.after_outage_s = *x;
  if (auto t = m.map("trial_mean_nees")) {
    TrialMeanAssertion a;
    a.line = t->line();
    if (t->has("windows")) {
      const int line = t->keyLine("windows");
      const YAML::Node w = t->take("windows");
      if (w.IsScalar() && w.Scalar() == "every") {
        // empty: every window of the run
      } else if (w.IsSequence() && w.size() > 0) {
        for (const auto& x : w) a.windows.push_back(x.as<std::string>());
      } else {
        sim::yamlio::fail(file, line, t->keyPath("windows"), "must be 'every' or a list of window names (all, outage<i>, after<i>)");
      }
    }
    if (t->has("groups")) {
      const int line = t->keyLine("groups");
      const YAML::Node g = t->take("groups");
      if (!g.IsSequence() || g.size() == 0)
        sim::yamlio::fail(file, line, t->keyPath("groups"), "must be a list of NEES groups (state, position, velocity, attitude, gyro, accel, gps_error, "
                          "gyro_scale, accel_scale, gyro_gsens, heading, gyro_misalign, accel_misalign, gyro_wander)");
      for (const auto& x : g) {
        const std::string group = x.as<std::string>();
        std::size_t k = 0;
        while (k < analysis::kNeesGroups && group != analysis::trialMeanGroupName(k)) ++k;
        if (k == analysis::kNeesGroups)
          sim::yamlio::fail(file, line, t->keyPath("groups"), "unknown NEES group '" + group +
                                                              "' (state, position, velocity, attitude, gyro, accel, gps_error, gyro_scale, "
                                                              "accel_scale, gyro_gsens, heading, gyro_misalign, accel_misalign, gyro_wander)");
        a.groups.push_back(k);
      }
    } else {
      a.groups = {analysis::index(analysis::NeesGroup::kState)};
    }
    a.tolerance = t->requiredNumber("tolerance", Range::closed(0.0, 1.0));
    t->finish();
    c.trial_mean_nees = a;
  }
  if (auto t = m.map("trial_mean_nis")) {
    TrialMeanAssertion a;
    a.line = t->line();
    a.windows = {"all"};
    a.groups = {analysis::kNisGroup};
    a.tolerance = t->requiredNumber("tolerance", Range::closed(0.0, 1.0));
    t->finish();
    c.trial_mean_nis = a;
  }
  c.rms_h_max_m = m.number("rms_h_max_m", Range::positive());
  if (auto h = m.map("heading_converged")) {
    GateCheck::HeadingConverged a;
    const auto w = h->number("within_s", Range::positive());
    if (!w) h->failMissing("within_s");
    const auto f = h->number("min_fraction", Range::closed(0.0, 1.0));
    if (!f) h->failMissing("min_fraction");
    a.within_s = *w;
    a.min_fraction = *f;
    h->finish();
    c.heading_converged = a;
  }
  c.heading_z_max = m.number("heading_z_max", Range::positive());
  if (auto list = m.list("outage_p95")) {
    for (const auto& it : *list) {
      MapReader o(it.node, file, it.path, it.line);
      OutageAssertion a;
      a.line = it.line;
      const auto w = o.integer("outage", 0, 1000);
      if (!w) o.failMissing("outage");
      a.outage = static_cast<int>(*w);
      a.at_s = o.requiredNumber("at_s", Range::positive());
      a.max_m = o.requiredNumber("max_m", Range::positive());
      o.finish();
      c.outage_p95.push_back(a);
    }
  }
  if (auto b = m.map("baseline")) {
    BaselineAssertion a;
    a.line = b->line();
    const auto f = b->string("file");
    if (!f) b->failMissing("file");
    a.file = (dir / *f).lexically_normal();
    if (auto x = b->number("margin_pct", Range::closed(0.0, 100.0))) a.margin_pct = *x;
    if (auto x = b->number("alpha", Range::open(0.0, 0.5))) a.alpha = *x;
    b->finish();
    c.baseline = a;
  }
  m.finish();
  if (!c.anees_inside_min && !c.anis_inside_min && c.outage_p95.empty() && !c.rms_h_max_m && !c.baseline &&
      !c.heading_converged && !c.heading_z_max &&
      !c.rms_sigma_tolerance &&
      !c.trial_mean_nees && !c.trial_mean_nis)
    sim::yamlio::fail(file, c.line, item.path, "a check needs at least one assertion");
  return c;
}

struct TrialValues {
  std::vector<int> trial;
  std::vector<std::uint64_t> seed;
  std::vector<double> rms_h;
  std::vector<std::vector<double>> outage_end;  // [window][trial]
};

// Horizontal error of the estimator (index 0: the check runs only it) at the given output epochs, per
// trial, from the same trials the engine ran (trial k's data depends only on (seed, k)).
nlohmann::json perTrialJson(const TrialValues& tv, const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (std::size_t k = 0; k < v.size(); ++k)
    a.push_back({{"trial", tv.trial[k]}, {"seed", tv.seed[k]}, {"value", jsonNumber(v[k])}});
  return a;
}

std::vector<double> finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (const double x : v)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

}  // namespace

GateSpec loadGates(const fs::path& file) {
  const std::string fname = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw sim::ScenarioError(fname + ": cannot open the gates file");
  std::ostringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    sim::yamlio::fail(fname, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  MapReader m(root, fname, "", std::max(1, root.Mark().line + 1));
  GateSpec g;
  g.file = file;
  g.name = file.stem().string();
  if (auto n = m.string("name")) g.name = *n;
  if (auto b = m.map("bootstrap")) {
    if (auto n = b->integer("resamples", 2000, 1'000'000)) g.bootstrap_resamples = static_cast<int>(*n);
    if (auto s = b->unsignedInteger("seed")) g.bootstrap_seed = *s;
    b->finish();
  }
  const auto checks = m.list("checks");
  if (!checks) m.failMissing("checks");
  if (checks->empty()) m.fail("checks", "needs at least one check");
  for (const auto& it : *checks) {
    g.checks.push_back(readCheck(it, fname, file.parent_path()));
    for (std::size_t j = 0; j + 1 < g.checks.size(); ++j)
      if (g.checks[j].name == g.checks.back().name) sim::yamlio::fail(fname, it.line, it.path + ".name", "duplicate check name");
  }
  m.finish();
  // Load every scenario now: a bad override is reported before anything runs.
  for (const GateCheck& c : g.checks) {
    const sim::Scenario sc = loadScenarioWithOverrides(c.scenario, c.overrides);
    if (c.trial_mean_nees) {
      const std::vector<analysis::TimeWindow> ws = analysis::consistencyWindows(mc::outageSpans(sc), c.after_outage_s);
      for (const std::string& w : c.trial_mean_nees->windows)
        if (std::none_of(ws.begin(), ws.end(), [&](const analysis::TimeWindow& x) { return x.name == w; })) {
          std::string have;
          for (const auto& x : ws) have += (have.empty() ? "" : ", ") + x.name;
          sim::yamlio::fail(fname, c.trial_mean_nees->line, c.name + ".trial_mean_nees.windows",
                            "no window '" + w + "' in this scenario (it has " + have + ")");
        }
    }
    for (const OutageAssertion& a : c.outage_p95)
      if (a.outage >= static_cast<int>(sc.gps.outages.size()))
        sim::yamlio::fail(fname, a.line, c.name + ".outage_p95.outage",
                          "the scenario has " + std::to_string(sc.gps.outages.size()) + " outages");
  }
  return g;
}

BootstrapInterval bootstrapPercentile(const std::vector<double>& values, double p, int resamples, std::uint64_t seed, double level) {
  const std::vector<double> v = finite(values);
  BootstrapInterval r;
  r.n = v.size();
  if (v.empty() || resamples < 1) {
    r.estimate = r.lower = r.upper = kNaN;
    return r;
  }
  r.estimate = analysis::percentile(v, p);
  // mt19937_64's output sequence is fixed by the standard (the distributions are not), and the
  // modulo bias of n / 2^64 is immaterial: the interval is the same on every platform.
  std::mt19937_64 rng(seed);
  std::vector<double> stats(static_cast<std::size_t>(resamples)), x(v.size());
  for (auto& s : stats) {
    for (auto& xi : x) xi = v[rng() % v.size()];
    s = analysis::percentile(x, p);
  }
  r.lower = analysis::percentile(stats, (1.0 - level) / 2.0);
  r.upper = analysis::percentile(stats, (1.0 + level) / 2.0);
  return r;
}

namespace {

// The paired differences current - baseline: their count, mean and sd; a pair where exactly one
// side has a value (a trial that lost or gained its figure) is counted, never silently dropped.
PairedTest pairedDifferences(const std::vector<double>& current, const std::vector<double>& baseline, double margin) {
  if (current.size() != baseline.size()) throw std::runtime_error("paired test: the samples differ in size");
  PairedTest t;
  t.margin = margin;
  std::vector<double> d;
  for (std::size_t i = 0; i < current.size(); ++i) {
    const bool a = std::isfinite(current[i]), b = std::isfinite(baseline[i]);
    if (a && b) d.push_back(current[i] - baseline[i]);
    else if (a != b) ++t.unpaired;
  }
  t.n = d.size();
  if (t.n < 2) throw std::runtime_error("paired test: fewer than 2 pairs");
  double s = 0.0;
  for (const double x : d) s += x;
  t.mean_diff = s / static_cast<double>(t.n);
  double ss = 0.0;
  for (const double x : d) ss += (x - t.mean_diff) * (x - t.mean_diff);
  t.sd_diff = std::sqrt(ss / static_cast<double>(t.n - 1));
  return t;
}

// One-sided test of the excess (beyond the margin) on the statistic `excess`.
void testExcess(PairedTest& t, double excess) {
  if (t.sd_diff == 0.0) {
    // Every pair moved by the same amount (identical code: by zero): no noise to test against.
    t.t = excess > 0 ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
    t.p = excess > 0 ? 0.0 : 1.0;
    return;
  }
  t.t = excess / (t.sd_diff / std::sqrt(static_cast<double>(t.n)));
  const boost::math::students_t dist(static_cast<double>(t.n - 1));
  t.p = boost::math::cdf(boost::math::complement(dist, t.t));
}

}  // namespace

PairedTest pairedWorseningTest(const std::vector<double>& current, const std::vector<double>& baseline, double margin) {
  PairedTest t = pairedDifferences(current, baseline, margin);
  testExcess(t, t.mean_diff - margin);
  return t;
}

PairedTest pairedChangeTest(const std::vector<double>& current, const std::vector<double>& baseline, double margin) {
  PairedTest t = pairedDifferences(current, baseline, margin);
  testExcess(t, std::abs(t.mean_diff) - margin);
  return t;
}

GateOutput runGates(const GateSpec& spec, const GateOptions& opt, const fs::path& out_dir) {
  // Locked, and the previous gate.json gone, before any check runs (study/result_dir.hpp).
  ResultDir rd(out_dir, "gate.json");
  rd.clean();
  GateOutput out;
  nlohmann::json jchecks = nlohmann::json::array();
  for (const GateCheck& c : spec.checks) {
    sim::Scenario sc = loadScenarioWithOverrides(c.scenario, c.overrides);
    if (c.trials) sc.trials = *c.trials;
    if (c.seed) sc.seed = *c.seed;
    const sim::Trajectory truth = sim::generateTruth(sc);
    const double dt = 1.0 / sc.filter.output_rate_hz;
    mc::RunOptions ro;
    ro.trials = sc.trials;
    ro.threads = opt.threads;
    ro.trial.output_dt = dt;
    ro.trial.fault_q_scale = opt.fault_q_scale;
    ro.after_outage_window_s = c.after_outage_s;
    // The trial-mean tests: (window, group) pairs, in assertion order.
    const std::vector<analysis::TimeWindow> windows = analysis::consistencyWindows(mc::outageSpans(sc), c.after_outage_s);
    struct TrialMeanTest {
      std::size_t window, group;
      double tolerance;
      std::string key;  // "trial_mean.<window>.<group>", also the baseline metric's name
    };
    std::vector<TrialMeanTest> tm_tests;
    for (const auto* a : {&c.trial_mean_nees, &c.trial_mean_nis}) {
      if (!*a) continue;
      for (std::size_t w = 0; w < windows.size(); ++w) {
        const bool listed = (*a)->windows.empty() ||
                            std::find((*a)->windows.begin(), (*a)->windows.end(), windows[w].name) != (*a)->windows.end();
        if (!listed) continue;
        for (const std::size_t g : (*a)->groups)
          tm_tests.push_back({w, g, (*a)->tolerance, "trial_mean." + windows[w].name + "." + analysis::trialMeanGroupName(g)});
      }
    }
    // Outage drift: the trial rows give the end of each window and the error at any probe time.
    std::vector<double> probe_t;
    std::vector<std::size_t> probe_of;  // per assertion: its probe index, or npos for the window end
    std::vector<std::vector<double>> outage_values(c.outage_p95.size());
    for (std::size_t a = 0; a < c.outage_p95.size(); ++a) {
      const OutageAssertion& oa = c.outage_p95[a];
      const sim::OutageWindow& w = sc.gps.outages[static_cast<std::size_t>(oa.outage)];
      const auto last = static_cast<std::int64_t>(std::ceil((w.start + w.duration) / dt - 1e-9)) - 1;
      const auto k = std::min(static_cast<std::int64_t>(std::floor((w.start + oa.at_s) / dt + 1e-9)), last);
      if (k == last) {
        probe_of.push_back(std::string::npos);
      } else {
        probe_of.push_back(probe_t.size());
        probe_t.push_back(static_cast<double>(k) * dt);
      }
    }
    ro.probe_times = probe_t;
    TrialValues tv;
    tv.outage_end.assign(sc.gps.outages.size(), {});
    std::vector<std::vector<double>> tm_ratio(tm_tests.size());  // [test][trial]
    const mc::MonteCarloResult res = mc::runMonteCarlo(sc, truth, ro, [&](const mc::TrialRow& row) {
      tv.trial.push_back(row.trial);
      tv.seed.push_back(row.seed);
      for (std::size_t k = 0; k < tm_tests.size(); ++k)
        tm_ratio[k].push_back(row.estimators[0].windows.empty()
                                  ? kNaN
                                  : row.estimators[0].windows[tm_tests[k].window][tm_tests[k].group].ratio());
      tv.rms_h.push_back(row.estimators[0].rms_h_err_m);
      for (std::size_t w = 0; w < tv.outage_end.size(); ++w) tv.outage_end[w].push_back(row.estimators[0].outage_end_h_err_m[w]);
      for (std::size_t a = 0; a < outage_values.size(); ++a)
        outage_values[a].push_back(probe_of[a] == std::string::npos
                                       ? row.estimators[0].outage_end_h_err_m[static_cast<std::size_t>(c.outage_p95[a].outage)]
                                       : row.estimators[0].probe_h_err_m[probe_of[a]]);
    });
    const mc::EstimatorResult& er = res.estimators[0];
    const analysis::EpochStatisticsSummary es = er.epochs.summary();
    const std::size_t st = analysis::index(analysis::NeesGroup::kState);
    std::vector<AssertionResult> rs;
    const auto add = [&](std::string what, double figure, double bound, std::string unit, bool pass, std::string detail) {
      rs.push_back({c.name, std::move(what), figure, bound, std::move(unit), pass, std::move(detail)});
    };

    const auto fractionCheck = [&](const char* what, const analysis::InsideFraction& f, double min, std::int64_t n) {
      const double bound = std::isnan(min) ? binomialLowerFraction(std::min(n, f.epochs), 0.95) : min;
      add(what, f.fraction, bound, "fraction", f.epochs > 0 && f.fraction >= bound,
          std::to_string(f.inside) + " of " + std::to_string(f.epochs) + " epochs inside the 95 % bounds" +
              (std::isnan(min) ? " (bound: binomial 2.5 % limit, n = " + std::to_string(std::min(n, f.epochs)) + ")" : ""));
    };
    if (c.anees_inside_min) {
      const std::vector<std::size_t> groups = c.anees_groups.empty() ? std::vector<std::size_t>{st} : c.anees_groups;
      for (const std::size_t g : groups) {
        const std::string what =
            std::string("ANEES(") + analysis::toString(static_cast<analysis::NeesGroup>(g)) + ") inside >=";
        fractionCheck(what.c_str(), es.anees[g].all, *c.anees_inside_min,
                      c.anees_effective_epochs.value_or(es.anees[g].all.epochs));
      }
    }
    if (c.rms_sigma_tolerance) {
      // The means over epochs that summary.json reports (mean_rms_over_epochs, mean_sigma_rms_over_epochs).
      const std::size_t h = analysis::index(analysis::Channel::kPosHorizontal);
      double rms = 0.0, sig = 0.0;
      std::int64_t n_rms = 0, n_sig = 0;
      for (const auto& e : es.epochs) {
        if (std::isfinite(e.channels[h].rms)) rms += e.channels[h].rms, ++n_rms;
        if (std::isfinite(e.channels[h].sigma_rms)) sig += e.channels[h].sigma_rms, ++n_sig;
      }
      rms = n_rms > 0 ? rms / static_cast<double>(n_rms) : kNaN;
      sig = n_sig > 0 ? sig / static_cast<double>(n_sig) : kNaN;
      const double dev = std::abs(rms / sig - 1.0);
      add("|RMS_h / sigma_h - 1| <=", dev, *c.rms_sigma_tolerance, "fraction", std::isfinite(dev) && dev <= *c.rms_sigma_tolerance,
          "mean over epochs: RMS " + fmtG(rms) + " m, sigma " + fmtG(sig) + " m");
    }
    if (c.anis_inside_min) fractionCheck("ANIS inside >=", es.anis.all, *c.anis_inside_min, es.anis.all.epochs);

    // Trial-mean consistency: fail when the ratio is, with confidence 1 - a, further than the
    // tolerance from 1; a = family_alpha / m over the check's m tests (Bonferroni).
    if (!tm_tests.empty()) {
      const std::vector<analysis::TrialMeanWindowSummary> tm = er.trial_means.summary();
      const double a = c.family_alpha / static_cast<double>(tm_tests.size());
      for (const TrialMeanTest& k : tm_tests) {
        const analysis::TrialMeanStats& t = tm[k.window].groups[k.group];
        const bool nis = k.group == analysis::kNisGroup;
        const double reach = t.reach(k.tolerance, a);  // the largest |M - 1| that passes
        const double crit = t.standard_error > 0.0 ? (reach - k.tolerance) / t.standard_error : kNaN;
        const bool pass = t.consistentWithin(k.tolerance, a);
        add(std::string(nis ? "trial-mean NIS" : "trial-mean NEES(") + (nis ? "" : analysis::trialMeanGroupName(k.group)) +
                (nis ? "" : ")") + " / dof, " + tm[k.window].window.name + ", |M - 1| <=",
            t.mean_ratio, 1.0 + (t.mean_ratio >= 1.0 ? reach : -reach), "ratio", pass,
            "M " + fmtFixed(t.mean_ratio, 4) + " +- " + fmtFixed(t.standard_error, 4) + " (mean " + fmtG(t.mean_ratio * t.mean_dof) +
                " for dof " + fmtG(t.mean_dof) + ", " + std::to_string(t.trials) + " trials; sd " + fmtG(t.sd_ratio) + ", H0 limit " +
                fmtG(t.sd_limit) + "), tolerance " + fmtG(k.tolerance) + " + t " + fmtFixed(crit, 2) + " x se (a = " + fmtG(a) +
                ")" + (t.failed > 0 ? ", " + std::to_string(t.failed) + " failed NEES solves" : ""));
      }
    }

    // Run health: a warning of the run (trials not started, non-finite estimates, failed solves)
    // means figures are missing from every statistic above.
    const std::vector<RunWarning> warnings = runWarnings(sc, res);
    {
      std::string detail;
      for (const RunWarning& w : warnings) detail += (detail.empty() ? "" : "; ") + w.message;
      add("run without warnings", static_cast<double>(warnings.size()), 0.0, "warnings", warnings.empty(),
          warnings.empty() ? "every trial started, every estimate finite, every NEES solve succeeded" : detail);
    }

    for (std::size_t a = 0; a < c.outage_p95.size(); ++a) {
      const OutageAssertion& oa = c.outage_p95[a];
      const auto& w = sc.gps.outages[static_cast<std::size_t>(oa.outage)];
      const BootstrapInterval bi = bootstrapPercentile(outage_values[a], 0.95, spec.bootstrap_resamples, spec.bootstrap_seed);
      add("outage " + std::to_string(oa.outage) + " (" + fmtG(w.duration) + " s) drift P95 at " + fmtG(oa.at_s) +
              " s, CI upper <=",
          bi.upper, oa.max_m, "m", std::isfinite(bi.upper) && bi.upper <= oa.max_m,
          "P95 " + fmtFixed(bi.estimate, 3) + " m, bootstrap 95 % CI [" + fmtFixed(bi.lower, 3) + ", " +
              fmtFixed(bi.upper, 3) + "] m, B = " + std::to_string(spec.bootstrap_resamples) + ", n = " + std::to_string(bi.n));
    }

    double ss = 0.0;
    int nr = 0;
    for (const double r : tv.rms_h)
      if (std::isfinite(r)) {
        ss += r * r;
        ++nr;
      }
    const double rms = nr > 0 ? std::sqrt(ss / nr) : kNaN;
    if (c.rms_h_max_m)
      add("RMS horizontal <=", rms, *c.rms_h_max_m, "m", std::isfinite(rms) && rms <= *c.rms_h_max_m,
          "over " + std::to_string(nr) + " trials x all output epochs");
    if (c.heading_converged) {
      std::int64_t in = 0, nan = 0;
      for (const double s : er.heading_settle_s) {
        if (std::isnan(s)) ++nan;
        else if (s <= c.heading_converged->within_s) ++in;
      }
      const auto n = static_cast<std::int64_t>(er.heading_settle_s.size());
      const double frac = n > 0 ? static_cast<double>(in) / static_cast<double>(n) : kNaN;
      add("heading converged within " + fmtG(c.heading_converged->within_s) + " s >=", frac, c.heading_converged->min_fraction,
          "fraction", n > 0 && frac >= c.heading_converged->min_fraction,
          std::to_string(in) + " of " + std::to_string(n) + " trials within " + fmtG(mc::kHeadingSettleDeg) + " deg for " +
              fmtG(mc::kHeadingSettleHoldS) + " s" + (nan > 0 ? ", " + std::to_string(nan) + " NaN (not converged)" : ""));
    }
    if (c.heading_z_max) {
      const mc::HeadingZTally hz = mc::tallyHeadingZ(er.heading_z, *c.heading_z_max);
      const auto n = static_cast<std::int64_t>(er.heading_z.size());
      add("largest heading |error| / sigma <=", hz.max, *c.heading_z_max, "ratio", n > 0 && hz.nan == 0 && hz.beyond == 0,
          std::to_string(hz.beyond) + " of " + std::to_string(n) + " trials beyond " + fmtG(*c.heading_z_max) + " sigma" +
              (hz.nan > 0 ? ", " + std::to_string(hz.nan) + " NaN (failing)" : ""));
    }

    // The per-trial metrics a baseline holds.
    // Error metrics are tested for worsening, the trial-mean ratios for a change either way.
    std::vector<std::pair<std::string, const std::vector<double>*>> metrics = {{"rms_h_m", &tv.rms_h}};
    for (std::size_t w = 0; w < tv.outage_end.size(); ++w)
      metrics.emplace_back("outage" + std::to_string(w) + "_end_h_m", &tv.outage_end[w]);
    for (std::size_t k = 0; k < tm_tests.size(); ++k) metrics.emplace_back(tm_tests[k].key, &tm_ratio[k]);
    const auto twoSided = [](const std::string& name) { return name.rfind("trial_mean.", 0) == 0; };

    if (c.baseline) {
      const BaselineAssertion& b = *c.baseline;
      const bool others_pass = std::all_of(rs.begin(), rs.end(), [](const AssertionResult& r) { return r.pass; });
      if (opt.update_baseline) {
        if (opt.fault_q_scale != 1.0) throw std::runtime_error("--update-baseline refuses to run with a test fault injected");
        if (!others_pass) {
          add("baseline update", 0.0, 0.0, "", false,
              "not written: the other assertions of this check fail, and a baseline must not bless a regression");
        } else {
          nlohmann::json j;
          j["format"] = kBaselineFormat;
          j["check"] = c.name;
          j["scenario"] = {{"path", c.scenario.lexically_normal().string()}, {"content_hash", fileFnv1a64Hex(c.scenario)}};
          j["estimator"] = c.estimator;
          j["seed"] = sc.seed;
          j["trials"] = sc.trials;
          j["git_commit"] = gitCommit(sourceDir());
          nlohmann::json jm = nlohmann::json::object();
          for (const auto& [name, v] : metrics) jm[name] = perTrialJson(tv, *v);
          j["metrics"] = jm;
          writeFileAtomic(b.file, j.dump(1) + "\n");
          out.baselines_written.push_back(b.file);
          add("baseline update", 0.0, 0.0, "", true, "wrote " + b.file.string());
        }
      } else {
        std::ifstream in(b.file);
        if (!in)
          throw std::runtime_error(spec.file.string() + ":" + std::to_string(b.line) + ": key '" + c.name +
                                   ".baseline.file': cannot read " + b.file.string() + " (create it with --update-baseline)");
        nlohmann::json j;
        try {
          j = nlohmann::json::parse(in);
        } catch (const nlohmann::json::exception& e) {
          throw std::runtime_error(b.file.string() + ": not a baseline JSON: " + e.what());
        }
        if (j.value("format", "") != kBaselineFormat) throw std::runtime_error(b.file.string() + ": unknown baseline format");
        if (j.at("seed").get<std::uint64_t>() != sc.seed || j.at("trials").get<int>() != sc.trials ||
            j.at("estimator").get<std::string>() != c.estimator)
          throw std::runtime_error(b.file.string() + ": made with seed " + j.at("seed").dump() + ", " + j.at("trials").dump() +
                                   " trials, estimator " + j.at("estimator").dump() + "; the check runs seed " +
                                   std::to_string(sc.seed) + ", " + std::to_string(sc.trials) + " trials, " + c.estimator +
                                   ": the trials cannot be paired (update the baseline if the change is intended)");
        for (const auto& [name, v] : metrics) {
          if (!j.at("metrics").contains(name)) throw std::runtime_error(b.file.string() + ": no metric '" + name + "'");
          std::vector<double> base(v->size(), kNaN);
          for (const auto& e : j["metrics"][name]) {
            const int k = e.at("trial").get<int>();
            if (k < 0 || k >= static_cast<int>(base.size()) || e.at("seed").get<std::uint64_t>() != tv.seed[static_cast<std::size_t>(k)])
              throw std::runtime_error(b.file.string() + ": metric '" + name + "': trial " + std::to_string(k) + " does not pair");
            if (!e.at("value").is_null()) base[static_cast<std::size_t>(k)] = e["value"].get<double>();
          }
          double sb = 0.0;
          int nb = 0;
          for (const double x : base)
            if (std::isfinite(x)) {
              sb += x;
              ++nb;
            }
          const double base_mean = nb > 0 ? sb / nb : 0.0;
          const double margin = b.margin_pct / 100.0 * std::abs(base_mean);
          const bool two = twoSided(name);
          const PairedTest t = two ? pairedChangeTest(*v, base, margin) : pairedWorseningTest(*v, base, margin);
          const double rel = base_mean != 0.0 ? 100.0 * t.mean_diff / base_mean : 0.0;
          const std::string unit = two ? "" : " m";
          add(std::string(two ? "no change of " : "no worsening of ") + name + " vs baseline (p >= alpha)", t.p, b.alpha, "p",
              t.p >= b.alpha && t.unpaired == 0,
              "mean diff " + fmtG(t.mean_diff) + unit + " (" + fmtG(rel) + " %), sd " + fmtG(t.sd_diff) + ", margin " +
                  fmtG(b.margin_pct) + " % = " + fmtG(t.margin) + unit + ", paired t = " + fmtG(t.t) + " (" +
                  std::to_string(t.n - 1) + " dof), p = " + fmtG(t.p) +
                  (t.unpaired > 0 ? ", " + std::to_string(t.unpaired) + " trials with a value on one side only" : ""));
        }
      }
    }
    nlohmann::json jc = {{"name", c.name},
                         {"scenario", c.scenario.string()},
                         {"estimator", c.estimator},
                         {"trials", sc.trials},
                         {"seed", sc.seed},
                         {"wall_s", res.wall_s}};
    nlohmann::json ja = nlohmann::json::array();
    for (const auto& r : rs)
      ja.push_back({{"assertion", r.assertion},
                    {"figure", jsonNumber(r.figure)},
                    {"bound", r.bound},
                    {"unit", r.unit},
                    {"pass", r.pass},
                    {"detail", r.detail}});
    jc["assertions"] = ja;
    jchecks.push_back(jc);
    out.results.insert(out.results.end(), rs.begin(), rs.end());
  }
  out.passed = std::all_of(out.results.begin(), out.results.end(), [](const AssertionResult& r) { return r.pass; });

  nlohmann::json j;
  j["gates"] = {{"name", spec.name}, {"file", spec.file.string()}, {"content_hash", fileFnv1a64Hex(spec.file)}};
  j["git_commit"] = gitCommit(sourceDir());
  j["bootstrap"] = {{"resamples", spec.bootstrap_resamples}, {"seed", spec.bootstrap_seed}, {"rng", "std::mt19937_64"}};
  if (opt.fault_q_scale != 1.0) j["test_fault_q_scale"] = opt.fault_q_scale;
  j["update_baseline"] = opt.update_baseline;
  j["passed"] = out.passed;
  j["checks"] = jchecks;
  rd.commitMarker(j);  // gate.json, with the run id
  out.json = j;

  std::ostringstream s;
  char buf[512];
  for (const auto& r : out.results) {
    std::snprintf(buf, sizeof buf, "%-4s %-22s %-58s %10.4g %10.4g %-8s %s\n", r.pass ? "PASS" : "FAIL", r.check.c_str(),
                  r.assertion.c_str(), r.figure, r.bound, r.unit.c_str(), r.detail.c_str());
    s << buf;
  }
  const auto failed = std::count_if(out.results.begin(), out.results.end(), [](const AssertionResult& r) { return !r.pass; });
  s << spec.name << ": " << out.results.size() - static_cast<std::size_t>(failed) << " of " << out.results.size()
    << " assertions pass" << (opt.fault_q_scale != 1.0 ? " (TEST FAULT INJECTED: q x " + fmtG(opt.fault_q_scale) + ")" : "")
    << "; " << (out_dir / "gate.json").string() << "\n";
  out.table = "     check                  assertion                                                      figure      bound unit     detail\n" +
              s.str();
  return out;
}

}  // namespace study
