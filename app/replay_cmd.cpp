// insmc replay: recorded IMU and GNSS logs through the flight filter (replay/replay.hpp).
//
// Writes OUT/solution.csv (every output epoch, units in the column names) and OUT/summary.json
// (provenance, log problems, speed and, with a reference, the error statistics and the outage
// table in the Monte Carlo's form; its "run" names the run and lists solution.csv), both
// atomically, into a directory locked for the replay (study/result_dir.hpp); prints the log-problem summary, the IMU
// epochs per second and the errors.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "study/result_dir.hpp"
#include "study/run_files.hpp"
#include "replay/replay.hpp"
#include "sim/scenario_io.hpp"

namespace app {

using namespace study;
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

CommandAction addReplayCommand(CLI::App& root) {
  struct Options {
    std::string config;
    std::optional<std::string> out_dir;
    std::vector<std::string> outages;
    std::optional<double> interval;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand(
      "replay", "Replay recorded IMU and GNSS logs through the flight filter; write solution.csv and summary.json");
  cmd->add_option("--config", o->config, "Replay config YAML (scenarios/replay/*.yaml)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out_dir, "Output directory (default: results/replay/<config name>/)");
  cmd->add_option("--outage", o->outages,
                  "Remove GNSS over START:DURATION [s, from the first IMU record]; repeatable");
  cmd->add_option("--interval", o->interval, "Output interval [s] (default: the config's; 0 = every IMU epoch)")
      ->check(CLI::NonNegativeNumber);
  return [cmd, o]() -> int {
    if (!*cmd) return -1;
    const replay::ReplayConfig cfg = replay::loadReplayConfig(o->config);
    replay::ReplayOptions opt;
    for (const std::string& s : o->outages) {
      try {
        opt.extra_outages.push_back(replay::parseOutage(s));
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(e.what());
      }
    }
    opt.output_interval = o->interval;
    const fs::path dir = o->out_dir ? fs::path(*o->out_dir) : fs::path("results") / "replay" / cfg.name;
    // Locked, and the previous replay's files removed, before the logs are read
    // (study/result_dir.hpp).
    ResultDir rd(dir, "summary.json");
    rd.clean();

    AtomicFile csv(dir / "solution.csv");
    std::ostream& out = csv.stream();
    const replay::ReplayResult r =
        replay::runReplay(cfg, opt, [&out](std::string_view chunk) { out.write(chunk.data(), static_cast<std::streamsize>(chunk.size())); });
    csv.commit();

    nlohmann::json j;
    j["name"] = cfg.name;
    j["config"] = fileJson(o->config);
    j["git_commit"] = gitCommit(sourceDir());
    j["files"] = {{"imu_log", fileJson(cfg.imu_file)}, {"gnss_log", fileJson(cfg.gnss_file)}};
    if (cfg.reference_file) j["files"]["reference_log"] = fileJson(*cfg.reference_file);
    j["estimator"] = cfg.filter.estimators.front();
    j["time"] = {{"first_imu_s", r.t_first},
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
    j["run"] = {{"wall_s", r.wall_s},
                {"cpu_s", r.cpu_s},
                {"imu_epochs_per_s", r.epochsPerSecond()},
                {"imu_epochs_per_cpu_s", r.epochsPerCpuSecond()}};
    nlohmann::json outs = nlohmann::json::array();
    for (const auto& w : r.outages) outs.push_back({{"start_s", w.start}, {"duration_s", w.duration}});
    j["outage_windows"] = outs;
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
                         {"end_v_err_m", jsonNumber(d.end_v_err_m)}});
      j["outage_drift"] = drift;
      j["rms_max_h_drift_m"] = jsonNumber(r.rms_max_drift_m);
      // The Monte Carlo's per-estimator blocks, from one "trial" against the reference.
      nlohmann::json e;
      if (r.epochs) e["epochs"] = epochSummaryJson(*r.epochs);
      if (r.outage_summary) e["outages"] = outageSummaryJson(*r.outage_summary);
      j["estimators"] = {{cfg.filter.estimators.front(), e}};
    }
    rd.commitMarker(j);  // summary.json, last, with the run id and the manifest in "run"

    char line[512];
    std::cout << cfg.name << ": " << r.imu_epochs << " IMU epochs, " << r.gnss_accepted << " GNSS updates ("
              << r.gnss_rejected << " gated out (" << r.gnss_resets << " of them reset the filter to the fix), "
              << r.gnss_in_outage << " in outages)\n";
    std::snprintf(line, sizeof line, "speed: %.0f IMU epochs/s wall (%.3f s), %.0f per CPU second; solution written at %s\n",
                  r.epochsPerSecond(), r.wall_s, r.epochsPerCpuSecond(),
                  opt.output_interval.value_or(cfg.output_interval) > 0.0 ? "the output interval" : "every IMU epoch");
    std::cout << line;
    std::cout << r.issues.summary() << "\n";
    if (r.has_reference) {
      const auto pr = [&](const char* what, const replay::ErrorStats& s) {
        if (s.count == 0) return;
        std::snprintf(line, sizeof line,
                      "  %-14s %6lld epochs  horizontal RMS %.3f P95 %.3f max %.3f m  vertical RMS %.3f m  velocity "
                      "RMS %.3f m/s\n",
                      what, static_cast<long long>(s.count), s.h_rms, s.h_p95, s.h_max, s.v_rms, s.vel_rms);
        std::cout << line;
      };
      std::cout << "errors against the reference:\n";
      pr("all", r.all);
      pr("GNSS available", r.gps_available);
      pr("in outage", r.in_outage);
      for (const auto& d : r.drifts) {
        std::snprintf(line, sizeof line, "  outage %g s at %g s: horizontal drift end %.3f m, max %.3f m; vertical end %.3f m\n",
                      d.duration, d.start, d.end_h_err_m, d.max_h_err_m, d.end_v_err_m);
        std::cout << line;
      }
      if (!r.drifts.empty()) {
        std::snprintf(line, sizeof line, "  RMS over outages of the maximum horizontal drift: %.3f m\n", r.rms_max_drift_m);
        std::cout << line;
      }
    }
    std::cout << "-> " << (dir / "solution.csv").string() << ", " << (dir / "summary.json").string() << "\n";
    return 0;
  };
}

}  // namespace app
