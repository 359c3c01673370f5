#include "study/replay_run.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "replay/replay_config.hpp"
#include "study/files.hpp"
#include "study/result_dir.hpp"

namespace study {
namespace {

namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

nlohmann::json errorStatsJson(const replay::ErrorStats& s) {
  return {{"reference_epochs", s.count}, {"h_rms_m", jsonNumber(s.h_rms)},     {"h_p50_m", jsonNumber(s.h_p50)},
          {"h_p95_m", jsonNumber(s.h_p95)},    {"h_max_m", jsonNumber(s.h_max)},     {"v_rms_m", jsonNumber(s.v_rms)},
          {"v_max_m", jsonNumber(s.v_max)},    {"vel_rms_mps", jsonNumber(s.vel_rms)}, {"att_rms_deg", jsonNumber(s.att_rms_deg)}};
}

nlohmann::json fileJson(const std::string& path) { return {{"path", path}, {"fnv1a64", fileFnv1a64Hex(path)}}; }

}  // namespace

ReplayOutput runReplayStudy(const fs::path& config_file, const replay::ReplayOptions& opt,
                            const std::optional<fs::path>& out_dir) {
  const replay::ReplayConfig cfg = replay::loadReplayConfig(config_file.string());
  ReplayOutput result;
  std::ostringstream s;
  const fs::path dir = out_dir ? *out_dir : fs::path("results") / "replay" / cfg.name;
  result.out_dir = dir;
  // Locked, and the previous replay's files removed, before the logs are read
  // (study/result_dir.hpp).
  ResultDir rd(dir, "summary.json");
  rd.clean();

  AtomicFile csv(dir / "solution.csv");
  std::ostream& csv_out = csv.stream();
  const replay::ReplayResult r = replay::runReplay(
      cfg, opt, [&csv_out](std::string_view chunk) { csv_out.write(chunk.data(), static_cast<std::streamsize>(chunk.size())); });
  csv.commit();

  // Every problem the replay met is a warning with its count (the log problems per kind, with the
  // first lines in log_problems.first).
  for (const auto& [kind, n] : r.issues.countsByKind()) {
    std::string where;
    for (const auto& e : r.issues.first())
      if (e.kind == kind && where.size() < 200) where += (where.empty() ? "" : ", ") + e.file + ":" + std::to_string(e.line);
    result.warnings.push_back({"log_" + kind, std::to_string(n) + " log problem" + (n == 1 ? "" : "s") + " of kind " + kind +
                                                  " (first at " + where + ")",
                               "", static_cast<std::int64_t>(n)});
  }
  if (r.nonfinite_rows > 0)
    result.warnings.push_back({"nonfinite_rows",
                               std::to_string(r.nonfinite_rows) + " solution rows hold a non-finite value (nan in solution.csv)",
                               cfg.filter.estimators.front(), static_cast<std::int64_t>(r.nonfinite_rows)});
  if (r.covariance.repairs() > 0)
    result.warnings.push_back({"covariance_repaired",
                               "the filter's covariance was repaired " + std::to_string(r.covariance.repairs()) +
                                   " times (non-finite " + std::to_string(r.covariance.restored_non_finite) + ", negative " +
                                   std::to_string(r.covariance.restored_negative) + ", at its ceiling " +
                                   std::to_string(r.covariance.clamped_to_ceiling) + ", not positive definite " +
                                   std::to_string(r.covariance.eigenvalue_floored) + "; the last at t = " +
                                   std::to_string(r.covariance.last_repair_t) + " s)",
                               cfg.filter.estimators.front(), static_cast<std::int64_t>(r.covariance.repairs())});
  if (r.nonfinite_reference_epochs > 0)
    result.warnings.push_back({"nonfinite_reference_epochs",
                               std::to_string(r.nonfinite_reference_epochs) +
                                   " reference epochs had a non-finite error; they are absent from the error statistics",
                               cfg.filter.estimators.front(), static_cast<std::int64_t>(r.nonfinite_reference_epochs)});

  // The land-vehicle aids (nav/land_aids.hpp): updates that did not apply, as insmc run warns them.
  const std::string& est = cfg.filter.estimators.front();
  if (r.aids.nhc_rejections > 0)
    result.warnings.push_back({"nhc_rejected",
                               std::to_string(r.aids.nhc_rejections) + " of " + std::to_string(r.aids.nhc_updates + r.aids.nhc_rejections) +
                                   " non-holonomic constraint updates were not applied (their chi-square gate, nav/nhc.hpp: "
                                   "a car sliding more than filter.nhc allows, or a wrong mounting_rpy_deg)",
                               est, static_cast<std::int64_t>(r.aids.nhc_rejections)});
  if (r.aids.odometer_rejections > 0)
    result.warnings.push_back({"odometer_rejected",
                               std::to_string(r.aids.odometer_rejections) + " of " +
                                   std::to_string(r.aids.odometer_updates + r.aids.odometer_rejections) +
                                   " odometer intervals were not applied (their chi-square gate, or an interval outside the "
                                   "filter's state history or [min, max]: nav/odometer.hpp)",
                               est, static_cast<std::int64_t>(r.aids.odometer_rejections)});
  if (r.aids.zupt_refusals > 0)
    result.warnings.push_back({"zupt_refused",
                               std::to_string(r.aids.zupt_refusals) + " windows called stationary got no zero-velocity update "
                                   "(the filter's speed above filter.zupt.max_speed_mps, or the gate: nav/zupt.hpp)",
                               est, static_cast<std::int64_t>(r.aids.zupt_refusals)});

  if (r.yaw_bank && !r.yaw_bank_resolved)
    result.warnings.push_back({"yaw_bank_unresolved",
                               std::isnan(r.yaw_bank_t) ? "the yaw bank never resolved: the heading is the filter's own"
                                                        : "the yaw bank gave up at its maximum duration: the heading is the filter's own",
                               cfg.filter.estimators.front(), 1});

  nlohmann::json j;
  j["name"] = cfg.name;
  j["config"] = fileJson(config_file.string());
  j["git_commit"] = gitCommit(sourceDir());
  j["files"] = {{"imu_log", fileJson(cfg.imu_file)}, {"gnss_log", fileJson(cfg.gnss_file)}};
  if (cfg.reference_file) j["files"]["reference_log"] = fileJson(*cfg.reference_file);
  j["estimator"] = cfg.filter.estimators.front();
  {
    // What the filter ran with, SI per body axis: the config's keys where given, else the noise
    // rule's values (sim/effective_error.hpp), so a derived tuning can be read and reused.
    const nav::FilterConfig& f = r.filter;
    const auto v3 = [](const Eigen::Vector3d& v) { return nlohmann::json{jsonNumber(v.x()), jsonNumber(v.y()), jsonNumber(v.z())}; };
    j["filter_noise"] = {{"source", cfg.filter.gyro_arw || cfg.filter.accel_vrw || cfg.filter.gyro_gm_sigma || cfg.filter.accel_gm_sigma
                                        ? "the config's filter keys, the rest by the noise rule"
                                        : "the noise rule from the imu: block and the log's motion (no filter noise key)"},
                         {"gyro_arw_rad_rts", v3(f.imu.gyro_arw)},
                         {"accel_vrw_mps_rts", v3(f.imu.accel_vrw)},
                         {"gyro_drift_sigma_radps", v3(f.imu.gyro_drift.sigma)},
                         {"gyro_drift_tau_s", v3(f.imu.gyro_drift.tau)},
                         {"accel_bias_sigma_mps2", v3(f.imu.accel_bias.sigma)},
                         {"accel_bias_tau_s", v3(f.imu.accel_bias.tau)},
                         {"p0_gyro_drift_radps", v3(f.p0.gyro_drift)},
                         {"p0_accel_bias_mps2", v3(f.p0.accel_bias)},
                         {"q_scale", {{"velocity", f.q_scale_velocity}, {"attitude", f.q_scale_attitude},
                                      {"gyro", f.q_scale_gyro}, {"accel", f.q_scale_accel}}},
                         {"gps_min_pos_sigma_m", f.gps_min_pos_sigma},
                         {"gps_min_vel_sigma_mps", f.gps_min_vel_sigma}};
  }
  j["time"] = {{"base", "the logs' common time scale [s]; outages, output.start_s and end_s count from first_imu_s, "
                       "--outage-at takes this time itself"},
               {"first_imu_s", r.t_first},
               {"filter_start_s", r.t_start},
               {"last_imu_s", r.t_last},
               {"levelling_s", r.level_duration},
               {"start_pitch_deg", r.start_attitude.pitch * kRadToDeg},
               {"start_roll_deg", r.start_attitude.roll * kRadToDeg},
               {"start_azimuth_deg", r.start_attitude.azimuth * kRadToDeg},
               {"start_azimuth_sigma_deg", r.azimuth_sigma * kRadToDeg}};
  j["imu"] = {{"records", r.imu_records}, {"filter_epochs", r.imu_epochs}, {"rows_written", r.rows}};
  j["gnss"] = {{"fixes", r.gnss_fixes},       {"dropped", r.gnss_dropped},   {"in_outage", r.gnss_in_outage},
               {"accepted", r.gnss_accepted}, {"rejected_by_gate", r.gnss_rejected}, {"resets_to_fix", r.gnss_resets}, {"failed", r.gnss_failed}};
  nlohmann::json problems = {{"count", r.issues.count()}, {"by_kind", r.issues.countsByKind()}};
  problems["first"] = nlohmann::json::array();
  for (const auto& e : r.issues.first())
    problems["first"].push_back({{"file", e.file}, {"line", e.line}, {"kind", e.kind}, {"message", e.message}});
  j["log_problems"] = problems;
  if (r.filter.nhc.on)
    j["nhc"] = {{"updates", r.aids.nhc_updates}, {"rejected", r.aids.nhc_rejections}, {"left_to_zupt", r.aids.nhc_at_stops},
                {"spaced_at_rest", r.aids.nhc_rest_spaced}};
  if (r.filter.odometer.on)
    j["odometer"] = {{"updates", r.aids.odometer_updates}, {"rejected", r.aids.odometer_rejections},
                     {"before_start", r.odometer_before_start},
                     {"between_windows", r.aids.odometer_gap_readings}, {"broken_windows", r.aids.odometer_broken_readings},
                     {"spaced_at_rest", r.aids.odometer_rest_spaced}};
  if (r.filter.zupt.on)
    j["stop_detector"] = {{"windows", r.aids.windows}, {"stationary", r.aids.stationary_windows},
                          {"zupt_refused", r.aids.zupt_refusals}, {"rate_only", r.aids.zupt_rate_only}};
  if (r.yaw_bank)
    j["yaw_bank"] = {{"resolved", r.yaw_bank_resolved}, {"t_s", jsonNumber(r.yaw_bank_t)},
                     {"heading_reset", r.yaw_bank_reset}, {"disagreement_deg", jsonNumber(r.yaw_bank_disagreement * 180.0 / std::numbers::pi)}};
  j["run"] = {{"wall_s", r.wall_s},
              {"cpu_s", r.cpu_s},
              {"imu_epochs_per_s", r.epochsPerSecond()},
              {"imu_epochs_per_cpu_s", r.epochsPerCpuSecond()}};
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& w : r.outages) outs.push_back({{"start_s", w.start}, {"duration_s", w.duration}});
  j["outage_windows"] = outs;
  j["warnings"] = warningsJson(result.warnings);
  if (r.has_reference) {
    j["errors"] = {{"all", errorStatsJson(r.all)},
                   {"gps_available", errorStatsJson(r.gps_available)},
                   {"in_outage", errorStatsJson(r.in_outage)}};
    nlohmann::json drift = nlohmann::json::array();
    for (const auto& d : r.drifts)
      drift.push_back({{"start_s", d.start},
                       {"duration_s", d.duration},
                       {"reference_epochs", d.reference_epochs},
                       {"end_h_err_m", jsonNumber(d.end_h_err_m)},
                       {"max_h_err_m", jsonNumber(d.max_h_err_m)},
                       {"end_v_err_m", jsonNumber(d.end_v_err_m)},
                       {"end_sigma_h_m", jsonNumber(d.end_sigma_h_m)},
                       {"end_nees_h", jsonNumber(d.end_nees_h)}});
    j["outage_drift"] = drift;
    j["statistics_interval_s"] = jsonNumber(r.statistics_interval);
    j["rms_max_h_drift_m"] = jsonNumber(r.rms_max_drift_m);
    // The Monte Carlo's per-estimator blocks, from one "trial" against the reference.
    nlohmann::json e;
    if (r.epochs) e["epochs"] = epochSummaryJson(*r.epochs);
    if (r.outage_summary) e["outages"] = outageSummaryJson(*r.outage_summary);
    j["estimators"] = {{cfg.filter.estimators.front(), e}};
  }
  rd.commitMarker(j);  // summary.json, last, with the run id and the manifest in "run"

  char line[640];
  s << cfg.name << ": " << r.imu_epochs << " IMU epochs, " << r.gnss_accepted << " GNSS updates ("
            << r.gnss_rejected << " gated out (" << r.gnss_resets << " of them reset the filter to the fix), "
            << r.gnss_in_outage << " in outages)\n";
  std::snprintf(line, sizeof line, "speed: %.0f IMU epochs/s wall (%.3f s), %.0f per CPU second; solution written at %s\n",
                r.epochsPerSecond(), r.wall_s, r.epochsPerCpuSecond(),
                opt.output_interval.value_or(cfg.output_interval) > 0.0 ? "the output interval" : "every IMU epoch");
  s << line;
  std::snprintf(line, sizeof line,
                "time base: the logs' own clock; first IMU record at t = %.3f s, the filter started at %.3f s (%.3f s "
                "in); --outage and output times count from the first record, --outage-at takes t itself\n",
                r.t_first, r.t_start, r.t_start - r.t_first);
  s << line;
  s << r.issues.summary() << "\n";
  if (r.filter.odometer.on) {
    std::snprintf(line, sizeof line, "odometer: %llu intervals applied, %llu rejected, %zu before the start\n",
                  static_cast<unsigned long long>(r.aids.odometer_updates),
                  static_cast<unsigned long long>(r.aids.odometer_rejections), r.odometer_before_start);
    s << line;
  }
  if (r.filter.nhc.on || r.filter.zupt.on) {
    std::snprintf(line, sizeof line, "land-vehicle aids: NHC %llu updates, %llu rejected; stop detector %llu of %llu windows stationary, %llu without a ZUPT\n",
                  static_cast<unsigned long long>(r.aids.nhc_updates), static_cast<unsigned long long>(r.aids.nhc_rejections),
                  static_cast<unsigned long long>(r.aids.stationary_windows), static_cast<unsigned long long>(r.aids.windows),
                  static_cast<unsigned long long>(r.aids.zupt_refusals));
    s << line;
  }
  if (r.yaw_bank) {
    if (r.yaw_bank_resolved)
      std::snprintf(line, sizeof line, "yaw bank: resolved at t = %.3f s (%.1f s after the start); the filter's heading %s (it was %.1f deg off the bank's)\n",
                    r.yaw_bank_t, r.yaw_bank_t - r.t_start, r.yaw_bank_reset ? "was reset to it" : "was kept",
                    r.yaw_bank_disagreement * 180.0 / std::numbers::pi);
    else if (std::isnan(r.yaw_bank_t))
      std::snprintf(line, sizeof line, "yaw bank: never resolved; the heading is the filter's own\n");
    else
      std::snprintf(line, sizeof line, "yaw bank: gave up at its maximum duration (t = %.3f s); the heading is the filter's own\n",
                    r.yaw_bank_t);
    s << line;
  }
  if (r.has_reference) {
    const auto pr = [&](const char* what, const replay::ErrorStats& st) {
      if (st.count == 0) return;
      std::snprintf(line, sizeof line,
                    "  %-14s %6lld epochs  horizontal RMS %.3f P95 %.3f max %.3f m  vertical RMS %.3f m  velocity "
                    "RMS %.3f m/s\n",
                    what, static_cast<long long>(st.count), st.h_rms, st.h_p95, st.h_max, st.v_rms, st.vel_rms);
      s << line;
    };
    s << "errors against the reference:\n";
    pr("all", r.all);
    pr("GNSS available", r.gps_available);
    pr("in outage", r.in_outage);
    for (const auto& d : r.drifts) {
      std::snprintf(line, sizeof line,
                    "  outage %g s at %g s: horizontal drift end %.3f m, max %.3f m; vertical end %.3f m; the filter's "
                    "sigma_h at the end %.3f m, NEES_h %.2f (2 dof)\n",
                    d.duration, d.start, d.end_h_err_m, d.max_h_err_m, d.end_v_err_m, d.end_sigma_h_m, d.end_nees_h);
      s << line;
    }
    if (!r.drifts.empty()) {
      std::snprintf(line, sizeof line, "  RMS over outages of the maximum horizontal drift: %.3f m\n", r.rms_max_drift_m);
      s << line;
    }
  }
  s << "-> " << (dir / "solution.csv").string() << ", " << (dir / "summary.json").string() << "\n";
  result.summary = std::move(j);
  result.report = s.str();
  return result;
}

}  // namespace study
