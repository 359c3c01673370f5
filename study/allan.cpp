// The Allan study of a static IMU log: overlapping Allan deviation, the noise-term fits with their
// confidence, allan.csv / allan.json / profile.yaml / allan.png (see study/allan.hpp).
#include "study/allan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "study/files.hpp"
#include "sim/imu_profiles.hpp"
#include "sim/scenario_io.hpp"

namespace study {
namespace {

namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kHour = 3600.0;
constexpr double kRootHour = 60.0;  // sqrt(3600 s)
constexpr double kMg = 1e-3 * sim::kStandardGravity;
constexpr double kUg = 1e-6 * sim::kStandardGravity;

// A display unit: the SI value divided by `per` gives the value in `name`.
struct Unit {
  const char* name;
  double per;
};

// Datasheet units of each term; the first is the one of the printed table and of profile.yaml.
struct SensorUnits {
  std::vector<Unit> random_walk, bias, rate_random_walk;
  const char* si_random_walk;
  const char* si_bias;
  const char* si_rate_random_walk;
};

const SensorUnits& unitsOf(bool gyro) {
  static const SensorUnits g{{{"deg/sqrt(h)", kDeg / kRootHour}, {"deg/s/sqrt(Hz)", kDeg}},
                             {{"deg/h", kDeg / kHour}, {"deg/s", kDeg}},
                             {{"deg/h/sqrt(h)", kDeg / kHour / kRootHour}},
                             "rad/sqrt(s)", "rad/s", "rad/s/sqrt(s)"};
  static const SensorUnits a{{{"ug/sqrt(Hz)", kUg}, {"m/s/sqrt(h)", 1.0 / kRootHour}},
                             {{"mg", kMg}, {"ug", kUg}},
                             {{"mg/sqrt(h)", kMg / kRootHour}},
                             "m/s/sqrt(s)", "m/s^2", "m/s^2/sqrt(s)"};
  return gyro ? g : a;
}

nlohmann::json valueJson(double value, const analysis::Interval& in, double per) {
  return {{"value", value / per}, {"lo", in.lo / per}, {"hi", in.hi / per}};
}

nlohmann::json termJson(const analysis::NoiseTerm& t, const char* si_unit, const std::vector<Unit>& units) {
  nlohmann::json j;
  j["valid"] = t.valid;
  if (!t.valid) return j;
  j["tau_s"] = t.tau;  // where the interval's edf is taken
  j["edf"] = t.edf;
  j["sd_ln"] = t.sd_ln;  // sd of ln(value) of the joint-fit interval, where one was combined in (0: none)
  j["fit_tau_min_s"] = t.tau_min;
  j["fit_tau_max_s"] = t.tau_max;
  j["si"] = valueJson(t.value, t.interval, 1.0);
  j["si"]["unit"] = si_unit;
  for (const Unit& u : units) j[u.name] = valueJson(t.value, t.interval, u.per);
  return j;
}

// B from the GM sigma with the scenario files' convention (sim/imu_profiles.hpp).
analysis::NoiseTerm biasFromGm(analysis::NoiseTerm t) {
  const double k = sim::kBiasInstabilityToGmSigma;
  t.value /= k;
  t.interval.lo /= k;
  t.interval.hi /= k;
  return t;
}

std::string number(double v, int precision = 4) {
  std::ostringstream os;
  os << std::setprecision(precision) << v;
  return os.str();
}

std::string termText(const analysis::NoiseTerm& t, const Unit& u) {
  if (!t.valid) return "-";
  return number(t.value / u.per) + " [" + number(t.interval.lo / u.per, 3) + ", " + number(t.interval.hi / u.per, 3) +
         "]";
}

// The rate samples of the log: the analysis needs an unbroken, uniformly sampled record.
struct Series {
  std::array<std::vector<double>, 6> y;  // gyro x y z [rad/s], accel x y z [m/s^2]
  double dt = 0.0;
};

Series readSeries(const AllanConfig& cfg) {
  replay::LogIssues issues;
  // The whole log in memory (a static record of hours is tens of MB): replay::LineReader's move
  // of a file-backed reader hands its FILE* to the new object but leaves it in the moved-from one,
  // which closes it, so ImuLogReader(path, ...) cannot be used as it stands; the in-memory
  // LineReader moves safely.
  std::ifstream in(cfg.imu_file, std::ios::binary);
  if (!in) throw std::runtime_error(cfg.imu_file.string() + ": cannot open the IMU log");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error(cfg.imu_file.string() + ": read error");
  std::unique_ptr<replay::ImuLogReader> reader;
  try {
    reader = std::make_unique<replay::ImuLogReader>(replay::LineReader(std::move(text).str(), cfg.imu_file.string()),
                                                    cfg.format, issues);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(cfg.imu_file.string() + ": " + e.what());
  }
  Series s;
  std::vector<double> dts;
  std::vector<std::pair<double, std::size_t>> intervals;  // (dt, line) of every record after the first
  replay::ImuRecord r;
  while (reader->next(r)) {
    if (r.dt > 0.0) {
      dts.push_back(r.dt);
      intervals.emplace_back(r.dt, r.line);
    }
    const Eigen::Vector3d w = r.omega_ib_s();
    const Eigen::Vector3d f = r.f_ib_s();
    for (int i = 0; i < 3; ++i) {
      s.y[static_cast<std::size_t>(i)].push_back(w[i]);
      s.y[static_cast<std::size_t>(3 + i)].push_back(f[i]);
    }
  }
  if (issues.count() > 0) {
    const replay::LogIssue& first = issues.first().front();
    throw sim::ScenarioError(first.file + ":" + std::to_string(first.line) + ": " + first.kind + ": " + first.message +
                             " (the Allan deviation needs every sample of an unbroken, uniformly sampled record; " +
                             issues.summary() + ")");
  }
  if (s.y[0].size() < 100 || dts.empty()) {
    throw std::runtime_error(cfg.imu_file.string() + ": " + std::to_string(s.y[0].size()) +
                             " samples; the Allan deviation needs at least 100");
  }
  std::nth_element(dts.begin(), dts.begin() + static_cast<std::ptrdiff_t>(dts.size() / 2), dts.end());
  s.dt = dts[dts.size() / 2];
  // One missing sample doubles an interval, which the reader's gap_factor (2) lets through; the
  // cluster sums assume every interval is dt, so anything off by half a sample is refused.
  for (const auto& [dt, line] : intervals) {
    if (std::abs(dt - s.dt) > 0.5 * s.dt) {
      throw sim::ScenarioError(cfg.imu_file.string() + ":" + std::to_string(line) + ": gap: interval of " +
                               number(dt, 6) + " s before this record, the log's is " + number(s.dt, 6) +
                               " s (the Allan deviation needs every sample of a uniformly sampled record)");
    }
  }
  return s;
}

void writeCsv(const fs::path& file, const AllanOutput& out) {
  AtomicFile f(file);
  std::vector<std::string> cols = {"tau_s"};
  for (const AllanAxis& a : out.axes) {
    const std::string u = a.sensor == "gyro" ? "rad_s" : "mps2";
    const std::string p = a.sensor + "_" + a.axis + "_";
    for (const char* c : {"adev_", "adev_lo_", "adev_hi_"}) cols.push_back(p + c + u);
    cols.push_back(p + "edf");
  }
  f.stream() << csvLine(cols);
  const std::size_t rows = out.axes[0].curve.points.size();
  for (std::size_t i = 0; i < rows; ++i) {
    std::vector<std::string> row = {fmt(out.axes[0].curve.points[i].tau)};
    for (const AllanAxis& a : out.axes) {
      const analysis::AllanPoint& p = a.curve.points[i];
      row.insert(row.end(), {fmt(p.adev), fmt(p.adev_lo), fmt(p.adev_hi), fmt(p.edf)});
    }
    f.stream() << csvLine(row);
  }
  f.commit();
}

// Runs the plot script; "" on success, else why it failed.
std::string plot(const AllanConfig& cfg, const fs::path& dir) {
  const std::string error = runReportScript(cfg.python, "allan_plot.py",
                                            {"--csv", (dir / "allan.csv").string(), "--json", (dir / "allan.json").string(),
                                             "--out", (dir / "allan.png").string()});
  if (!error.empty()) return error;
  if (!fs::exists(dir / "allan.png")) return "allan_plot.py exited 0 but wrote no allan.png";
  return "";
}

}  // namespace

std::string allanProfileYaml(const sim::ImuErrors& e, const std::string& base_profile, const std::string& header) {
  std::ostringstream os;
  std::istringstream lines(header);
  for (std::string l; std::getline(lines, l);) os << "# " << l << "\n";
  const auto vec = [&](const char* key, const Eigen::Vector3d& v, double per) {
    os << "  " << key << ": [" << fmt(v[0] / per) << ", " << fmt(v[1] / per) << ", " << fmt(v[2] / per) << "]\n";
  };
  os << "imu:\n";
  os << "  profile: " << base_profile << "\n";
  vec("gyro_arw_deg_rth", e.gyro_arw, kDeg / kRootHour);
  vec("accel_vrw_ug_rthz", e.accel_vrw, kUg);
  vec("gyro_gm_sigma_dph", e.gyro_gm_sigma, kDeg / kHour);
  vec("gyro_gm_tau_s", e.gyro_gm_tau, 1.0);
  vec("accel_gm_sigma_mg", e.accel_gm_sigma, kMg);
  vec("accel_gm_tau_s", e.accel_gm_tau, 1.0);
  vec("gyro_rrw_dph_rth", e.gyro_rrw, kDeg / kHour / kRootHour);
  vec("accel_rrw_mg_rth", e.accel_rrw, kMg / kRootHour);
  return os.str();
}

AllanOutput runAllan(const AllanConfig& cfg) {
  if (!sim::isImuProfile(cfg.base_profile)) {
    std::string names;
    for (const auto& n : sim::imuProfileNames()) names += (names.empty() ? "" : ", ") + n;
    throw std::runtime_error("--base-profile: unknown IMU profile '" + cfg.base_profile + "' (one of: " + names + ")");
  }
  if (!(cfg.confidence > 0.0 && cfg.confidence < 1.0)) throw std::runtime_error("--confidence must be in (0, 1)");
  AllanOutput out;
  out.out_dir = cfg.out_dir ? *cfg.out_dir : fs::path("results") / ("allan_" + cfg.imu_file.stem().string());
  // Locked at once, so a second analysis into the directory is refused before it reads its log;
  // the previous analysis is removed only once this log has proved readable (study/result_dir.hpp).
  ResultDir rd(out.out_dir, "allan.json", {"allan.png"});
  const Series s = readSeries(cfg);
  rd.clean();
  out.samples = s.y[0].size();
  out.dt = s.dt;
  analysis::AllanOptions opt;
  opt.points_per_decade = cfg.points_per_decade;
  opt.confidence = cfg.confidence;
  opt.edf_model = analysis::EdfModel::Auto;
  analysis::AxisFitOptions fit_opt;
  fit_opt.confidence = cfg.confidence;
  for (std::size_t k = 0; k < 6; ++k) {
    AllanAxis& a = out.axes[k];
    a.sensor = k < 3 ? "gyro" : "accel";
    a.axis = std::string(1, static_cast<char>('x' + k % 3));
    a.curve = analysis::overlappingAllan(s.y[k], s.dt, opt);
    a.fit = analysis::fitNoiseTerms(a.curve, fit_opt);
  }

  // The profile: the joint fit per axis (the model the simulator and the filter use). Where it
  // found no Gauss-Markov term, the -1/2 and +1/2 lines alone, and the base profile's tau.
  out.profile = sim::imuProfile(cfg.base_profile);
  for (std::size_t k = 0; k < 6; ++k) {
    const analysis::AxisNoiseFit& f = out.axes[k].fit;
    const auto i = static_cast<Eigen::Index>(k % 3);
    const bool gyro = k < 3;
    double N = f.joint.white, sigma = f.joint.sigma, K = f.joint.rrw;
    double tau = f.joint.tau_c;
    if (!f.joint.valid) {
      N = f.random_walk.valid ? f.random_walk.value : f.joint.white;
      K = f.rate_random_walk.valid ? f.rate_random_walk.value : 0.0;
      sigma = 0.0;
      tau = gyro ? out.profile.gyro_gm_tau[i] : out.profile.accel_gm_tau[i];
    }
    (gyro ? out.profile.gyro_arw : out.profile.accel_vrw)[i] = N;
    (gyro ? out.profile.gyro_gm_sigma : out.profile.accel_gm_sigma)[i] = sigma;
    (gyro ? out.profile.gyro_gm_tau : out.profile.accel_gm_tau)[i] = tau;
    (gyro ? out.profile.gyro_rrw : out.profile.accel_rrw)[i] = K;
  }

  // allan.json
  nlohmann::json& j = out.json;
  j["file"] = cfg.imu_file.string();
  j["file_fnv1a64"] = fileFnv1a64Hex(cfg.imu_file);
  j["samples"] = out.samples;
  j["dt_s"] = out.dt;
  j["duration_s"] = out.dt * static_cast<double>(out.samples);
  j["confidence"] = cfg.confidence;
  j["edf"] = "Howe, Allan, Barnes (1981) overlapping-ADEV edf, NIST SP 1065 table 5; chi-square intervals, "
             "with slope-line edf and joint-fit sd bounded by Minkowski's inequality for K and the GM sigma "
             "(the wider interval; see analysis/allan.hpp)";
  j["base_profile"] = cfg.base_profile;
  for (const AllanAxis& a : out.axes) {
    const bool gyro = a.sensor == "gyro";
    const SensorUnits& u = unitsOf(gyro);
    const analysis::AxisNoiseFit& f = a.fit;
    nlohmann::json ax;
    ax[gyro ? "angle_random_walk" : "velocity_random_walk"] = termJson(f.random_walk, u.si_random_walk, u.random_walk);
    ax["bias_instability_floor"] = termJson(f.bias_floor, u.si_bias, u.bias);
    ax["rate_random_walk"] = termJson(f.rate_random_walk, u.si_rate_random_walk, u.rate_random_walk);
    ax["rate_random_walk_joint"] = termJson(f.joint_rrw, u.si_rate_random_walk, u.rate_random_walk);
    ax["gm_sigma"] = termJson(f.gm_sigma, u.si_bias, u.bias);
    ax["bias_instability_gm"] = termJson(biasFromGm(f.gm_sigma), u.si_bias, u.bias);
    nlohmann::json jf;
    jf["valid"] = f.joint.valid;
    jf["white_si"] = f.joint.white;
    jf["gm_sigma_si"] = f.joint.sigma;
    jf["gm_tau_s"] = f.joint.tau_c;
    jf["rrw_si"] = f.joint.rrw;
    jf["cost"] = f.joint.cost;
    jf["points"] = f.joint.points;
    jf[std::string("white_") + u.random_walk[0].name] = f.joint.white / u.random_walk[0].per;
    jf[std::string("gm_sigma_") + u.bias[0].name] = f.joint.sigma / u.bias[0].per;
    jf[std::string("rrw_") + u.rate_random_walk[0].name] = f.joint.rrw / u.rate_random_walk[0].per;
    ax["joint_fit"] = jf;
    j[a.sensor][a.axis] = ax;
  }

  // profile.yaml
  std::ostringstream header;
  header << "IMU noise profile from `insmc allan` of " << cfg.imu_file.string() << " (FNV-1a 64 "
         << j["file_fnv1a64"].get<std::string>() << "),\n"
         << out.samples << " samples at " << number(1.0 / out.dt) << " Hz (" << number(j["duration_s"].get<double>() / kHour)
         << " h). Per sensor axis: the joint fit of white noise + first-order\n"
         << "Gauss-Markov drift + rate random walk to the overlapping Allan variance (allan.json has the\n"
         << "IEEE Std 952 readings and the confidence intervals). Every other error term (turn-on bias,\n"
         << "scale factor, misalignment, full scale) is the base profile's. The noise densities do not\n"
         << "depend on the sample rate, so rate_hz is left to the scenario. Use it with\n"
         << "  imu: {profile_file: profile.yaml}   (the scenario's own imu keys override it)\n"
         << "or paste the block below into a scenario.";
  out.profile_yaml = allanProfileYaml(out.profile, cfg.base_profile, header.str());

  // The table
  std::ostringstream t;
  t << cfg.imu_file.string() << ": " << out.samples << " samples at " << number(1.0 / out.dt) << " Hz ("
    << number(j["duration_s"].get<double>() / kHour, 3) << " h); intervals " << number(100.0 * cfg.confidence, 3)
    << " %\n";
  t << std::left << std::setw(8) << "axis" << std::setw(37) << "random walk (-1/2 line)" << std::setw(32)
    << "bias instability (GM)" << std::setw(9) << "GM tau" << "rate random walk (+1/2 line)\n";
  for (const AllanAxis& a : out.axes) {
    const bool gyro = a.sensor == "gyro";
    const SensorUnits& u = unitsOf(gyro);
    t << std::setw(8) << (a.sensor + " " + a.axis)
      << std::setw(37) << (termText(a.fit.random_walk, u.random_walk[0]) + " " + u.random_walk[0].name + " ")
      << std::setw(32) << (termText(biasFromGm(a.fit.gm_sigma), u.bias[0]) + " " + u.bias[0].name + " ")
      << std::setw(9) << (a.fit.joint.valid ? number(a.fit.joint.tau_c, 3) + " s " : std::string("- "))
      << termText(a.fit.rate_random_walk, u.rate_random_walk[0]) << " " << u.rate_random_walk[0].name << "\n";
  }

  // Files: the data first, allan.json (the run id and the manifest) last; then the plot, which
  // reads them, so a failing plot leaves them in place. allan.png is the directory's report: the
  // next analysis here removes it by name.
  writeCsv(out.out_dir / "allan.csv", out);
  writeFileAtomic(out.out_dir / "profile.yaml", out.profile_yaml);
  rd.commitMarker(j);
  if (cfg.plot) {
    out.plot_error = plot(cfg, out.out_dir);
    out.plot_written = out.plot_error.empty();
  }
  t << "-> " << (out.out_dir / "allan.csv").string() << ", allan.json, profile.yaml"
    << (out.plot_written ? ", allan.png" : "") << "\n";
  out.table = t.str();
  return out;
}

}  // namespace study
