#include "study/run.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "analysis/consistency.hpp"
#include "mc/cluster.hpp"
#include "nav/nav.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace study {

namespace fs = std::filesystem;
using analysis::NeesGroup;
using analysis::index;

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

}  // namespace

// ---- The run ----

sim::Scenario loadWithOverrides(const fs::path& file, std::optional<int> trials, std::optional<std::uint64_t> seed) {
  sim::Scenario sc = sim::loadScenario(file.string());
  if (trials) {
    if (*trials < 1) throw std::runtime_error("--trials must be at least 1");
    sc.trials = *trials;
  }
  if (seed) sc.seed = *seed;
  return sc;
}

namespace {

std::string rateText(double hz) {
  const double ms = 1000.0 / hz;
  if (ms < 1000.0) return fmt(std::round(ms * 1000.0) / 1000.0) + " ms";
  return fmt(std::round(ms) / 1000.0) + " s";
}

std::string outageReport(const std::string& name, const analysis::EpochStatisticsSummary& es,
                         const analysis::OutageSummary& os, const std::vector<analysis::TrialMeanWindowSummary>& tm) {
  std::ostringstream s;
  char line[256];
  const auto frac = [](const analysis::InsideFraction& f) {
    char b[32];
    if (f.epochs == 0) return std::string("  -  ");
    std::snprintf(b, sizeof b, "%5.1f%%", 100.0 * f.fraction);
    return std::string(b);
  };
  const auto& st = es.anees[index(NeesGroup::kState)];
  std::snprintf(line, sizeof line, "%-12s ANEES(state) inside: all %s outage %s GPS %s | ANIS inside: all %s outage %s GPS %s\n",
                name.c_str(), frac(st.all).c_str(), frac(st.in_outage).c_str(), frac(st.gps_available).c_str(),
                frac(es.anis.all).c_str(), frac(es.anis.in_outage).c_str(), frac(es.anis.gps_available).c_str());
  s << line;
  if (es.anis_nhc.all.epochs > 0) {
    std::snprintf(line, sizeof line, "    NHC ANIS inside: all %s outage %s GPS %s\n", frac(es.anis_nhc.all).c_str(),
                  frac(es.anis_nhc.in_outage).c_str(), frac(es.anis_nhc.gps_available).c_str());
    s << line;
  }
  if (es.anis_odo.all.epochs > 0) {
    std::snprintf(line, sizeof line, "    odometer ANIS inside: all %s outage %s GPS %s\n", frac(es.anis_odo.all).c_str(),
                  frac(es.anis_odo.in_outage).c_str(), frac(es.anis_odo.gps_available).c_str());
    s << line;
  }
  // The trial-mean NEES of each block over the whole run (analysis/trial_consistency.hpp): mean of
  // each trial's time average, +- its standard error, and t against the dof.
  if (!tm.empty()) {
    s << "    trial-mean NEES (whole run) +- s.e. [t]:";
    for (std::size_t g = 0; g < analysis::kTrialMeanGroups; ++g) {
      const analysis::TrialMeanStats& t = tm.front().groups[g];
      if (t.trials == 0) continue;
      const double scale = t.mean_dof;  // ratio -> NEES (NIS) in its own dof
      std::snprintf(line, sizeof line, "  %s %.3g +- %.2g [%.1f]", analysis::trialMeanGroupName(g), t.mean_ratio * scale,
                    t.standard_error * scale, t.t);
      s << line;
    }
    s << "\n";
  }
  for (const auto& w : os.windows) {
    std::snprintf(line, sizeof line, "    outage %g s at %g s, horizontal P50/P95/max [m]:", w.duration, w.start);
    s << line;
    for (const auto& c : w.checkpoints) {
      const std::string label = std::isnan(c.nominal_offset) ? "end" : fmt(c.nominal_offset) + "s";
      std::snprintf(line, sizeof line, "  %s %.2f/%.2f/%.2f", label.c_str(), c.horizontal.p50, c.horizontal.p95,
                    c.horizontal.max);
      s << line;
    }
    s << "\n";
  }
  return s.str();
}

}  // namespace

// The heading-convergence times of the trials (mc::TrialEstimatorRow::heading_settle_s): how many,
// how many never converged and how many are NaN (reported, never dropped silently), quantiles over
// all but the NaN ones (a trial that never converged counts as later than any), and how many
// converge within 30, 60 and 120 s.
struct HeadingSettle {
  std::int64_t trials = 0, nan = 0, never = 0;
  double p50_s = 0.0, p95_s = 0.0, p99_s = 0.0, max_s = 0.0;  // [s]; NaN: beyond every converged trial
  std::int64_t within_30_s = 0, within_60_s = 0, within_120_s = 0;
};

static HeadingSettle headingSettle(const std::vector<double>& settle) {
  std::vector<double> v;
  HeadingSettle h;
  h.trials = static_cast<std::int64_t>(settle.size());
  for (const double x : settle) {
    if (std::isnan(x)) ++h.nan;
    else v.push_back(x);
    if (std::isinf(x)) ++h.never;
  }
  std::sort(v.begin(), v.end());
  const auto q = [&](double p) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
    return v[std::min(k, v.size() - 1)];
  };
  const auto within = [&](double s) { return std::count_if(v.begin(), v.end(), [s](double x) { return x <= s; }); };
  h.p50_s = q(0.5);
  h.p95_s = q(0.95);
  h.p99_s = q(0.99);
  h.max_s = v.empty() ? std::numeric_limits<double>::quiet_NaN() : v.back();
  h.within_30_s = within(30.0);
  h.within_60_s = within(60.0);
  h.within_120_s = within(120.0);
  return h;
}

static nlohmann::json headingSettleJson(const HeadingSettle& h) {
  return {{"threshold_deg", mc::kHeadingSettleDeg}, {"hold_s", mc::kHeadingSettleHoldS}, {"trials", h.trials},
          {"trials_nan", h.nan}, {"trials_never", h.never},
          {"p50_s", jsonNumber(h.p50_s)}, {"p95_s", jsonNumber(h.p95_s)}, {"p99_s", jsonNumber(h.p99_s)},
          {"max_s", jsonNumber(h.max_s)},
          {"within_30_s", h.within_30_s}, {"within_60_s", h.within_60_s}, {"within_120_s", h.within_120_s}};
}

std::vector<RunWarning> runWarnings(const sim::Scenario& sc, const mc::MonteCarloResult& mcr) {
  std::vector<RunWarning> w;
  if (mcr.trials_not_started == mcr.trials)
    throw std::runtime_error(sc.source_path + ": the filters never started in any of the " + std::to_string(mcr.trials) +
                             " trials (trial " + std::to_string(mcr.first_not_started) + ": " + mcr.first_not_started_reason +
                             "); no statistics, nothing written");
  if (mcr.trials_not_started > 0)
    w.push_back({"trials_not_started",
                 std::to_string(mcr.trials_not_started) + " of " + std::to_string(mcr.trials) +
                     " trials' filters never started (first: trial " + std::to_string(mcr.first_not_started) + ", " +
                     mcr.first_not_started_reason + "); they are NaN in trials.csv and absent from every statistic",
                 "", mcr.trials_not_started});
  for (std::size_t i = 0; i < mcr.estimators.size(); ++i) {
    const mc::EstimatorResult& e = mcr.estimators[i];
    const std::string& name = e.spec.name;
    std::int64_t valid = 0, failed = 0;
    for (const analysis::EpochSummary& ep : e.epochs.summary().epochs) {
      valid += ep.channels[analysis::index(analysis::Channel::kPosHorizontal)].count;
      for (const analysis::ChiSquareStats& c : ep.nees) failed += c.failed;
    }
    if (valid == 0)
      throw std::runtime_error(sc.source_path + ": estimator " + name +
                               " has no valid epoch in any trial (every estimate was non-finite: " +
                               std::to_string(e.nonfinite_epochs) + " epochs); no statistics, nothing written");
    if (e.nonfinite_epochs > 0)
      w.push_back({"nonfinite_estimate",
                   name + ": " + std::to_string(e.nonfinite_epochs) +
                       " output epochs had a non-finite estimate or covariance; they are absent from its statistics",
                   name, e.nonfinite_epochs});
    if (e.covariance_repairs > 0)
      w.push_back({"covariance_repaired",
                   name + ": the filter's covariance was repaired " + std::to_string(e.covariance_repairs) + " times in " +
                       std::to_string(e.trials_with_repairs) +
                       " trials (not finite, negative, beyond its ceiling or not positive definite: "
                       "nav/covariance_health.hpp); those trials' consistency figures are not a filter's own",
                   name, e.covariance_repairs});
    // The land-vehicle aids (nav/nhc.hpp, nav/zupt.hpp): what they declined, and false stops.
    const auto counted = [&](const char* code, std::int64_t n, const std::string& what) {
      if (n > 0) w.push_back({code, name + ": " + std::to_string(n) + " " + what, name, n});
    };
    counted("nhc_rejected", e.nhc_rejections,
            "non-holonomic constraint updates were not applied (rejected by their chi-square gate, nav/nhc.hpp: a "
            "car sliding more than its model, or a wrong mounting)");
    counted("zupt_refused", e.zupt_refusals,
            "windows called stationary got no zero-velocity update (the filter's own speed above "
            "filter.zupt.max_speed_mps, or the update's chi-square gate: nav/zupt.hpp)");
    counted("odometer_rejected", e.odometer_rejections,
            "wheel-odometer readings were not applied (rejected by their chi-square gate, or an interval outside "
            "the filter's state history or [min, max]: nav/odometer.hpp)");
    counted("false_stop", e.stop_false,
            "output epochs of a moving car were called stationary by the stop detector (nav/zupt.hpp; the update "
            "is refused above filter.zupt.max_speed_mps, not below it)");
    if (e.fix_time_rejections > 0)
      w.push_back({"gps_fix_time_rejected",
                   name + ": " + std::to_string(e.fix_time_rejections) +
                       " GPS fixes were refused for their time of validity (older than the filter's state history of " +
                       std::to_string(nav::Ekf15::History::kCapacity) +
                       " IMU samples, or after the filter time: filter.gps_latency_s larger or smaller than the "
                       "receiver's); the filter ran without them",
                   name, e.fix_time_rejections});
    if (failed > 0)
      w.push_back({"nees_failed",
                   name + ": " + std::to_string(failed) +
                       " NEES solves failed (covariance not positive definite or ill-conditioned); those values are "
                       "absent from its ANEES and trial-mean NEES (summary.json nees_failed per group)",
                   name, failed});
  }
  return w;
}


RunOutput runScenario(const RunConfig& cfg, const std::function<void(int, int)>& progress) {
  if (cfg.threads < 1) throw std::runtime_error("--threads must be at least 1");
  if (cfg.decimation < 0) throw std::runtime_error("--decimation must be >= 0");
  const sim::Scenario sc = loadWithOverrides(cfg.scenario, cfg.trials, cfg.seed);
  const std::string hash = fileFnv1a64Hex(cfg.scenario);
  RunOutput res;
  res.out_dir = cfg.out_dir ? *cfg.out_dir : fs::path("results") / sc.name;
  // Rank 0 alone writes, so it alone locks the directory and clears the previous run, before any
  // work (study/result_dir.hpp).
  if (mc::Cluster::world().isRoot()) {
    res.result_dir = std::make_shared<ResultDir>(res.out_dir, "summary.json", std::vector<std::string>{"report.html"});
    res.result_dir->clean();
  }

  const sim::Trajectory truth = sim::generateTruth(sc);
  const std::vector<mc::EstimatorSpec> specs = mc::estimatorsOf(sc);
  std::vector<std::string> names;
  for (const auto& s : specs) names.push_back(s.name);

  mc::RunOptions opt;
  opt.trials = sc.trials;
  opt.threads = cfg.threads;
  opt.trial.output_dt = 1.0 / sc.filter.output_rate_hz;
  opt.trial.covariance_decimation = cfg.decimation;
  opt.progress = progress;

  // An MPI worker rank runs its share of the trials, hands them to rank 0 and writes nothing.
  if (!mc::Cluster::world().isRoot()) {
    mc::runMonteCarlo(sc, truth, opt, {});
    return res;
  }

  const bool paper = sc.name == "paper_drive";
  // Table 1 needs, per trial and estimator, the end lat/lon and the two errors: 4 doubles.
  std::vector<std::vector<std::array<double, 4>>> ends(specs.size());

  AtomicFile trials_csv(res.out_dir / "trials.csv");
  trials_csv.stream() << csvLine(trialsCsvColumns(names, sc.gps.outages.size()));
  const mc::MonteCarloResult mcr = mc::runMonteCarlo(sc, truth, opt, [&](const mc::TrialRow& row) {
    trials_csv.stream() << trialsCsvRow(row);
    if (paper)
      for (std::size_t i = 0; i < row.estimators.size(); ++i) {
        const auto& e = row.estimators[i];
        ends[i].push_back({e.end_estimate.lat, e.end_estimate.lon, e.end_h_err_m, e.rms_h_err_m});
      }
  });

  std::vector<analysis::EpochStatisticsSummary> esum;
  std::vector<analysis::OutageSummary> osum;
  std::vector<std::vector<analysis::TrialMeanWindowSummary>> tsum;
  for (const auto& e : mcr.estimators) {
    esum.push_back(e.epochs.summary());
    osum.push_back(e.outages.summary(e.epochs, cfg.recovery_hold_epochs));
    tsum.push_back(e.trial_means.summary());
  }

  res.warnings = runWarnings(sc, mcr);

  AtomicFile epochs_csv(res.out_dir / "epochs.csv");
  writeEpochsCsv(epochs_csv.stream(), names, esum);

  nlohmann::json j;
  j["scenario"] = {{"name", sc.name},
                   {"source_path", sc.source_path},
                   {"content_hash", hash},
                   {"content_hash_algorithm", "FNV-1a 64-bit of the file's bytes, hex"}};
  j["git_commit"] = gitCommit(sourceDir());
  j["seed"] = sc.seed;
  j["trials"] = mcr.trials;
  j["output_dt_s"] = opt.trial.output_dt;
  j["covariance_decimation"] = cfg.decimation > 0 ? cfg.decimation : sc.filter.covariance_decimation;
  j["imu_epochs"] = mcr.imu_epochs;
  // Machine-dependent: excluded when comparing runs.
  j["run"] = {{"threads", mcr.threads},
              {"ranks", mcr.ranks},
              {"wall_s", mcr.wall_s},
              {"cpu_s", mcr.cpu_s},
              {"imu_epochs_per_s_per_core", mcr.cpu_s > 0 ? static_cast<double>(mcr.imu_epochs) / mcr.cpu_s : 0.0}};
  j["truth"] = {{"start_lat_deg", mcr.truth_start.lat * kRadToDeg},
                {"start_lon_deg", mcr.truth_start.lon * kRadToDeg},
                {"start_h_m", mcr.truth_start.h},
                {"end_lat_deg", mcr.truth_end.lat * kRadToDeg},
                {"end_lon_deg", mcr.truth_end.lon * kRadToDeg},
                {"end_h_m", mcr.truth_end.h},
                {"duration_s", truth.duration()}};
  std::vector<HeadingSettle> settle, bank_resolved;
  for (const mc::EstimatorResult& er : mcr.estimators) {
    settle.push_back(headingSettle(er.heading_settle_s));
    bank_resolved.push_back(headingSettle(er.yaw_bank_resolved_s));
  }
  nlohmann::json est = nlohmann::json::array();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    nlohmann::json e = {{"name", names[i]}, {"states", specs[i].states()}};
    e["epochs"] = epochSummaryJson(esum[i]);
    e["outages"] = outageSummaryJson(osum[i]);
    e["trial_mean_consistency"] = trialMeanJson(tsum[i]);
    const mc::EstimatorResult& er = mcr.estimators[i];
    if (er.stop_detected + er.stop_missed + er.stop_false > 0)
      e["stop_detector"] = {{"at_rest_stationary", er.stop_detected}, {"at_rest_moving", er.stop_missed},
                            {"moving_stationary", er.stop_false}};
    if (specs[i].kind == mc::EstimatorKind::kEkf16Odo)
      e["odometer"] = {{"readings_rejected", er.odometer_rejections}, {"readings_lost", er.odometer_dropouts}};
    if (specs[i].states() >= nav::state::kNav) {
      const mc::HeadingZTally hz = mc::tallyHeadingZ(er.heading_z, 5.0);
      e["heading_z"] = {{"max", jsonNumber(hz.max)}, {"trials", hz.trials}, {"trials_beyond_5", hz.beyond}, {"trials_nan", hz.nan}};
      e["heading_settle"] = headingSettleJson(settle[i]);
    }
    if (er.trials_yaw_bank > 0) {
      const HeadingSettle& yb = bank_resolved[i];
      e["yaw_bank"] = {{"trials", er.trials_yaw_bank}, {"trials_resolved", er.trials_yaw_bank_resolved},
                       {"trials_never", er.trials_yaw_bank - er.trials_yaw_bank_resolved},
                       {"trials_heading_reset", er.trials_yaw_bank_reset},
                       {"resolved_p50_s", jsonNumber(yb.p50_s)}, {"resolved_p99_s", jsonNumber(yb.p99_s)},
                       {"resolved_max_s", jsonNumber(yb.max_s)}};
    }
    est.push_back(e);
  }
  j["estimators"] = est;
  j["warnings"] = warningsJson(res.warnings);

  std::string report;
  if (paper) {
    std::vector<Table1Row> rows;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      Table1Row r;
      r.estimator = names[i];
      const std::string imu = "IMU " + rateText(sc.imu.rate_hz), gps = "GPS " + rateText(sc.gps.rate_hz);
      r.rate = specs[i].kind == mc::EstimatorKind::kInsOnly ? imu
               : specs[i].kind == mc::EstimatorKind::kGpsOnly ? gps
                                                              : imu + " / " + gps;
      r.start_lat_deg = mcr.truth_start.lat * kRadToDeg;
      r.start_lon_deg = mcr.truth_start.lon * kRadToDeg;
      std::array<std::vector<double>, 4> cols;
      for (const auto& v : ends[i])
        for (std::size_t c = 0; c < 4; ++c)
          if (std::isfinite(v[c])) cols[c].push_back(v[c]);
      r.median_end_lat_deg = analysis::percentile(cols[0], 0.5) * kRadToDeg;
      r.median_end_lon_deg = analysis::percentile(cols[1], 0.5) * kRadToDeg;
      r.median_end_err_m = analysis::percentile(cols[2], 0.5);
      r.median_rms_err_m = analysis::percentile(cols[3], 0.5);
      rows.push_back(r);
    }
    j["table1"] = table1Json(rows);
    report += table1Text(rows);
  }

  AtomicFile curves_csv(res.out_dir / "outage_curves.csv");
  writeOutageCurvesCsv(curves_csv.stream(), names, osum);
  // Trial 0 once more, for the report's trajectory and sensor-error figures (cheap: one trial).
  constexpr std::uint32_t kTrajectoryTrial = 0;
  j["trajectory_trial"] = kTrajectoryTrial;

  // Write order: trials, epochs, curves, trajectory, fixes, then summary.json, whose presence
  // says the run completed.
  trials_csv.commit();
  epochs_csv.commit();
  curves_csv.commit();
  writeTrialTrajectory(sc, truth, opt.trial, kTrajectoryTrial, res.out_dir);
  res.result_dir->commitMarker(j);  // summary.json, with the run id and the manifest of the others

  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %d trials, seed %llu, %d threads, %.2f s wall, %.3g IMU epochs/s/core\n",
                sc.name.c_str(), mcr.trials, static_cast<unsigned long long>(sc.seed), mcr.threads, mcr.wall_s,
                mcr.cpu_s > 0 ? static_cast<double>(mcr.imu_epochs) / mcr.cpu_s : 0.0);
  s << line;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    s << outageReport(names[i], esum[i], osum[i], tsum[i]);
    const mc::EstimatorResult& er = mcr.estimators[i];
    if (er.stop_detected + er.stop_missed + er.stop_false > 0) {
      std::snprintf(line, sizeof line,
                    "    stop detector: %lld of %lld epochs at rest called stationary, %lld moving epochs called stationary\n",
                    static_cast<long long>(er.stop_detected), static_cast<long long>(er.stop_detected + er.stop_missed),
                    static_cast<long long>(er.stop_false));
      s << line;
    }
    if (specs[i].kind == mc::EstimatorKind::kEkf16Odo) {
      std::snprintf(line, sizeof line, "    odometer: %lld readings not applied, %lld lost by the sensor (its dropout)\n",
                    static_cast<long long>(er.odometer_rejections), static_cast<long long>(er.odometer_dropouts));
      s << line;
    }
    if (specs[i].states() >= nav::state::kNav) {
      const mc::HeadingZTally hz = mc::tallyHeadingZ(er.heading_z, 5.0);
      std::snprintf(line, sizeof line, "    heading |error|/sigma: largest %.2f over %lld trials, %lld beyond 5 sigma%s\n", hz.max,
                    static_cast<long long>(hz.trials), static_cast<long long>(hz.beyond),
                    hz.nan > 0 ? (", " + std::to_string(hz.nan) + " trials NaN").c_str() : "");
      s << line;
      const HeadingSettle& hs = settle[i];
      // A quantile among the trials that never converged is "never", not a number.
      const auto when = [](double x) {
        if (!std::isfinite(x)) return std::string("never");
        char b[32];
        std::snprintf(b, sizeof b, "%.1f s", x);
        return std::string(b);
      };
      std::snprintf(line, sizeof line,
                    "    heading converged (within %.0f deg for %.0f s) after the start: P50 %s, P99 %s; %lld never; %lld of %lld trials within 60 s%s\n",
                    mc::kHeadingSettleDeg, mc::kHeadingSettleHoldS, when(hs.p50_s).c_str(), when(hs.p99_s).c_str(),
                    static_cast<long long>(hs.never), static_cast<long long>(hs.within_60_s), static_cast<long long>(hs.trials),
                    hs.nan > 0 ? ", some NaN" : "");
      s << line;
    }
    if (er.trials_yaw_bank > 0) {
      const HeadingSettle& yb = bank_resolved[i];
      std::snprintf(line, sizeof line,
                    "    yaw bank: resolved in %lld of %lld trials (P50 %.1f s, largest %.1f s after the start), the filter's heading reset in %lld\n",
                    static_cast<long long>(er.trials_yaw_bank_resolved), static_cast<long long>(er.trials_yaw_bank), yb.p50_s,
                    yb.max_s, static_cast<long long>(er.trials_yaw_bank_reset));
      s << line;
    }
  }
  s << report;
  s << "results: " << (res.out_dir / "summary.json").string() << ", " << (res.out_dir / "epochs.csv").string() << ", "
    << (res.out_dir / "trials.csv").string() << ", outage_curves.csv, trajectory.csv, gps_fixes.csv\n";
  res.report = s.str();
  res.summary = std::move(j);
  return res;
}

// ---- insmc trial ----

const std::vector<std::string>& trialCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "estimator", "in_outage",
      "true_lat_deg", "true_lon_deg", "true_h_m", "true_vE_mps", "true_vN_mps", "true_vU_mps",
      "true_pitch_deg", "true_roll_deg", "true_azimuth_deg",
      "est_lat_deg", "est_lon_deg", "est_h_m", "est_vE_mps", "est_vN_mps", "est_vU_mps",
      "est_pitch_deg", "est_roll_deg", "est_azimuth_deg",
      "sigma_pos_e_m", "sigma_pos_n_m", "sigma_pos_u_m", "sigma_vel_e_mps", "sigma_vel_n_mps", "sigma_vel_u_mps",
      "sigma_att_e_deg", "sigma_att_n_deg", "sigma_att_u_deg",
      "gps_update", "gps_accepted", "gps_dim",
      "innov_pos_n_m", "innov_pos_e_m", "innov_pos_u_m", "innov_vel_e_mps", "innov_vel_n_mps", "innov_vel_u_mps",
      "nis"};
  return cols;
}

std::size_t runSingleTrial(const sim::Scenario& sc, std::uint32_t k, int decimation, const fs::path& file) {
  const sim::Trajectory truth = sim::generateTruth(sc);
  const std::vector<mc::EstimatorSpec> specs = mc::estimatorsOf(sc);
  mc::TrialOptions opt;
  opt.output_dt = 0.0;
  opt.covariance_decimation = decimation;
  AtomicFile f(file);
  std::ostream& out = f.stream();
  out << csvLine(trialCsvColumns());
  std::size_t rows = 0;
  const auto nav = [](const nav::NavState& s, std::vector<std::string>& v) {
    const nav::EulerAngles e = nav::eulerFromRotationLb(s.q_lb.toRotationMatrix());
    v.push_back(fmt(s.lat * kRadToDeg));
    v.push_back(fmt(s.lon * kRadToDeg));
    v.push_back(fmt(s.h));
    for (int i = 0; i < 3; ++i) v.push_back(fmt(s.v_l(i)));
    v.push_back(fmt(e.pitch * kRadToDeg));
    v.push_back(fmt(e.roll * kRadToDeg));
    v.push_back(fmt(e.azimuth * kRadToDeg));
  };
  const mc::TrialRun run = mc::runTrial(sc, truth, specs, k, opt, [&](const mc::TrialEpoch& ep) {
    std::vector<std::string> v = {fmt(ep.t), specs[static_cast<std::size_t>(ep.estimator)].name, ep.in_outage ? "1" : "0"};
    v.reserve(trialCsvColumns().size());
    nav(ep.truth, v);
    nav(ep.estimate, v);
    // 1-sigma from diag(P): position rows are dlat, dlon, dh, converted to N, E metres.
    const int n = std::min(ep.states, 9);
    const Eigen::VectorXd scale = analysis::errorStateToMetresScale(9, ep.truth.lat, ep.truth.h);
    const auto sig = [&](int i, double to_unit) {
      return i < n && ep.P(i, i) >= 0.0 ? fmt(scale(i) * std::sqrt(ep.P(i, i)) * to_unit) : std::string("nan");
    };
    v.push_back(sig(1, 1.0));
    v.push_back(sig(0, 1.0));
    v.push_back(sig(2, 1.0));
    for (int i = 3; i < 6; ++i) v.push_back(sig(i, 1.0));
    for (int i = 6; i < 9; ++i) v.push_back(sig(i, kRadToDeg));
    v.push_back(ep.has_nis ? "1" : "0");
    v.push_back(ep.has_nis ? (ep.gps.accepted ? "1" : "0") : "");
    v.push_back(ep.has_nis ? std::to_string(ep.gps.dim) : "");
    for (int i = 0; i < 6; ++i) v.push_back(ep.has_nis && i < ep.gps.dim ? fmt(ep.gps.innovation_m(i)) : std::string(""));
    v.push_back(ep.has_nis ? fmt(ep.gps.nis) : "");
    out << csvLine(v);
    ++rows;
  });
  if (!run.started)
    throw std::runtime_error(sc.source_path + ": trial " + std::to_string(k) + ": the filters never started: " +
                             run.not_started_reason + "; no trial file written");
  f.commit();
  return rows;
}

}  // namespace study
