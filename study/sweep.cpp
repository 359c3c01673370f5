#include "study/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include <boost/math/distributions/binomial.hpp>

#include "analysis/consistency.hpp"
#include "analysis/trial_consistency.hpp"
#include "study/files.hpp"
#include "study/run.hpp"
#include "mc/cluster.hpp"
#include "mc/montecarlo.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace study {

namespace fs = std::filesystem;
using sim::yamlio::MapReader;
using sim::yamlio::Range;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw sim::ScenarioError(p.string() + ": cannot open the file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> splitKey(const std::string& key, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (const char c : key) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

[[noreturn]] void failAt(const KeyOverride& o, const std::string& msg) { sim::yamlio::fail(o.file, o.line, o.key, msg); }

// Writes `value` at the dotted path below `node`. Intermediate mappings are created when absent; a
// list index must exist in the base (a sweep varies a scenario, it does not invent outages).
void assignPath(YAML::Node node, const std::vector<std::string>& parts, std::size_t i, const KeyOverride& o,
                const std::string& done) {
  const std::string& part = parts[i];
  const bool last = i + 1 == parts.size();
  std::string name = part, idx;
  if (const auto b = part.find('['); b != std::string::npos) {
    if (part.back() != ']') failAt(o, "bad key path component '" + part + "' (expected name or name[i] or name[*])");
    name = part.substr(0, b);
    idx = part.substr(b + 1, part.size() - b - 2);
  }
  if (name.empty()) failAt(o, "empty component in the key path");
  if (!node.IsMap() && !node.IsNull()) failAt(o, "'" + done + "' is not a mapping in the base scenario");
  const std::string here = done.empty() ? name : done + "." + name;
  if (idx.empty()) {
    if (last) {
      node[name] = YAML::Clone(o.value);
      return;
    }
    if (!node[name]) node[name] = YAML::Node(YAML::NodeType::Map);
    assignPath(node[name], parts, i + 1, o, here);
    return;
  }
  YAML::Node list = node[name];
  if (!list || !list.IsSequence()) failAt(o, "'" + here + "' is not a list in the base scenario");
  std::vector<std::size_t> which;
  if (idx == "*") {
    for (std::size_t j = 0; j < list.size(); ++j) which.push_back(j);
  } else {
    std::size_t j = 0;
    try {
      std::size_t used = 0;
      j = std::stoul(idx, &used);
      if (used != idx.size()) throw std::invalid_argument(idx);
    } catch (const std::exception&) {
      failAt(o, "bad list index '" + idx + "' (a number or *)");
    }
    if (j >= list.size())
      failAt(o, "'" + here + "' has " + std::to_string(list.size()) + " entries in the base scenario, no [" + idx + "]");
    which.push_back(j);
  }
  for (const std::size_t j : which) {
    if (last) {
      list[j] = YAML::Clone(o.value);
    } else {
      assignPath(list[j], parts, i + 1, o, here + "[" + std::to_string(j) + "]");
    }
  }
}

double numberOf(const YAML::Node& v) {
  if (!v.IsScalar()) return kNaN;
  try {
    std::size_t used = 0;
    const std::string s = v.Scalar();
    const double x = std::stod(s, &used);
    return used == s.size() ? x : kNaN;
  } catch (const std::exception&) {
    return kNaN;
  }
}

int lineOf(const YAML::Node& n) { return n.Mark().line + 1; }

// Reads `key: value` pairs of a mapping in file order, rejecting duplicate keys.
std::vector<std::pair<YAML::Node, YAML::Node>> orderedPairs(const YAML::Node& map, const std::string& file,
                                                           const std::string& path) {
  if (!map.IsMap()) sim::yamlio::fail(file, lineOf(map), path, "expected a mapping of scenario key -> value");
  std::vector<std::pair<YAML::Node, YAML::Node>> out;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (!seen.insert(k).second) sim::yamlio::fail(file, lineOf(it->first), path + "." + k, "duplicate key");
    out.emplace_back(it->first, it->second);
  }
  return out;
}

KeyOverride makeOverride(const YAML::Node& key, const YAML::Node& value, const std::string& file, const std::string& path) {
  KeyOverride o;
  o.key = path.empty() ? key.Scalar() : path + "." + key.Scalar();
  o.paths = splitKey(key.Scalar(), ',');
  o.value = value;
  o.file = file;
  o.line = lineOf(key);
  for (const auto& p : o.paths)
    if (p.empty()) sim::yamlio::fail(file, o.line, o.key, "empty scenario key path");
  return o;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}


}  // namespace

double binomialLowerFraction(std::int64_t epochs, double p) {
  if (epochs <= 0) return 1.0;
  // The smallest k with P(X <= k) > 2.5 %: a consistent filter (X ~ Binomial(n, p) epochs inside,
  // were they independent) shows fewer than k inside epochs with probability P(X <= k - 1) <= 2.5 %.
  const boost::math::binomial_distribution<double> b(static_cast<double>(epochs), p);
  const double n = static_cast<double>(epochs);
  double k = std::floor(n * p - 4.0 * std::sqrt(n * p * (1.0 - p)));  // a start below the answer
  k = std::max(0.0, k);
  while (k < n && boost::math::cdf(b, k) <= 0.025) k += 1.0;
  return k / n;
}

std::string yamlValueText(const YAML::Node& v) {
  if (v.IsScalar()) return v.Scalar();
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << v;
  return e.c_str();
}

sim::Scenario loadScenarioWithOverrides(const fs::path& scenario_file, const std::vector<KeyOverride>& overrides) {
  const std::string text = slurp(scenario_file);
  if (overrides.empty()) return sim::loadScenarioFromString(text, scenario_file.string());
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    sim::yamlio::fail(scenario_file.string(), e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  for (const KeyOverride& o : overrides)
    for (const std::string& p : o.paths) assignPath(root, splitKey(p, '.'), 0, o, "");
  YAML::Emitter e;
  e << root;
  try {
    // The base's own path, so anything it names relative to itself still resolves.
    return sim::loadScenarioFromString(e.c_str(), scenario_file.string());
  } catch (const sim::ScenarioError& err) {
    // Name the override the loader's message is about (its key path), else the last one.
    const std::string what = err.what();
    const KeyOverride* hit = &overrides.back();
    for (auto it = overrides.rbegin(); it != overrides.rend() && hit == &overrides.back(); ++it)
      for (const std::string& p : it->paths) {
        const std::string stem = p.substr(0, p.find('['));
        if (what.find("key '" + (p.find("[*]") != std::string::npos ? stem : p)) != std::string::npos) {
          hit = &*it;
          break;
        }
      }
    const KeyOverride& o = *hit;
    std::string vals;
    for (const KeyOverride& x : overrides) vals += (vals.empty() ? "" : ", ") + x.key + " = " + yamlValueText(x.value);
    failAt(o, "the scenario rejects the point (" + vals + "); the loader says (line numbers of the merged text): " +
                  err.what());
  }
}

SweepSpec loadSweep(const fs::path& file) {
  const std::string fname = file.string();
  const std::string text = slurp(file);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    sim::yamlio::fail(fname, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  MapReader m(root, fname, "", std::max(1, lineOf(root)));
  SweepSpec s;
  s.file = file;
  s.name = file.stem().string();
  if (auto n = m.string("name")) s.name = *n;
  const auto base = m.string("base");
  if (!base) m.failMissing("base");
  s.base = (file.parent_path() / *base).lexically_normal();
  if (!fs::exists(s.base)) m.fail("base", "no such scenario file: " + s.base.string());
  const sim::Scenario base_sc = loadScenarioWithOverrides(s.base, {});
  s.trials = base_sc.trials;
  s.seed = base_sc.seed;
  if (auto n = m.integer("trials", 1, 10'000'000)) s.trials = static_cast<int>(*n);
  if (auto n = m.unsignedInteger("seed")) s.seed = *n;

  if (m.has("set"))
    for (const auto& [k, v] : orderedPairs(m.take("set"), fname, "set")) s.fixed.push_back(makeOverride(k, v, fname, "set"));
  const bool has_grid = m.has("grid"), has_points = m.has("points");
  if (has_grid && has_points) m.fail("points", "give exactly one of 'grid' and 'points'");
  if (!has_grid && !has_points) {
    m.skipAll();  // nothing else matters yet; but a misspelt 'grid' is the likelier mistake:
    MapReader again(root, fname, "", std::max(1, lineOf(root)));
    for (const char* k : {"name", "base", "trials", "seed", "set", "estimator", "consistency"}) (void)again.take(k);
    again.finish();  // names an unknown key (with a suggestion) if there is one
    m.failMissing("grid");
  }
  if (has_grid) {
    s.grid = true;
    std::vector<std::vector<KeyOverride>> axes;
    for (const auto& [k, v] : orderedPairs(m.take("grid"), fname, "grid")) {
      const std::string key = "grid." + k.Scalar();
      if (!v.IsSequence() || v.size() == 0) sim::yamlio::fail(fname, lineOf(k), key, "expected a non-empty list of values");
      s.parameters.push_back({k.Scalar(), splitKey(k.Scalar(), ',')});
      std::vector<KeyOverride> axis;
      for (std::size_t j = 0; j < v.size(); ++j) {
        KeyOverride o = makeOverride(k, v[j], fname, "grid");
        o.key = key + "[" + std::to_string(j) + "]";
        o.line = lineOf(v[j]);
        axis.push_back(o);
      }
      axes.push_back(axis);
    }
    if (axes.empty()) m.fail("grid", "needs at least one parameter");
    std::size_t n = 1;
    for (const auto& a : axes) n *= a.size();
    for (std::size_t p = 0; p < n; ++p) {
      SweepPoint pt;
      pt.index = static_cast<int>(p);
      std::size_t rest = p, stride = n;
      for (const auto& a : axes) {  // first parameter outermost
        stride /= a.size();
        const KeyOverride& o = a[rest / stride];
        rest %= stride;
        pt.overrides.push_back(o);
      }
      s.points.push_back(pt);
    }
  } else {
    s.grid = false;
    const int line = m.keyLine("points");
    const YAML::Node items = m.take("points");
    if (!items.IsSequence() || items.size() == 0) sim::yamlio::fail(fname, line, "points", "expected a non-empty list of mappings");
    for (std::size_t j = 0; j < items.size(); ++j) {
      const std::string path = "points[" + std::to_string(j) + "]";
      SweepPoint pt;
      pt.index = static_cast<int>(j);
      std::vector<std::string> keys;
      for (const auto& [k, v] : orderedPairs(items[j], fname, path)) {
        pt.overrides.push_back(makeOverride(k, v, fname, path));
        keys.push_back(k.Scalar());
      }
      if (j == 0) {
        for (const auto& k : keys) s.parameters.push_back({k, splitKey(k, ',')});
      } else {
        std::vector<std::string> first;
        for (const auto& p : s.parameters) first.push_back(p.key);
        if (keys != first)
          sim::yamlio::fail(fname, lineOf(items[j]), path, "every point must set the same keys in the same order as points[0]");
      }
      s.points.push_back(pt);
    }
  }
  if (auto c = m.map("consistency")) {
    if (c->has("min_inside_fraction")) {
      const YAML::Node v = c->take("min_inside_fraction");
      if (!(v.IsScalar() && v.Scalar() == "binomial")) {
        const double x = numberOf(v);
        if (!(x > 0.0 && x <= 1.0))
          c->fail("min_inside_fraction", "must be 'binomial' or a fraction in (0, 1]");
        s.consistency.min_fraction = x;
      }
    }
    if (auto n = c->integer("effective_epochs", 1, 100'000'000)) s.consistency.effective_epochs = *n;
    if (auto t = c->map("trial_mean")) {
      TrialMeanRule r;
      if (auto x = t->number("nees_tolerance", Range::closed(0.0, 1.0))) r.nees_tolerance = *x;
      if (auto x = t->number("nis_tolerance", Range::closed(0.0, 1.0))) r.nis_tolerance = *x;
      if (auto x = t->number("family_alpha", Range::open(0.0, 0.5))) r.family_alpha = *x;
      t->finish();
      s.consistency.trial_mean = r;
    }
    c->finish();
  }
  const auto est = m.string("estimator");
  s.estimator = est ? *est : base_sc.filter.estimators.front();
  m.finish();

  for (SweepPoint& pt : s.points) {
    for (const KeyOverride& o : pt.overrides) {
      pt.value_text.push_back(yamlValueText(o.value));
      pt.value_number.push_back(numberOf(o.value));
    }
    const sim::Scenario sc = pointScenario(s, pt.index);  // rejects a bad value now, not after an hour
    const auto& names = sc.filter.estimators;
    if (std::find(names.begin(), names.end(), s.estimator) == names.end()) {
      if (est) m.fail("estimator", "'" + s.estimator + "' is not among the estimators of point " + std::to_string(pt.index));
      sim::yamlio::fail(fname, 1, "estimator", "the base's first estimator is not run at point " + std::to_string(pt.index));
    }
  }
  return s;
}

sim::Scenario pointScenario(const SweepSpec& spec, int index) {
  if (index < 0 || index >= static_cast<int>(spec.points.size()))
    throw std::runtime_error("sweep " + spec.name + ": no point " + std::to_string(index));
  // The sweep's trials and seed first, then `set:`, then the point: a point that names `seed`
  // itself (a seed study) wins; every other point keeps the common seed.
  KeyOverride trials{{"trials"}, YAML::Node(spec.trials), spec.file.string(), 1, "trials"};
  KeyOverride seed{{"seed"}, YAML::Node(spec.seed), spec.file.string(), 1, "seed"};
  std::vector<KeyOverride> all = {trials, seed};
  all.insert(all.end(), spec.fixed.begin(), spec.fixed.end());
  const auto& pt = spec.points[static_cast<std::size_t>(index)];
  all.insert(all.end(), pt.overrides.begin(), pt.overrides.end());
  return loadScenarioWithOverrides(spec.base, all);
}

SweepRow evaluatePoint(const SweepSpec& spec, int index, int threads, double fault_q_scale) {
  const sim::Scenario sc = pointScenario(spec, index);
  const sim::Trajectory truth = sim::generateTruth(sc);
  const std::vector<mc::EstimatorSpec> specs = mc::estimatorsOf(sc);
  std::size_t ei = 0;
  while (ei < specs.size() && specs[ei].name != spec.estimator) ++ei;
  if (ei == specs.size()) throw std::runtime_error("sweep " + spec.name + ": estimator " + spec.estimator + " not run");

  mc::RunOptions opt;
  opt.trials = sc.trials;
  opt.threads = threads;
  opt.trial.output_dt = 1.0 / sc.filter.output_rate_hz;
  opt.trial.fault_q_scale = fault_q_scale;
  opt.local_only = true;  // a point is one rank's work in an MPI sweep (runSweepPoints)
  double sum_sq = 0.0;
  int n_rms = 0;
  const mc::MonteCarloResult res = mc::runMonteCarlo(sc, truth, opt, [&](const mc::TrialRow& row) {
    const double r = row.estimators[ei].rms_h_err_m;
    if (std::isfinite(r)) {
      sum_sq += r * r;  // every trial has the same epochs, so this is the pooled mean square
      ++n_rms;
    }
  });
  const mc::EstimatorResult& er = res.estimators[ei];
  const analysis::EpochStatisticsSummary es = er.epochs.summary();
  const analysis::OutageSummary os = er.outages.summary(er.epochs, 5);

  SweepRow row;
  const SweepPoint& pt = spec.points[static_cast<std::size_t>(index)];
  row.index = index;
  row.value_text = pt.value_text;
  row.value_number = pt.value_number;
  row.trials = sc.trials;
  row.seed = sc.seed;
  row.state_dof = specs[ei].states();
  const std::size_t st = analysis::index(analysis::NeesGroup::kState);
  double s_nees = 0.0, s_nis = 0.0;
  int n_nees = 0, n_nis = 0;
  for (const auto& e : es.epochs) {
    if (e.nees[st].present() && std::isfinite(e.nees[st].average)) {
      s_nees += e.nees[st].average;
      ++n_nees;
    }
    if (e.nis.present() && std::isfinite(e.nis.average)) {
      s_nis += e.nis.average;
      ++n_nis;
    }
  }
  row.anees_mean = n_nees > 0 ? s_nees / n_nees : kNaN;
  row.anis_mean = n_nis > 0 ? s_nis / n_nis : kNaN;
  row.anees_inside = es.anees[st].all.fraction;
  row.anees_epochs = es.anees[st].all.epochs;
  row.anis_inside = es.anis.all.fraction;
  row.anis_epochs = es.anis.all.epochs;
  row.min_fraction_anees = spec.consistency.min_fraction.value_or(
      binomialLowerFraction(std::min(row.anees_epochs, spec.consistency.effective_epochs.value_or(row.anees_epochs)), 0.95));
  row.min_fraction_anis = spec.consistency.min_fraction.value_or(binomialLowerFraction(row.anis_epochs, 0.95));
  // Trial-mean consistency: the whole-state NEES of every window and the NIS over the run.
  const std::vector<analysis::TrialMeanWindowSummary> tm = er.trial_means.summary();
  const analysis::TrialMeanStats& nees_all = tm.front().groups[st];
  const analysis::TrialMeanStats& nis_all = tm.front().groups[analysis::kNisGroup];
  row.nees_trial_mean = nees_all.mean_ratio;
  row.nees_trial_mean_se = nees_all.standard_error;
  row.nis_trial_mean = nis_all.mean_ratio;
  row.nis_trial_mean_se = nis_all.standard_error;
  for (std::size_t b = 0; b < row.block_trial_mean.size(); ++b) row.block_trial_mean[b] = tm.front().groups[b + 1].mean_ratio;
  double worst = -1.0;
  for (const auto& w : tm) {
    const double dev = std::abs(w.groups[st].mean_ratio - 1.0);
    if (std::isfinite(dev) && dev > worst) {
      worst = dev;
      row.worst_window = w.window.name;
      row.worst_window_ratio = w.groups[st].mean_ratio;
    }
  }
  if (const auto& rule = spec.consistency.trial_mean) {
    const double a = rule->family_alpha / static_cast<double>(tm.size() + (nis_all.trials > 0 ? 1 : 0));
    row.trial_mean_consistent = std::all_of(tm.begin(), tm.end(), [&](const auto& w) {
      return w.groups[st].consistentWithin(rule->nees_tolerance, a);
    }) && (nis_all.trials == 0 || nis_all.consistentWithin(rule->nis_tolerance, a));
  }
  row.warnings = static_cast<int>(runWarnings(sc, res).size());
  row.consistent = row.anees_epochs > 0 && row.anis_epochs > 0 && row.anees_inside >= row.min_fraction_anees &&
                   row.anis_inside >= row.min_fraction_anis && row.warnings == 0 &&
                   (!spec.consistency.trial_mean || row.trial_mean_consistent);
  row.rms_h_m = n_rms > 0 ? std::sqrt(sum_sq / n_rms) : kNaN;
  double longest = -1.0;
  row.score_m = kNaN;
  for (const auto& w : os.windows) {
    OutageFigure f;
    f.start_s = w.start;
    f.duration_s = w.duration;
    if (!w.checkpoints.empty()) {
      const auto& end = w.checkpoints.back();  // the end checkpoint comes last
      f.end_p50_m = end.horizontal.p50;
      f.end_p95_m = end.horizontal.p95;
      f.end_max_m = end.horizontal.max;
    }
    if (w.duration > longest) {
      longest = w.duration;
      row.score_m = f.end_p95_m;
    }
    row.outages.push_back(f);
  }
  row.wall_s = res.wall_s;
  return row;
}

static_assert(std::is_trivially_copyable_v<OutageFigure>);

std::vector<char> encodeRow(const SweepRow& r) {
  mc::ByteWriter w;
  w.put(r.index);
  w.put<std::uint64_t>(r.value_text.size());
  for (const std::string& t : r.value_text) w.putString(t);
  w.putVector(r.value_number);
  w.put(r.trials);
  w.put(r.seed);
  w.put(r.state_dof);
  for (double v : {r.anees_mean, r.anees_inside, r.anis_mean, r.anis_inside, r.min_fraction_anees, r.min_fraction_anis,
                   r.rms_h_m, r.score_m, r.wall_s, r.nees_trial_mean, r.nees_trial_mean_se, r.nis_trial_mean,
                   r.nis_trial_mean_se, r.worst_window_ratio})
    w.put(v);
  w.put(r.block_trial_mean);
  w.putString(r.worst_window);
  w.put<std::uint8_t>(r.trial_mean_consistent ? 1 : 0);
  w.put(r.warnings);
  w.put(r.anees_epochs);
  w.put(r.anis_epochs);
  w.put<std::uint8_t>(r.consistent ? 1 : 0);
  w.putVector(r.outages);
  return std::move(w.bytes());
}

SweepRow decodeRow(const std::vector<char>& bytes) {
  mc::ByteReader rd(bytes);
  SweepRow r;
  r.index = rd.get<int>();
  r.value_text.resize(rd.get<std::uint64_t>());
  for (std::string& t : r.value_text) t = rd.getString();
  r.value_number = rd.getVector<double>();
  r.trials = rd.get<int>();
  r.seed = rd.get<std::uint64_t>();
  r.state_dof = rd.get<int>();
  for (double* v : {&r.anees_mean, &r.anees_inside, &r.anis_mean, &r.anis_inside, &r.min_fraction_anees,
                    &r.min_fraction_anis, &r.rms_h_m, &r.score_m, &r.wall_s, &r.nees_trial_mean, &r.nees_trial_mean_se,
                    &r.nis_trial_mean, &r.nis_trial_mean_se, &r.worst_window_ratio})
    *v = rd.get<double>();
  r.block_trial_mean = rd.get<std::array<double, 5>>();
  r.worst_window = rd.getString();
  r.trial_mean_consistent = rd.get<std::uint8_t>() != 0;
  r.warnings = rd.get<int>();
  r.anees_epochs = rd.get<std::int64_t>();
  r.anis_epochs = rd.get<std::int64_t>();
  r.consistent = rd.get<std::uint8_t>() != 0;
  r.outages = rd.getVector<OutageFigure>();
  if (!rd.done()) throw std::runtime_error("MPI sweep row longer than its contents (mismatched build)");
  return r;
}

std::vector<SweepRow> runSweepPoints(const SweepSpec& spec, int threads,
                                     const std::function<void(const SweepRow&, std::size_t done)>& on_row) {
  // Point i goes to rank i mod R. Each rank evaluates its points alone (local_only) and sends each
  // row to rank 0, which takes them in point order; a point's figures do not depend on where it ran.
  const mc::Cluster& cluster = mc::Cluster::world();
  constexpr int kRowTag = 23;
  const int n = static_cast<int>(spec.points.size());
  const int ranks = cluster.size();
  std::vector<SweepRow> rows;
  if (!cluster.isRoot()) {
    for (int i = cluster.rank(); i < n; i += ranks) cluster.send(0, kRowTag, encodeRow(evaluatePoint(spec, i, threads)));
    return rows;
  }
  for (int i = 0; i < n; ++i) {
    const int owner = i % ranks;
    rows.push_back(owner == 0 ? evaluatePoint(spec, i, threads) : decodeRow(cluster.receive(owner, kRowTag)));
    if (rows.back().index != i)
      throw std::runtime_error("rank " + std::to_string(owner) + " sent point " + std::to_string(rows.back().index) +
                               ", expected " + std::to_string(i));
    if (on_row) on_row(rows.back(), rows.size());
  }
  return rows;
}

std::optional<int> recommend(const std::vector<SweepRow>& rows) {
  std::optional<int> best;
  double best_score = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SweepRow& r = rows[i];
    if (!r.consistent || !std::isfinite(r.score_m)) continue;
    if (!best || r.score_m < best_score) {
      best = static_cast<int>(i);
      best_score = r.score_m;
    }
  }
  return best;
}

std::vector<std::string> sweepCsvColumns(const SweepSpec& spec, std::size_t outages) {
  std::vector<std::string> c = {"point"};
  for (const auto& p : spec.parameters) {
    std::string k = p.key;
    std::replace(k.begin(), k.end(), ',', '+');
    c.push_back(k);
  }
  for (const char* x : {"estimator", "trials", "seed", "state_dof", "anees_mean", "anees_inside_fraction", "anees_epochs",
                        "anis_mean", "anis_inside_fraction", "anis_epochs", "min_inside_fraction_anees",
                        "min_inside_fraction_anis", "nees_trial_mean_ratio", "nees_trial_mean_se", "nis_trial_mean_ratio",
                        "nis_trial_mean_se", "position_trial_mean_ratio", "velocity_trial_mean_ratio",
                        "attitude_trial_mean_ratio", "gyro_trial_mean_ratio", "accel_trial_mean_ratio", "worst_window",
                        "worst_window_ratio", "trial_mean_consistent", "warnings",
                        "consistent", "rms_h_m"})
    c.push_back(x);
  for (std::size_t w = 0; w < outages; ++w) {
    const std::string p = "outage" + std::to_string(w) + "_";
    for (const char* x : {"start_s", "duration_s", "end_p50_m", "end_p95_m", "end_max_m"}) c.push_back(p + x);
  }
  for (const char* x : {"score_m", "recommended", "wall_s"}) c.push_back(x);
  return c;
}

nlohmann::json rowJson(const SweepSpec& spec, const SweepRow& r) {
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t i = 0; i < spec.parameters.size() && i < r.value_text.size(); ++i)
    values[spec.parameters[i].key] = std::isfinite(r.value_number[i]) ? nlohmann::json(r.value_number[i])
                                                                       : nlohmann::json(r.value_text[i]);
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& o : r.outages)
    outs.push_back({{"start_s", o.start_s}, {"duration_s", o.duration_s}, {"end_p50_m", jsonNumber(o.end_p50_m)},
                    {"end_p95_m", jsonNumber(o.end_p95_m)}, {"end_max_m", jsonNumber(o.end_max_m)}});
  return {{"point", r.index},
          {"values", values},
          {"trials", r.trials},
          {"seed", r.seed},
          {"state_dof", r.state_dof},
          {"anees_mean", jsonNumber(r.anees_mean)},
          {"anees_inside_fraction", jsonNumber(r.anees_inside)},
          {"anees_epochs", r.anees_epochs},
          {"anis_mean", jsonNumber(r.anis_mean)},
          {"anis_inside_fraction", jsonNumber(r.anis_inside)},
          {"anis_epochs", r.anis_epochs},
          {"min_inside_fraction_anees", r.min_fraction_anees},
          {"min_inside_fraction_anis", r.min_fraction_anis},
          {"nees_trial_mean_ratio", jsonNumber(r.nees_trial_mean)},
          {"nees_trial_mean_se", jsonNumber(r.nees_trial_mean_se)},
          {"nis_trial_mean_ratio", jsonNumber(r.nis_trial_mean)},
          {"nis_trial_mean_se", jsonNumber(r.nis_trial_mean_se)},
          {"block_trial_mean_ratio", {{"position", jsonNumber(r.block_trial_mean[0])},
                                      {"velocity", jsonNumber(r.block_trial_mean[1])},
                                      {"attitude", jsonNumber(r.block_trial_mean[2])},
                                      {"gyro", jsonNumber(r.block_trial_mean[3])},
                                      {"accel", jsonNumber(r.block_trial_mean[4])}}},
          {"worst_window", r.worst_window},
          {"worst_window_ratio", jsonNumber(r.worst_window_ratio)},
          {"trial_mean_consistent", r.trial_mean_consistent},
          {"warnings", r.warnings},
          {"consistent", r.consistent},
          {"rms_h_m", jsonNumber(r.rms_h_m)},
          {"outages", outs},
          {"score_m", jsonNumber(r.score_m)},
          {"wall_s", r.wall_s}};
}

SweepOutput writeSweep(const SweepSpec& spec, const std::vector<SweepRow>& rows, const fs::path& dir) {
  ResultDir rd(dir, "sweep.json", {"report.html"});
  return writeSweep(spec, rows, rd);
}

SweepOutput writeSweep(const SweepSpec& spec, const std::vector<SweepRow>& rows, ResultDir& rd) {
  rd.clean();
  const fs::path& dir = rd.path();
  SweepOutput out;
  out.dir = dir;
  out.recommended = recommend(rows);
  std::size_t n_out = 0;
  for (const auto& r : rows) n_out = std::max(n_out, r.outages.size());

  AtomicFile csv(dir / "sweep.csv");
  csv.stream() << csvLine(sweepCsvColumns(spec, n_out));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SweepRow& r = rows[i];
    std::vector<std::string> f = {std::to_string(r.index)};
    for (const auto& v : r.value_text) f.push_back(csvField(v));
    f.insert(f.end(), {spec.estimator, std::to_string(r.trials), std::to_string(r.seed), std::to_string(r.state_dof),
                       fmt(r.anees_mean), fmt(r.anees_inside), std::to_string(r.anees_epochs), fmt(r.anis_mean),
                       fmt(r.anis_inside), std::to_string(r.anis_epochs), fmt(r.min_fraction_anees),
                       fmt(r.min_fraction_anis), fmt(r.nees_trial_mean), fmt(r.nees_trial_mean_se),
                       fmt(r.nis_trial_mean), fmt(r.nis_trial_mean_se), fmt(r.block_trial_mean[0]),
                       fmt(r.block_trial_mean[1]), fmt(r.block_trial_mean[2]), fmt(r.block_trial_mean[3]),
                       fmt(r.block_trial_mean[4]), r.worst_window, fmt(r.worst_window_ratio),
                       r.trial_mean_consistent ? "1" : "0", std::to_string(r.warnings), r.consistent ? "1" : "0",
                       fmt(r.rms_h_m)});
    for (std::size_t w = 0; w < n_out; ++w) {
      if (w < r.outages.size()) {
        const auto& o = r.outages[w];
        f.insert(f.end(), {fmt(o.start_s), fmt(o.duration_s), fmt(o.end_p50_m), fmt(o.end_p95_m), fmt(o.end_max_m)});
      } else {
        f.insert(f.end(), {"", "", "", "", ""});
      }
    }
    f.insert(f.end(), {fmt(r.score_m), out.recommended && *out.recommended == static_cast<int>(i) ? "1" : "0", fmt(r.wall_s)});
    csv.stream() << csvLine(f);
  }

  nlohmann::json j;
  j["sweep"] = {{"name", spec.name},
                {"file", spec.file.string()},
                {"content_hash", fileFnv1a64Hex(spec.file)},
                {"base", spec.base.string()},
                {"base_content_hash", fileFnv1a64Hex(spec.base)},
                {"kind", spec.grid ? "grid" : "points"}};
  j["git_commit"] = gitCommit(sourceDir());
  nlohmann::json params = nlohmann::json::array();
  for (const auto& p : spec.parameters) params.push_back({{"key", p.key}, {"paths", p.paths}});
  j["parameters"] = params;
  nlohmann::json fixed = nlohmann::json::object();
  for (const auto& o : spec.fixed) fixed[o.key] = yamlValueText(o.value);
  j["set"] = fixed;
  j["estimator"] = spec.estimator;
  j["trials"] = spec.trials;
  j["seed"] = spec.seed;
  j["consistency_rule"] = {
      {"min_inside_fraction", spec.consistency.min_fraction ? nlohmann::json(*spec.consistency.min_fraction)
                                                            : nlohmann::json("binomial")},
      {"effective_epochs", spec.consistency.effective_epochs ? nlohmann::json(*spec.consistency.effective_epochs)
                                                             : nlohmann::json(nullptr)},
      {"trial_mean", spec.consistency.trial_mean
                         ? nlohmann::json{{"nees_tolerance", spec.consistency.trial_mean->nees_tolerance},
                                          {"nis_tolerance", spec.consistency.trial_mean->nis_tolerance},
                                          {"family_alpha", spec.consistency.trial_mean->family_alpha}}
                         : nlohmann::json(nullptr)},
      {"text", "whole-state ANEES and ANIS inside their 95 % chi-square bounds on at least min_inside_fraction of "
               "their epochs; 'binomial': k / n with k the smallest count with P(Binomial(n, 0.95) <= k) > 2.5 %, "
               "n = the epoch count for the ANIS and effective_epochs (if given) for the ANEES; with trial_mean, "
               "also the whole-state trial-mean NEES of every window and the trial-mean NIS within their tolerance "
               "(study/gate.hpp); and no run warnings"}};
  j["score"] = "horizontal drift P95 at the end of the longest outage [m]";
  nlohmann::json jr = nlohmann::json::array();
  for (const auto& r : rows) jr.push_back(rowJson(spec, r));
  j["rows"] = jr;
  j["recommended"] = out.recommended ? rowJson(spec, rows[static_cast<std::size_t>(*out.recommended)]) : nlohmann::json(nullptr);
  csv.commit();
  rd.commitMarker(j);  // sweep.json

  // The table for stdout.
  std::ostringstream s;
  char buf[256];
  s << spec.name << ": " << rows.size() << " points x " << spec.trials << " trials (seed " << spec.seed
    << ", the same for every point), estimator " << spec.estimator << "\n";
  s << "point";
  for (const auto& p : spec.parameters) s << " | " << p.key;
  s << " | ANEES  in%  | ANIS   in%  | trial-mean NEES/dof NIS/dof (worst window) | cons | RMS_h m | outage end P95 m\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SweepRow& r = rows[i];
    std::snprintf(buf, sizeof buf, "%5d", r.index);
    s << buf;
    for (const auto& v : r.value_text) s << " | " << v;
    std::snprintf(buf, sizeof buf, " | %6.2f %5.1f | %6.2f %5.1f | %6.3f %6.3f (%s %.3f)%s | %-4s | %7.3f |", r.anees_mean,
                  100.0 * r.anees_inside, r.anis_mean, 100.0 * r.anis_inside, r.nees_trial_mean, r.nis_trial_mean,
                  r.worst_window.c_str(), r.worst_window_ratio, r.warnings > 0 ? " WARNINGS" : "",
                  r.consistent ? "yes" : "no", r.rms_h_m);
    s << buf;
    for (const auto& o : r.outages) {
      std::snprintf(buf, sizeof buf, " %gs:%.2f", o.duration_s, o.end_p95_m);
      s << buf;
    }
    if (out.recommended && *out.recommended == static_cast<int>(i)) s << "  <= recommended";
    s << "\n";
  }
  if (out.recommended) {
    const SweepRow& r = rows[static_cast<std::size_t>(*out.recommended)];
    s << "recommended tuning: point " << r.index << ":";
    for (std::size_t i = 0; i < spec.parameters.size(); ++i) s << " " << spec.parameters[i].key << " = " << r.value_text[i] << ";";
    std::snprintf(buf, sizeof buf,
                  " ANEES %.2f (dof %d) inside on %.1f %% of epochs (needs %.1f %%), ANIS %.2f inside on %.1f %% "
                  "(needs %.1f %%), RMS_h %.3f m, longest-outage end P95 %.2f m\n",
                  r.anees_mean, r.state_dof, 100.0 * r.anees_inside, 100.0 * r.min_fraction_anees, r.anis_mean,
                  100.0 * r.anis_inside, 100.0 * r.min_fraction_anis, r.rms_h_m, r.score_m);
    s << buf;
  } else {
    s << "recommended tuning: none: no point is consistent by the rule (see consistency_rule in sweep.json)\n";
  }
  s << "results: " << (dir / "sweep.csv").string() << ", " << (dir / "sweep.json").string() << "\n";
  out.report = s.str();
  return out;
}

}  // namespace study
