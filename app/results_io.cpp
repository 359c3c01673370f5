#include "app/results_io.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "mc/cluster.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <cstring>
#include <cerrno>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "analysis/consistency.hpp"
#include "nav/nav.hpp"
#include "sim/gps_model.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

#ifndef INSMC_SOURCE_DIR
#define INSMC_SOURCE_DIR "."
#endif

namespace app {

namespace fs = std::filesystem;
using analysis::Channel;
using analysis::NeesGroup;
using analysis::index;

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

[[noreturn]] void ioFail(const fs::path& p, const std::string& what) {
  throw std::runtime_error(p.string() + ": " + what);
}

}  // namespace

// ---- Provenance ----

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string fileFnv1a64Hex(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) ioFail(file, "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) ioFail(file, "read error");
  return hex64(fnv1a64(ss.str()));
}

std::string gitCommit(const fs::path& dir) {
  std::string quoted = "'";
  for (const char c : dir.string()) quoted += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const std::string cmd = "git -C " + quoted + " rev-parse HEAD 2>/dev/null";
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "unknown";
  std::string out;
  char buf[128];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (rc != 0 || out.size() != 40) return "unknown";
  return out;
}

fs::path sourceDir() {
  if (const char* e = std::getenv("INSMC_SOURCE_DIR"); e && *e) return e;
  return INSMC_SOURCE_DIR;
}

std::string reportPython() {
  if (const char* e = std::getenv("INSMC_PYTHON"); e && *e) return e;
  return "/usr/bin/python3";
}

std::string runReportScript(const std::string& python, const std::string& script, const std::vector<std::string>& args) {
  const fs::path path = sourceDir() / "analysis" / "report" / script;
  std::vector<std::string> words = {python, path.string()};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  // What this process printed so far comes before what the script prints.
  std::cout.flush();
  std::fflush(stdout);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) return "cannot start " + python + " for " + path.string() + ": " + std::strerror(rc);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return path.string() + ": waitpid: " + std::strerror(errno);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  return path.string() + " failed (" +
         (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : "signal " + std::to_string(WTERMSIG(status))) +
         ")";
}

// ---- Atomic files ----

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  const fs::path dir = target_.parent_path();
  std::string name = ".";  // appended piecewise: "." + string trips GCC 12's -Wrestrict false positive
  name += target_.filename().string();
  name += ".tmp";
  tmp_ = (dir.empty() ? fs::path(".") : dir) / name;
  if (!dir.empty()) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) ioFail(dir, "cannot create directory: " + ec.message());
  }
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) ioFail(tmp_, "cannot open for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) ioFail(tmp_, "write error");
  out_.close();
  if (out_.fail()) ioFail(tmp_, "close failed");
  std::error_code ec;
  fs::rename(tmp_, target_, ec);
  if (ec) ioFail(target_, "cannot rename " + tmp_.string() + ": " + ec.message());
  committed_ = true;
}

void writeFileAtomic(const fs::path& target, std::string_view content) {
  AtomicFile f(target);
  f.stream().write(content.data(), static_cast<std::streamsize>(content.size()));
  f.commit();
}

// ---- Formatting ----

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

nlohmann::json jsonNumber(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string csvLine(const std::vector<std::string>& fields) {
  std::string s;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) s += ',';
    s += fields[i];
  }
  s += '\n';
  return s;
}

// ---- epochs.csv ----

const std::vector<std::string>& epochsCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "estimator", "trials", "in_outage",
      "rms_pos_h_m", "rms_pos_v_m", "mean_pos_e_m", "mean_pos_n_m", "mean_pos_u_m",
      "sigma_pos_h_m", "sigma_pos_v_m",
      "rms_vel_mps", "sigma_vel_mps", "rms_att_deg", "sigma_att_deg",
      "anees_state", "anees_state_dof", "anees_state_lo", "anees_state_hi",
      "anees_pos", "anees_pos_lo", "anees_pos_hi",
      "anees_vel", "anees_vel_lo", "anees_vel_hi",
      "anees_att", "anees_att_lo", "anees_att_hi",
      "anis", "anis_dof", "anis_lo", "anis_hi",
      "mean_gyro_x_dph", "mean_gyro_y_dph", "mean_gyro_z_dph", "rms_gyro_x_dph", "rms_gyro_y_dph", "rms_gyro_z_dph",
      "sigma_gyro_x_dph", "sigma_gyro_y_dph", "sigma_gyro_z_dph",
      "mean_accel_x_mg", "mean_accel_y_mg", "mean_accel_z_mg", "rms_accel_x_mg", "rms_accel_y_mg", "rms_accel_z_mg",
      "sigma_accel_x_mg", "sigma_accel_y_mg", "sigma_accel_z_mg"};
  return cols;
}

void writeEpochsCsv(std::ostream& out, const std::vector<std::string>& names,
                    const std::vector<analysis::EpochStatisticsSummary>& sums) {
  out << csvLine(epochsCsvColumns());
  std::size_t n_epochs = 0;
  for (const auto& s : sums) n_epochs = std::max(n_epochs, s.epochs.size());
  const auto dofPerRun = [](const analysis::ChiSquareStats& c) {
    return c.count > 0 ? fmt(static_cast<double>(c.dof) / static_cast<double>(c.count)) : std::string("nan");
  };
  for (std::size_t k = 0; k < n_epochs; ++k) {
    for (std::size_t i = 0; i < sums.size(); ++i) {
      if (k >= sums[i].epochs.size()) continue;
      const analysis::EpochSummary& e = sums[i].epochs[k];
      if (e.records == 0) continue;
      const auto& ch = e.channels;
      const auto& st = e.nees[index(NeesGroup::kState)];
      const auto& po = e.nees[index(NeesGroup::kPosition)];
      const auto& ve = e.nees[index(NeesGroup::kVelocity)];
      const auto& at = e.nees[index(NeesGroup::kAttitude)];
      const std::string outage = e.inOutage() ? "1" : (e.gpsAvailable() ? "0" : "mixed");
      out << csvLine({fmt(e.t), names[i], std::to_string(e.records), outage,
                      fmt(ch[index(Channel::kPosHorizontal)].rms), fmt(ch[index(Channel::kPosU)].rms),
                      fmt(ch[index(Channel::kPosE)].mean), fmt(ch[index(Channel::kPosN)].mean),
                      fmt(ch[index(Channel::kPosU)].mean),
                      fmt(ch[index(Channel::kPosHorizontal)].sigma_rms), fmt(ch[index(Channel::kPosU)].sigma_rms),
                      fmt(ch[index(Channel::kVelNorm)].rms), fmt(ch[index(Channel::kVelNorm)].sigma_rms),
                      fmt(ch[index(Channel::kAttNorm)].rms), fmt(ch[index(Channel::kAttNorm)].sigma_rms),
                      fmt(st.average), dofPerRun(st), fmt(st.lower), fmt(st.upper),
                      fmt(po.average), fmt(po.lower), fmt(po.upper),
                      fmt(ve.average), fmt(ve.lower), fmt(ve.upper),
                      fmt(at.average), fmt(at.lower), fmt(at.upper),
                      fmt(e.nis.average), dofPerRun(e.nis), fmt(e.nis.lower), fmt(e.nis.upper),
                      fmt(ch[index(Channel::kGyroX)].mean), fmt(ch[index(Channel::kGyroY)].mean),
                      fmt(ch[index(Channel::kGyroZ)].mean), fmt(ch[index(Channel::kGyroX)].rms),
                      fmt(ch[index(Channel::kGyroY)].rms), fmt(ch[index(Channel::kGyroZ)].rms),
                      fmt(ch[index(Channel::kGyroX)].sigma_rms), fmt(ch[index(Channel::kGyroY)].sigma_rms),
                      fmt(ch[index(Channel::kGyroZ)].sigma_rms),
                      fmt(ch[index(Channel::kAccelX)].mean), fmt(ch[index(Channel::kAccelY)].mean),
                      fmt(ch[index(Channel::kAccelZ)].mean), fmt(ch[index(Channel::kAccelX)].rms),
                      fmt(ch[index(Channel::kAccelY)].rms), fmt(ch[index(Channel::kAccelZ)].rms),
                      fmt(ch[index(Channel::kAccelX)].sigma_rms), fmt(ch[index(Channel::kAccelY)].sigma_rms),
                      fmt(ch[index(Channel::kAccelZ)].sigma_rms)});
    }
  }
}

// ---- trials.csv ----

std::vector<std::string> trialsCsvColumns(const std::vector<std::string>& names, std::size_t outages) {
  std::vector<std::string> c = {"trial", "seed"};
  for (const std::string& n : names) {
    c.push_back(n + ".end_h_err_m");
    c.push_back(n + ".end_v_err_m");
    c.push_back(n + ".rms_h_err_m");
    c.push_back(n + ".mean_nees");
    for (std::size_t w = 0; w < outages; ++w) c.push_back(n + ".outage" + std::to_string(w) + "_end_h_err_m");
  }
  return c;
}

std::string trialsCsvRow(const mc::TrialRow& row) {
  std::vector<std::string> f = {std::to_string(row.trial), std::to_string(row.seed)};
  for (const mc::TrialEstimatorRow& e : row.estimators) {
    f.push_back(fmt(e.end_h_err_m));
    f.push_back(fmt(e.end_v_err_m));
    f.push_back(fmt(e.rms_h_err_m));
    f.push_back(fmt(e.mean_nees));
    for (const double v : e.outage_end_h_err_m) f.push_back(fmt(v));
  }
  return csvLine(f);
}

// ---- outage_curves.csv ----

const std::vector<std::string>& outageCurvesCsvColumns() {
  static const std::vector<std::string> cols = {"estimator", "window", "start_s", "duration_s", "offset_s", "t_s",
                                                "count", "p50_m", "p95_m", "max_m"};
  return cols;
}

void writeOutageCurvesCsv(std::ostream& out, const std::vector<std::string>& names,
                          const std::vector<analysis::OutageSummary>& sums) {
  out << csvLine(outageCurvesCsvColumns());
  for (std::size_t i = 0; i < sums.size(); ++i)
    for (std::size_t w = 0; w < sums[i].windows.size(); ++w) {
      const analysis::OutageWindowSummary& win = sums[i].windows[w];
      for (const analysis::CurvePoint& p : win.curve)
        out << csvLine({names[i], std::to_string(w), fmt(win.start), fmt(win.duration), fmt(p.offset),
                        fmt(win.start + p.offset), std::to_string(p.horizontal.count), fmt(p.horizontal.p50),
                        fmt(p.horizontal.p95), fmt(p.horizontal.max)});
    }
}

// ---- trajectory.csv and gps_fixes.csv ----

const std::vector<std::string>& trajectoryCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "estimator", "in_outage",
      "true_e_m", "true_n_m", "true_u_m", "est_e_m", "est_n_m", "est_u_m",
      "err_h_m", "sigma_pos_e_m", "sigma_pos_n_m",
      "gyro_err_x_dph", "gyro_err_y_dph", "gyro_err_z_dph", "gyro_sigma_x_dph", "gyro_sigma_y_dph", "gyro_sigma_z_dph",
      "accel_err_x_mg", "accel_err_y_mg", "accel_err_z_mg", "accel_sigma_x_mg", "accel_sigma_y_mg", "accel_sigma_z_mg"};
  return cols;
}

const std::vector<std::string>& gpsFixesCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "t_arrival_s", "e_m", "n_m", "u_m", "vE_mps", "vN_mps", "vU_mps",
      "sigma_e_m", "sigma_n_m", "sigma_u_m", "err_e_m", "err_n_m", "err_u_m", "outlier"};
  return cols;
}

std::size_t writeTrialTrajectory(const sim::Scenario& sc, const sim::Trajectory& truth, const mc::TrialOptions& opt,
                                 std::uint32_t trial, const fs::path& dir) {
  const std::vector<mc::EstimatorSpec> specs = mc::estimatorsOf(sc);
  // Origin: the truth's first sample, the point the vehicle aligns at.
  const nav::NavState& o = truth[0].state;
  const auto enu = [&](double lat, double lon, double h) { return nav::earth::enuOffset(o.lat, o.lon, o.h, lat, lon, h); };

  AtomicFile traj(dir / "trajectory.csv");
  traj.stream() << csvLine(trajectoryCsvColumns());
  std::size_t rows = 0;
  mc::runTrial(sc, truth, specs, trial, opt, [&](const mc::TrialEpoch& ep) {
    // The same record the Monte Carlo folds, so err_h_m and the sensor columns are the run's.
    const analysis::EpochRecord r = mc::toRecord(ep, static_cast<std::int64_t>(trial));
    const Eigen::Vector3d t = enu(ep.truth.lat, ep.truth.lon, ep.truth.h);
    const Eigen::Vector3d e = enu(ep.estimate.lat, ep.estimate.lon, ep.estimate.h);
    std::vector<std::string> v = {fmt(ep.t), specs[static_cast<std::size_t>(ep.estimator)].name, ep.in_outage ? "1" : "0",
                                  fmt(t.x()), fmt(t.y()), fmt(t.z()), fmt(e.x()), fmt(e.y()), fmt(e.z()),
                                  fmt(r.horizontalError()), fmt(r.pos_sigma_enu_m[0]), fmt(r.pos_sigma_enu_m[1])};
    for (const auto* a : {&r.gyro_err_b_dph, &r.gyro_sigma_b_dph, &r.accel_err_b_mg, &r.accel_sigma_b_mg})
      for (const double x : *a) v.push_back(fmt(x));
    traj.stream() << csvLine(v);
    ++rows;
  });

  AtomicFile fixes(dir / "gps_fixes.csv");
  fixes.stream() << csvLine(gpsFixesCsvColumns());
  sim::GpsSynthesizer gps(sc.gps, truth, sc.seed, trial);  // the trial's own streams: the fixes it received
  sim::GpsMeasurement m;
  while (gps.next(m)) {
    const Eigen::Vector3d p = enu(m.fix.lat, m.fix.lon, m.fix.h);
    fixes.stream() << csvLine({fmt(m.fix.t), fmt(m.t_arrival), fmt(p.x()), fmt(p.y()), fmt(p.z()), fmt(m.fix.v_l.x()),
                               fmt(m.fix.v_l.y()), fmt(m.fix.v_l.z()), fmt(m.fix.pos_std_enu.x()),
                               fmt(m.fix.pos_std_enu.y()), fmt(m.fix.pos_std_enu.z()), fmt(m.pos_error_enu.x()),
                               fmt(m.pos_error_enu.y()), fmt(m.pos_error_enu.z()), m.outlier ? "1" : "0"});
  }
  traj.commit();
  fixes.commit();
  return rows;
}

// ---- summary.json ----

nlohmann::json insideFractionsJson(const analysis::InsideFractions& f) {
  const auto one = [](const analysis::InsideFraction& x) {
    return nlohmann::json{{"epochs", x.epochs}, {"inside", x.inside}, {"fraction", jsonNumber(x.fraction)}};
  };
  return {{"all", one(f.all)}, {"in_outage", one(f.in_outage)}, {"gps_available", one(f.gps_available)}};
}

nlohmann::json epochSummaryJson(const analysis::EpochStatisticsSummary& s) {
  nlohmann::json j;
  j["t0_s"] = s.t0;
  j["dt_s"] = s.dt;
  j["confidence"] = s.confidence;
  j["trials"] = s.trials;
  j["epochs"] = s.epochs.size();
  nlohmann::json anees;
  for (std::size_t g = 0; g < analysis::kNeesGroups; ++g)
    anees[analysis::toString(static_cast<NeesGroup>(g))] = insideFractionsJson(s.anees[g]);
  j["anees_inside"] = anees;
  j["anis_inside"] = insideFractionsJson(s.anis);
  // Mean over epochs (with a value) of the across-trial RMS of each channel, and of the filter's
  // RMS sigma of the same channel: the two should agree for a consistent filter.
  nlohmann::json rms, sig;
  for (std::size_t c = 0; c < analysis::kChannels; ++c) {
    double sum = 0, ssum = 0;
    std::int64_t n = 0, sn = 0;
    for (const auto& e : s.epochs) {
      if (std::isfinite(e.channels[c].rms)) sum += e.channels[c].rms, ++n;
      if (std::isfinite(e.channels[c].sigma_rms)) ssum += e.channels[c].sigma_rms, ++sn;
    }
    const std::string name = analysis::toString(static_cast<Channel>(c));
    rms[name] = jsonNumber(n > 0 ? sum / static_cast<double>(n) : analysis::kNaN);
    sig[name] = jsonNumber(sn > 0 ? ssum / static_cast<double>(sn) : analysis::kNaN);
  }
  j["mean_rms_over_epochs"] = rms;
  j["mean_sigma_rms_over_epochs"] = sig;
  // The failed NEES solves, summed over epochs (should be 0).
  nlohmann::json failed;
  for (std::size_t g = 0; g < analysis::kNeesGroups; ++g) {
    std::int64_t f = 0;
    for (const auto& e : s.epochs) f += e.nees[g].failed;
    failed[analysis::toString(static_cast<NeesGroup>(g))] = f;
  }
  j["nees_failed"] = failed;
  return j;
}

nlohmann::json outageSummaryJson(const analysis::OutageSummary& s) {
  nlohmann::json j;
  j["recovery_hold_epochs"] = s.hold_epochs;
  nlohmann::json windows = nlohmann::json::array();
  for (const auto& w : s.windows) {
    nlohmann::json wj;
    wj["start_s"] = w.start;
    wj["duration_s"] = w.duration;
    wj["first_epoch"] = w.first_epoch;
    wj["end_epoch"] = w.end_epoch;
    nlohmann::json cps = nlohmann::json::array();
    for (const auto& c : w.checkpoints) {
      const auto pct = [](const analysis::PercentileStats& p) {
        return nlohmann::json{{"count", p.count}, {"p50_m", jsonNumber(p.p50)}, {"p95_m", jsonNumber(p.p95)}, {"max_m", jsonNumber(p.max)}};
      };
      cps.push_back({{"checkpoint", std::isnan(c.nominal_offset) ? std::string("end") : fmt(c.nominal_offset) + " s"},
                     {"nominal_offset_s", jsonNumber(c.nominal_offset)},
                     {"offset_s", jsonNumber(c.offset)},
                     {"epoch", c.epoch},
                     {"horizontal", pct(c.horizontal)},
                     {"vertical", pct(c.vertical)}});
    }
    wj["checkpoints"] = cps;
    // The drift curve, column-wise (one entry per epoch into the outage; outage_curves.csv has it too).
    nlohmann::json off = nlohmann::json::array(), cnt = nlohmann::json::array(), p50 = nlohmann::json::array(),
                   p95 = nlohmann::json::array(), mx = nlohmann::json::array();
    for (const auto& p : w.curve) {
      off.push_back(p.offset);
      cnt.push_back(p.horizontal.count);
      p50.push_back(jsonNumber(p.horizontal.p50));
      p95.push_back(jsonNumber(p.horizontal.p95));
      mx.push_back(jsonNumber(p.horizontal.max));
    }
    wj["curve"] = {{"offset_s", off}, {"count", cnt}, {"p50_m", p50}, {"p95_m", p95}, {"max_m", mx}};
    nlohmann::json mn, rec;
    for (std::size_t g = 0; g < analysis::kNeesGroups; ++g) {
      const std::string name = analysis::toString(static_cast<NeesGroup>(g));
      mn[name] = {{"count", w.mean_nees[g].count}, {"mean", jsonNumber(w.mean_nees[g].mean)}, {"mean_dof", jsonNumber(w.mean_nees[g].mean_dof)}};
      rec[name] = {{"time_s", jsonNumber(w.recovery[g].time)}, {"epoch", w.recovery[g].epoch}};
    }
    wj["mean_nees"] = mn;
    wj["recovery"] = rec;
    windows.push_back(wj);
  }
  j["windows"] = windows;
  return j;
}

nlohmann::json table1Json(const std::vector<Table1Row>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rows)
    a.push_back({{"estimator", r.estimator},
                 {"rate", r.rate},
                 {"start_lat_deg", jsonNumber(r.start_lat_deg)},
                 {"start_lon_deg", jsonNumber(r.start_lon_deg)},
                 {"median_end_lat_deg", jsonNumber(r.median_end_lat_deg)},
                 {"median_end_lon_deg", jsonNumber(r.median_end_lon_deg)},
                 {"median_end_err_m", jsonNumber(r.median_end_err_m)},
                 {"median_rms_err_m", jsonNumber(r.median_rms_err_m)}});
  return a;
}

std::string table1Text(const std::vector<Table1Row>& rows) {
  std::ostringstream s;
  s << "Table 1 (paper_drive; medians over the trials)\n";
  char line[256];
  std::snprintf(line, sizeof line, "  %-12s %-20s %-22s %-22s %12s %12s\n", "estimator", "rate", "start lat/lon [deg]",
                "end lat/lon [deg]", "end err [m]", "RMS err [m]");
  s << line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "  %-12s %-20s %10.6f %10.6f  %10.6f %10.6f  %12.2f %12.2f\n", r.estimator.c_str(),
                  r.rate.c_str(), r.start_lat_deg, r.start_lon_deg, r.median_end_lat_deg, r.median_end_lon_deg,
                  r.median_end_err_m, r.median_rms_err_m);
    s << line;
  }
  return s.str();
}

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
                         const analysis::OutageSummary& os) {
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

RunOutput runScenario(const RunConfig& cfg, const std::function<void(int, int)>& progress) {
  if (cfg.threads < 1) throw std::runtime_error("--threads must be at least 1");
  if (cfg.decimation < 0) throw std::runtime_error("--decimation must be >= 0");
  const sim::Scenario sc = loadWithOverrides(cfg.scenario, cfg.trials, cfg.seed);
  const std::string hash = fileFnv1a64Hex(cfg.scenario);
  RunOutput res;
  res.out_dir = cfg.out_dir ? *cfg.out_dir : fs::path("results") / sc.name;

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
  for (const auto& e : mcr.estimators) {
    esum.push_back(e.epochs.summary());
    osum.push_back(e.outages.summary(e.epochs, cfg.recovery_hold_epochs));
  }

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
  nlohmann::json est = nlohmann::json::array();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    nlohmann::json e = {{"name", names[i]}, {"states", specs[i].states()}};
    e["epochs"] = epochSummaryJson(esum[i]);
    e["outages"] = outageSummaryJson(osum[i]);
    est.push_back(e);
  }
  j["estimators"] = est;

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
  writeFileAtomic(res.out_dir / "summary.json", j.dump(2) + "\n");

  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %d trials, seed %llu, %d threads, %.2f s wall, %.3g IMU epochs/s/core\n",
                sc.name.c_str(), mcr.trials, static_cast<unsigned long long>(sc.seed), mcr.threads, mcr.wall_s,
                mcr.cpu_s > 0 ? static_cast<double>(mcr.imu_epochs) / mcr.cpu_s : 0.0);
  s << line;
  for (std::size_t i = 0; i < specs.size(); ++i) s << outageReport(names[i], esum[i], osum[i]);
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
  mc::runTrial(sc, truth, specs, k, opt, [&](const mc::TrialEpoch& ep) {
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
  f.commit();
  return rows;
}

}  // namespace app
