// Scenario file keys (all optional unless marked required; units in the suffix):
//
//   name, description                     strings (name defaults to the file stem)
//   start: lat_deg lon_deg h_m azimuth_deg  default: the paper's start point, heading north
//   alignment_s                           initial stationary period (default 60)
//   segments: (required) a list of single-key mappings, in driving order:
//     - accelerate: {speed_mps, accel_mps2}   (both required; also slows down to a lower speed)
//     - cruise:     {duration_s}
//     - turn:       {angle_deg, rate_dps | radius_m}   (angle positive = right / clockwise)
//     - climb:      {grade_pct, duration_s}            (signed grade, at constant speed)
//     - brake:      {accel_mps2}                       (to a stop)
//     - wait:       {duration_s}                       (at standstill)
//     every segment may also set jerk_time_s (default 1).
//   imu: profile (mpu6050 | mpu6050_raw | tactical | navigation), rate_hz, mounting_rpy_deg and
//        overrides of every ImuErrors field (kImu* alias tables below), scalar or [x, y, z];
//        or profile_file: a YAML file with an imu: block of these keys (`insmc allan` writes one;
//        a relative path is from the scenario's directory), which the other imu keys override
//   gps: rate_hz pos_sigma_h_m pos_sigma_v_m vel_sigma_mps gm_sigma_h_m gm_sigma_v_m gm_tau_s
//        lever_arm_m latency_s outages: [{start_s, duration_s}] outliers: {rate, size_m}
//        reported_sigmas: {pos_h_m, pos_v_m, vel_mps}
//   trials, seed
//   filter: estimators, the IMU noise keys (as in imu:), q_scale_{attitude,velocity,gyro,accel},
//        r_scale_{position,velocity}, gate_probability, gps_reset_after_s, gps_min_pos_sigma_m,
//        gps_min_vel_sigma_mps, gps_latency_s, gps_error_{sigma_h_m,sigma_v_m,tau_s},
//        {gyro,accel}_scale_sigma_ppm, gyro_g_sensitivity_sigma_dph_per_g,
//        alignment_speed_mps, azimuth (given | gps | unknown: uniform in +-180 deg per trial),
//        azimuth_sigma_deg, output_rate_hz, p0_{pos_m,vel_mps,att_deg,gyro_bias_dph,accel_bias_mg},
//        covariance_decimation, idle_mps, idle_tau_s
#include "sim/scenario_io.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "nav/error_state.hpp"
#include "nav/zupt.hpp"
#include "sim/imu_profiles.hpp"

namespace sim {
namespace {

namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDegPerHour = kDeg / 3600.0;
constexpr double kMg = 1e-3 * kStandardGravity;
constexpr double kUg = 1e-6 * kStandardGravity;
constexpr double kRootHour = 60.0;  // sqrt(3600 s)

std::string formatNumber(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string describeNode(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  if (n.Tag() == "!") return "the string \"" + n.Scalar() + "\"";
  return "'" + n.Scalar() + "'";
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

namespace yamlio {

void fail(const std::string& file, int line, const std::string& key_path, const std::string& message) {
  std::ostringstream os;
  os << file << ':' << line << ": ";
  if (!key_path.empty()) os << "key '" << key_path << "': ";
  os << message;
  throw ScenarioError(os.str());
}

bool Range::contains(double v) const {
  const bool lo_ok = lo_open ? v > lo : v >= lo;
  const bool hi_ok = hi_open ? v < hi : v <= hi;
  return lo_ok && hi_ok;
}

std::string Range::describe() const {
  const bool no_lo = lo <= -1e299, no_hi = hi >= 1e299;
  if (no_lo && no_hi) return "must be a finite number";
  if (no_hi) return std::string("must be ") + (lo_open ? "> " : ">= ") + formatNumber(lo);
  if (no_lo) return std::string("must be ") + (hi_open ? "< " : "<= ") + formatNumber(hi);
  return std::string("must be in ") + (lo_open ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
         (hi_open ? ")" : "]");
}

MapReader::MapReader(const YAML::Node& node, std::string file, std::string path, int line)
    : file_(std::move(file)), path_(std::move(path)), line_(line) {
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsMap()) {
    yamlio::fail(file_, line_, path_, "expected a mapping (key: value lines), got " + describeNode(node));
  }
  for (auto it = node.begin(); it != node.end(); ++it) {
    const int key_line = it->first.Mark().line + 1;
    if (!it->first.IsScalar()) yamlio::fail(file_, key_line, path_, "keys must be plain names");
    const std::string key = it->first.Scalar();
    if (const Entry* first = find(key)) {
      yamlio::fail(file_, key_line, keyPath(key), "duplicate key (first given at line " + std::to_string(first->line) + ")");
    }
    entries_.push_back({key, it->second, key_line, false});
  }
}

std::string MapReader::keyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

MapReader::Entry* MapReader::find(const std::string& key) {
  for (auto& e : entries_) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

const MapReader::Entry* MapReader::find(const std::string& key) const {
  for (const auto& e : entries_) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

bool MapReader::has(const std::string& key) const {
  asked_.push_back(key);
  return find(key) != nullptr;
}

int MapReader::keyLine(const std::string& key) const {
  const Entry* e = find(key);
  return e ? e->line : line_;
}

int MapReader::valueLine(const Entry& e) const {
  // A null value's mark is the next token's, possibly lines further on: use the key's line then.
  if (e.value.IsDefined() && !e.value.IsNull() && e.value.Mark().line >= 0) return e.value.Mark().line + 1;
  return e.line;
}

YAML::Node MapReader::take(const std::string& key) {
  asked_.push_back(key);
  Entry* e = find(key);
  if (!e) return YAML::Node(YAML::NodeType::Undefined);
  e->used = true;
  return e->value;
}

void MapReader::skipAll() {
  for (auto& e : entries_) e.used = true;
}

void MapReader::fail(const std::string& key, const std::string& message) const {
  const Entry* e = find(key);
  yamlio::fail(file_, e ? valueLine(*e) : line_, keyPath(key), message);
}

void MapReader::failMissing(const std::string& key) const {
  yamlio::fail(file_, line_, keyPath(key), "missing required value");
}

namespace {

// Parses a plain YAML scalar as a finite number; quoted strings are not numbers.
std::optional<double> parseNumber(const YAML::Node& n) {
  if (!n.IsScalar() || n.Tag() == "!") return std::nullopt;
  std::string s = n.Scalar();
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

std::optional<double> MapReader::number(const std::string& key, const Range& range, double to_si) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  const std::optional<double> v = parseNumber(n);
  if (!v) fail(key, "expected a number, got " + describeNode(n));
  if (!range.contains(*v)) fail(key, range.describe() + ", got " + n.Scalar());
  return *v * to_si;
}

double MapReader::requiredNumber(const std::string& key, const Range& range, double to_si) {
  const std::optional<double> v = number(key, range, to_si);
  if (!v) failMissing(key);
  return *v;
}

std::optional<std::int64_t> MapReader::integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  std::int64_t v = 0;
  bool ok = n.IsScalar() && n.Tag() != "!";
  if (ok) {
    const std::string& s = n.Scalar();
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    ok = !s.empty() && ec == std::errc() && ptr == s.data() + s.size();
  }
  if (!ok) fail(key, "expected an integer, got " + describeNode(n));
  if (v < lo || v > hi) fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + n.Scalar());
  return v;
}

std::optional<std::uint64_t> MapReader::unsignedInteger(const std::string& key) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  std::uint64_t v = 0;
  bool ok = n.IsScalar() && n.Tag() != "!";
  if (ok) {
    const std::string& s = n.Scalar();
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    ok = !s.empty() && ec == std::errc() && ptr == s.data() + s.size();
  }
  if (!ok) fail(key, "expected an integer in [0, 2^64), got " + describeNode(n));
  return v;
}

std::optional<std::string> MapReader::string(const std::string& key) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  if (!n.IsScalar()) fail(key, "expected a string, got " + describeNode(n));
  return n.Scalar();
}

std::optional<Eigen::Vector3d> MapReader::vector3(const std::string& key, const Range& range, double to_si,
                                                  bool allow_scalar) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  const std::string shape = allow_scalar ? "a number or a list [x, y, z]" : "a list [x, y, z]";
  if (n.IsScalar() && allow_scalar) {
    const std::optional<double> v = parseNumber(n);
    if (!v) fail(key, "expected " + shape + ", got " + describeNode(n));
    if (!range.contains(*v)) fail(key, range.describe() + ", got " + n.Scalar());
    return Eigen::Vector3d::Constant(*v * to_si);
  }
  if (!n.IsSequence()) fail(key, "expected " + shape + ", got " + describeNode(n));
  if (n.size() != 3) fail(key, "expected 3 values (x, y, z), got " + std::to_string(n.size()));
  Eigen::Vector3d out;
  for (std::size_t i = 0; i < 3; ++i) {
    const YAML::Node el = n[i];
    const int el_line = el.Mark().line >= 0 ? el.Mark().line + 1 : keyLine(key);
    const std::string el_path = keyPath(key) + "[" + std::to_string(i) + "]";
    const std::optional<double> v = parseNumber(el);
    if (!v) yamlio::fail(file_, el_line, el_path, "expected a number, got " + describeNode(el));
    if (!range.contains(*v)) yamlio::fail(file_, el_line, el_path, range.describe() + ", got " + el.Scalar());
    out[static_cast<Eigen::Index>(i)] = *v * to_si;
  }
  return out;
}

std::optional<std::string> MapReader::choice(const std::string& key, const std::vector<std::string>& choices,
                                             const std::string& what) {
  const std::optional<std::string> s = string(key);
  if (!s) return std::nullopt;
  if (std::find(choices.begin(), choices.end(), *s) == choices.end()) {
    fail(key, "unknown " + what + " '" + *s + "' (one of: " + joined(choices) + ")");
  }
  return s;
}

std::optional<MapReader> MapReader::map(const std::string& key) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  const Entry* e = find(key);
  if (!n.IsNull() && !n.IsMap()) fail(key, "expected a mapping (key: value lines), got " + describeNode(n));
  return MapReader(n, file_, keyPath(key), valueLine(*e));
}

std::optional<std::vector<MapReader::Item>> MapReader::list(const std::string& key) {
  const YAML::Node n = take(key);
  if (!n.IsDefined()) return std::nullopt;
  if (!n.IsSequence()) fail(key, "expected a list, got " + describeNode(n));
  std::vector<Item> items;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node el = n[i];
    const int el_line = el.Mark().line >= 0 && !el.IsNull() ? el.Mark().line + 1 : keyLine(key);
    items.push_back({el, keyPath(key) + "[" + std::to_string(i) + "]", el_line});
  }
  return items;
}

void MapReader::finish() const {
  for (const auto& e : entries_) {
    if (e.used) continue;
    // Suggest the closest accepted key: a wrong unit suffix or a typo.
    std::vector<std::string> known = asked_;
    std::sort(known.begin(), known.end());
    known.erase(std::unique(known.begin(), known.end()), known.end());
    std::string best;
    std::size_t best_d = std::max<std::size_t>(3, e.key.size() / 3) + 1;
    for (const auto& k : known) {
      std::size_t d = editDistance(e.key, k);
      // Same quantity with another unit suffix ("gyro_arw_dps" for "gyro_arw_dps_rthz").
      if (k.rfind(e.key, 0) == 0 || e.key.rfind(k, 0) == 0) d = std::min<std::size_t>(d, 2);
      if (d < best_d) best_d = d, best = k;
    }
    std::string message = "unknown key";
    if (!best.empty()) {
      message += " (did you mean '" + best + "'?)";
    } else if (!known.empty() && known.size() <= 12) {
      message += " (accepted here: " + joined(known) + ")";
    }
    yamlio::fail(file_, e.line, keyPath(e.key), message);
  }
}

}  // namespace yamlio

using yamlio::MapReader;
using yamlio::Range;

namespace {

// One quantity may be given under several keys (units, or an equivalent parameter); at most one of
// them may appear in a mapping.
struct KeyUnit {
  const char* key;
  double to_si;
};
using Aliases = std::vector<KeyUnit>;

const KeyUnit* presentAlias(MapReader& m, const Aliases& aliases) {
  const KeyUnit* found = nullptr;
  for (const auto& a : aliases) {
    if (!m.has(a.key)) continue;
    if (found) {
      m.fail(a.key, std::string("conflicts with '") + found->key + "' (line " + std::to_string(m.keyLine(found->key)) +
                        "): give only one of them");
    }
    found = &a;
  }
  return found;
}

// The value of whichever alias is given, in SI. presentAlias() asks for every alias, so finish()
// knows them all for its suggestions.
std::optional<Eigen::Vector3d> quantity3(MapReader& m, const Aliases& aliases, const Range& range) {
  const KeyUnit* a = presentAlias(m, aliases);
  if (!a) return std::nullopt;
  return m.vector3(a->key, range, a->to_si);
}

std::optional<double> quantity(MapReader& m, const Aliases& aliases, const Range& range) {
  const KeyUnit* a = presentAlias(m, aliases);
  if (!a) return std::nullopt;
  return m.number(a->key, range, a->to_si);
}

const double kBi = kBiasInstabilityToGmSigma;

// ImuErrors keys. Noise densities: deg/s/sqrt(Hz) and deg/sqrt(h) are the same quantity (x 60).
const Aliases kGyroArw = {{"gyro_arw_dps_rthz", kDeg}, {"gyro_arw_deg_rth", kDeg / kRootHour}, {"gyro_arw_rad_rts", 1.0}};
const Aliases kAccelVrw = {{"accel_vrw_ug_rthz", kUg}, {"accel_vrw_mps_rth", 1.0 / kRootHour}, {"accel_vrw_mps2_rthz", 1.0}};
const Aliases kGyroTurnOn = {{"gyro_turn_on_dps", kDeg}, {"gyro_turn_on_dph", kDegPerHour}, {"gyro_turn_on_rad_s", 1.0}};
const Aliases kAccelTurnOn = {{"accel_turn_on_mg", kMg}, {"accel_turn_on_ug", kUg}, {"accel_turn_on_mps2", 1.0}};
const Aliases kGyroGmSigma = {{"gyro_gm_sigma_dph", kDegPerHour}, {"gyro_gm_sigma_dps", kDeg}, {"gyro_gm_sigma_rad_s", 1.0},
                              {"gyro_bias_instability_dph", kBi * kDegPerHour}, {"gyro_bias_instability_dps", kBi * kDeg}};
const Aliases kGyroGmTau = {{"gyro_gm_tau_s", 1.0}, {"gyro_gm_tau_h", 3600.0}};
const Aliases kAccelGmSigma = {{"accel_gm_sigma_mg", kMg}, {"accel_gm_sigma_ug", kUg}, {"accel_gm_sigma_mps2", 1.0},
                               {"accel_bias_instability_mg", kBi * kMg}, {"accel_bias_instability_ug", kBi * kUg}};
const Aliases kAccelGmTau = {{"accel_gm_tau_s", 1.0}, {"accel_gm_tau_h", 3600.0}};
const Aliases kGyroRrw = {{"gyro_rrw_dph_rth", kDegPerHour / kRootHour}, {"gyro_rrw_rad_s_rts", 1.0}};
const Aliases kAccelRrw = {{"accel_rrw_mg_rth", kMg / kRootHour}, {"accel_rrw_mps2_rts", 1.0}};
const Aliases kGyroScale = {{"gyro_scale_factor_ppm", 1e-6}, {"gyro_scale_factor_pct", 1e-2}};
const Aliases kAccelScale = {{"accel_scale_factor_ppm", 1e-6}, {"accel_scale_factor_pct", 1e-2}};
// Cross-axis sensitivity in % is the coupling angle in units of 10 mrad.
const Aliases kGyroMisalign = {{"gyro_misalignment_mrad", 1e-3}, {"gyro_misalignment_deg", kDeg}, {"gyro_cross_axis_pct", 1e-2}};
const Aliases kAccelMisalign = {{"accel_misalignment_mrad", 1e-3}, {"accel_misalignment_deg", kDeg}, {"accel_cross_axis_pct", 1e-2}};
const Aliases kGyroGSens = {{"gyro_g_sensitivity_dps_per_g", kDeg / kStandardGravity},
                            {"gyro_g_sensitivity_dph_per_g", kDegPerHour / kStandardGravity}};
const Aliases kGyroLsb = {{"gyro_lsb_dps", kDeg}};
const Aliases kAccelLsb = {{"accel_lsb_mg", kMg}, {"accel_lsb_ug", kUg}};

const Range kSigma = Range::nonNegative();
const Range kTau = Range::positive();
// A scale-factor error is a fraction of the reading: 100 % or more is not an error model.
const Range kScalePpm = {0.0, 1e6, false, true};
const Range kScalePct = {0.0, 100.0, false, true};

std::optional<Eigen::Vector3d> scaleFactor(MapReader& m, const Aliases& a) {
  const KeyUnit* k = presentAlias(m, a);
  if (!k) return std::nullopt;
  return m.vector3(k->key, k->to_si == 1e-6 ? kScalePpm : kScalePct, k->to_si);
}

// Full-scale range: for the MPU-6050 only the device's ranges, which also set the LSB; 0 = ideal
// (no saturation and no quantisation).
void fullScale(MapReader& m, const std::string& profile, const char* key, const std::vector<double>& ranges, double to_si,
               double& full_scale, double& lsb, std::optional<double> (*lsb_of)(double)) {
  const std::optional<double> v = m.number(key, Range::nonNegative());
  if (!v) return;
  if (*v == 0.0) {
    full_scale = 0.0;
    lsb = 0.0;
    return;
  }
  if (isMpu6050Profile(profile)) {
    const std::optional<double> l = lsb_of(*v);
    if (!l) {
      std::string list = "0 (ideal)";
      for (double r : ranges) list += ", " + formatNumber(r);
      m.fail(key, "must be one of " + list + " for profile '" + profile + "', got " + formatNumber(*v));
    }
    lsb = *l;
  }
  full_scale = *v * to_si;
}

// The IMU noise keys shared by imu: (truth) and filter: (what the filter assumes).
struct NoiseKeys {
  std::optional<Eigen::Vector3d> gyro_arw, accel_vrw, gyro_gm_sigma, gyro_gm_tau, accel_gm_sigma, accel_gm_tau;
};

NoiseKeys readNoiseKeys(MapReader& m) {
  NoiseKeys k;
  k.gyro_arw = quantity3(m, kGyroArw, kSigma);
  k.accel_vrw = quantity3(m, kAccelVrw, kSigma);
  k.gyro_gm_sigma = quantity3(m, kGyroGmSigma, kSigma);
  k.gyro_gm_tau = quantity3(m, kGyroGmTau, kTau);
  k.accel_gm_sigma = quantity3(m, kAccelGmSigma, kSigma);
  k.accel_gm_tau = quantity3(m, kAccelGmTau, kTau);
  return k;
}

template <class T>
void setIf(T& dst, const std::optional<T>& v) {
  if (v) dst = *v;
}

}  // namespace

std::string standardEstimator(const std::string& name_in) {
  // The option suffixes (_oc, _gsf: applyEstimatorOptions) keep the layout and noise.
  std::string name = name_in;
  if (name.ends_with("_gsf")) name.resize(name.size() - 4);
  if (name.ends_with("_so")) name.resize(name.size() - 3);
  if (name.ends_with("_zupt")) name.resize(name.size() - 5);
  if (name.ends_with("_nhc")) name.resize(name.size() - 4);
  if (name == "ekf15" || name == "ekf15_oc" || name == "iekf15") return "ekf15_full";
  if (name == "iekf9") return "ekf9_full";
  if (name.starts_with("iekf")) return name.substr(1);
  return name;
}

int estimatorLayout(const std::string& name) {
  const std::string base = standardEstimator(name);
  if (base == "ekf9_paper" || base == "ekf9_full") return nav::state::kNav;
  if (base == "ekf15_paper" || base == "ekf15_full") return nav::state::kFull;
  if (base == "ekf18_gps") return nav::state::kGps;
  if (base == "ekf21_sf") return nav::state::kScale;
  if (base == "ekf24") return nav::state::kAll;
  if (base == "ekf27_gs") return nav::state::kGpsGSens;
  if (base == "ekf33") return nav::state::kEvery;
  if (base == "ekf48") return nav::state::kComplete;
  if (base == "ekf16_odo") return nav::state::kOdo;
  if (base == "ekf17") return nav::state::kSlip;
  if (base == "ekf19") return nav::state::kSlip2;
  return 0;
}

std::string zuptWindowProblem(double window_s, double imu_rate_hz) {
  const long w = std::lround(window_s * imu_rate_hz);
  if (w >= 2 && w <= nav::StopDetector::kMaxWindow) return "";
  return "window_s " + formatNumber(window_s) + " s is " + std::to_string(w) + " samples at imu.rate_hz " +
         formatNumber(imu_rate_hz) + " Hz: must be 2 to " + std::to_string(nav::StopDetector::kMaxWindow);
}

nav::ErrorModel estimatorModel(const std::string& name) {
  if (name.starts_with("iekf")) return nav::ErrorModel::kInvariant;
  return name.ends_with("_paper") ? nav::ErrorModel::kPaper : nav::ErrorModel::kFull;
}

const std::vector<std::string>& estimatorNames() {
  static const std::vector<std::string> names = {"ins_only", "gps_only", "ekf15_full", "ekf15_paper", "ekf9_paper", "ekf9_full", "ekf18_gps",
                                                "ekf21_sf", "ekf24", "ekf27_gs", "ekf33", "ekf15_oc", "iekf9", "iekf15", "iekf18_gps",
                                                "iekf21_sf", "iekf24", "iekf27_gs", "iekf33", "ekf48", "iekf48", "ekf15_gsf", "iekf15_gsf", "ekf15_so",
                                                "ekf15_nhc", "ekf33_nhc", "ekf15_zupt", "ekf15_nhc_zupt", "ekf16_odo",
                                                "ekf16_odo_nhc", "ekf16_odo_nhc_zupt", "ekf17_nhc", "ekf17_nhc_zupt",
                                                "ekf19_nhc", "ekf19_nhc_zupt"};
  return names;
}

void readImuErrorOverrides(MapReader& m, const std::string& profile, ImuErrors& e) {
  const NoiseKeys k = readNoiseKeys(m);
  setIf(e.gyro_arw, k.gyro_arw);
  setIf(e.accel_vrw, k.accel_vrw);
  setIf(e.gyro_gm_sigma, k.gyro_gm_sigma);
  setIf(e.gyro_gm_tau, k.gyro_gm_tau);
  setIf(e.accel_gm_sigma, k.accel_gm_sigma);
  setIf(e.accel_gm_tau, k.accel_gm_tau);
  setIf(e.gyro_turn_on, quantity3(m, kGyroTurnOn, kSigma));
  setIf(e.accel_turn_on, quantity3(m, kAccelTurnOn, kSigma));
  setIf(e.gyro_rrw, quantity3(m, kGyroRrw, kSigma));
  setIf(e.accel_rrw, quantity3(m, kAccelRrw, kSigma));
  setIf(e.gyro_scale_sigma, scaleFactor(m, kGyroScale));
  setIf(e.accel_scale_sigma, scaleFactor(m, kAccelScale));
  // Off-diagonal couplings and g-sensitivity are one sigma for all entries (ImuErrors has scalars).
  const Range kAngle = {0.0, 0.5, false, false};  // [rad] small-angle coupling, checked in SI below
  for (const auto* aliases : {&kGyroMisalign, &kAccelMisalign}) {
    const KeyUnit* a = presentAlias(m, *aliases);
    if (!a) continue;
    const double v = *m.number(a->key, kSigma, a->to_si);
    if (!kAngle.contains(v)) m.fail(a->key, "must be at most 0.5 rad (a small-angle coupling), got " + formatNumber(v) + " rad");
    (aliases == &kGyroMisalign ? e.gyro_misalign_sigma : e.accel_misalign_sigma) = v;
  }
  setIf(e.gyro_g_sensitivity, quantity(m, kGyroGSens, kSigma));
  fullScale(m, profile, "gyro_full_scale_dps", {250, 500, 1000, 2000}, kDeg, e.gyro_full_scale, e.gyro_lsb, mpu6050GyroLsb);
  fullScale(m, profile, "accel_full_scale_g", {2, 4, 8, 16}, kStandardGravity, e.accel_full_scale, e.accel_lsb,
            mpu6050AccelLsb);
  // An explicit LSB wins over the one the full-scale range implies.
  setIf(e.gyro_lsb, quantity(m, kGyroLsb, kSigma));
  setIf(e.accel_lsb, quantity(m, kAccelLsb, kSigma));
}

namespace {

// The imu: keys on top of `cfg`. A profile name restarts from that profile's errors.
void readImuKeys(MapReader& m, ImuConfig& cfg) {
  if (auto p = m.choice("profile", imuProfileNames(), "IMU profile")) {
    cfg.profile = *p;
    cfg.errors = imuProfile(cfg.profile);
  }
  setIf(cfg.rate_hz, m.number("rate_hz", {0.0, 10000.0, true, false}));
  setIf(cfg.mounting_rpy, m.vector3("mounting_rpy_deg", Range::closed(-180.0, 180.0), kDeg, false));
  readImuErrorOverrides(m, cfg.profile, cfg.errors);
}

// imu.profile_file: a YAML file whose `imu:` mapping (the keys of a scenario's imu:, without a
// further profile_file) is read first; a relative path is taken from the directory of the file
// that names it. Its own errors name the profile file and its lines.
ImuConfig readProfileFile(MapReader& m) {
  const std::string key = "profile_file";
  const std::string name = *m.string(key);
  if (name.empty()) m.fail(key, "must name a file");
  fs::path path(name);
  if (path.is_relative()) path = fs::path(m.file()).parent_path() / path;
  std::ifstream in(path, std::ios::binary);
  if (!in) m.fail(key, "cannot open the profile file '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string file = path.string();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    yamlio::fail(file, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  MapReader top(root, file, "", std::max(1, root.Mark().line + 1));
  std::optional<MapReader> imu = top.map("imu");
  if (!imu) top.failMissing("imu");
  if (imu->has(key)) imu->fail(key, "a profile file cannot name another profile file");
  ImuConfig cfg;
  cfg.errors = imuProfile(cfg.profile);
  readImuKeys(*imu, cfg);
  imu->finish();
  top.finish();
  return cfg;
}

}  // namespace

ImuConfig readImuConfig(MapReader& m) {
  ImuConfig cfg;
  if (m.has("profile_file")) {
    // The file's profile and values are the starting point; naming a profile as well would
    // silently discard them.
    if (m.has("profile")) {
      m.fail(m.keyLine("profile") >= m.keyLine("profile_file") ? "profile" : "profile_file",
             "give either profile or profile_file (whose own profile key names its base), not both");
    }
    cfg = readProfileFile(m);
  } else {
    cfg.errors = imuProfile(cfg.profile);
  }
  readImuKeys(m, cfg);
  return cfg;
}

GpsConfig readGpsConfig(MapReader& m, double drive_duration) {
  GpsConfig g;
  setIf(g.rate_hz, m.number("rate_hz", {0.0, 100.0, true, false}));
  setIf(g.pos_sigma_h, m.number("pos_sigma_h_m", kSigma));
  setIf(g.pos_sigma_v, m.number("pos_sigma_v_m", kSigma));
  setIf(g.vel_sigma, m.number("vel_sigma_mps", kSigma));
  setIf(g.gm_sigma_h, m.number("gm_sigma_h_m", kSigma));
  setIf(g.gm_sigma_v, m.number("gm_sigma_v_m", kSigma));
  setIf(g.gm_tau, m.number("gm_tau_s", kTau));
  setIf(g.lever_arm_b, m.vector3("lever_arm_m", Range::closed(-10.0, 10.0), 1.0, false));
  setIf(g.latency, m.number("latency_s", Range::closed(0.0, 5.0)));
  if (auto outages = m.list("outages")) {
    double prev_end = -1.0;
    for (const auto& item : *outages) {
      MapReader o(item.node, m.file(), item.path, item.line);
      OutageWindow w;
      w.start = o.requiredNumber("start_s", Range::nonNegative());
      w.duration = o.requiredNumber("duration_s", Range::positive());
      o.finish();
      if (w.start < prev_end) {
        o.fail("start_s", "outages must be in time order and not overlap: starts at " + formatNumber(w.start) +
                              " s, before the previous outage ends (" + formatNumber(prev_end) + " s)");
      }
      if (drive_duration > 0.0 && w.start + w.duration > drive_duration + 1e-9) {
        o.fail("duration_s", "outage ends at " + formatNumber(w.start + w.duration) + " s, after the end of the drive (" +
                                 formatNumber(drive_duration) + " s)");
      }
      prev_end = w.start + w.duration;
      g.outages.push_back(w);
    }
  }
  if (auto o = m.map("outliers")) {
    g.outlier_rate = o->requiredNumber("rate", {0.0, 1.0, false, true});
    g.outlier_size = o->requiredNumber("size_m", kSigma);
    o->finish();
  }
  if (auto r = m.map("reported_sigmas")) {
    g.reported_pos_sigma_h = r->number("pos_h_m", Range::positive());
    g.reported_pos_sigma_v = r->number("pos_v_m", Range::positive());
    g.reported_vel_sigma = r->number("vel_mps", Range::positive());
    r->finish();
  }
  // The filter weights each fix by its reported sigma, which defaults to the simulated one.
  const auto needPositive = [&](double white, double gm, const std::optional<double>& reported, const char* key) {
    if (!reported && std::hypot(white, gm) <= 0.0) {
      m.fail(key, "the fixes would report a zero sigma: give a noise level or gps.reported_sigmas");
    }
  };
  needPositive(g.pos_sigma_h, g.gm_sigma_h, g.reported_pos_sigma_h, "pos_sigma_h_m");
  needPositive(g.pos_sigma_v, g.gm_sigma_v, g.reported_pos_sigma_v, "pos_sigma_v_m");
  needPositive(g.vel_sigma, 0.0, g.reported_vel_sigma, "vel_sigma_mps");
  return g;
}

// vehicle: the car's own departures from the rolling-wheel constraints (sim/scenario.hpp). The
// bounds are what a road car can do: a cornering compliance up to 10 deg of slip per g, random
// lateral and vertical velocities up to 1 m/s, a mounting error within +-10 deg per axis (beyond
// that an installation is not "misaligned" but mounted another way: imu.mounting_rpy_deg).
VehicleConfig readVehicleConfig(MapReader& m) {
  VehicleConfig v;
  setIf(v.slip_per_lateral_accel, m.number("slip_deg_per_g", Range::closed(0.0, 10.0), kDeg / kStandardGravity));
  setIf(v.slip_noise_sigma, m.number("slip_noise_mps", Range::closed(0.0, 1.0)));
  setIf(v.slip_noise_tau, m.number("slip_noise_tau_s", Range::closed(0.05, 100.0)));
  setIf(v.roughness_sigma, m.number("roughness_mps", Range::closed(0.0, 1.0)));
  setIf(v.roughness_tau, m.number("roughness_tau_s", Range::closed(0.05, 100.0)));
  // A car's rocking at a light: millimetres per second; 0.1 m/s would be a car being pushed.
  setIf(v.idle_sigma, m.number("idle_mps", Range::closed(0.0, 0.1)));
  setIf(v.idle_tau, m.number("idle_tau_s", Range::closed(0.05, 100.0)));
  setIf(v.mounting_error_rpy, m.vector3("mounting_error_deg", Range::closed(-10.0, 10.0), kDeg, false));
  return v;
}

// odometer: the car's wheel-pulse counter (sim/odometer_model.hpp). Bounds: what wheel-speed
// sensors of road cars are (a tone ring of 4 to 1000 edges per revolution on a wheel of 0.1 to
// 1 m radius, read at up to 1 kHz), an effective-radius error within 20 %, tyre slip up to 1 m/s.
OdometerSensor readOdometerSensor(MapReader& m) {
  OdometerSensor o;
  o.present = true;
  setIf(o.rate_hz, m.number("rate_hz", {0.0, 1000.0, true, false}));
  setIf(o.wheel_radius, m.number("wheel_radius_m", Range::closed(0.1, 1.0)));
  if (auto n = m.integer("pulses_per_rev", 4, 1000)) o.pulses_per_rev = static_cast<int>(*n);
  setIf(o.scale_sigma, m.number("scale_factor_sigma_pct", Range::closed(0.0, 20.0), 0.01));
  setIf(o.speed_noise, m.number("speed_noise_mps", Range::closed(0.0, 1.0)));
  setIf(o.dropout, m.number("dropout_probability", {0.0, 1.0, false, true}));
  return o;
}

namespace {

OdometerSettings readOdometerSettings(MapReader& m) {
  OdometerSettings o;
  o.sigma_speed = m.number("sigma_speed_mps", Range::open(0.0, 10.0));
  o.scale_sigma = m.number("scale_sigma_pct", Range::open(0.0, 20.0), 0.01);
  o.window = m.number("window_s", Range::closed(0.0, 1.0));
  return o;
}

NhcSettings readNhcSettings(MapReader& m) {
  NhcSettings n;
  setIf(n.rate_hz, m.number("rate_hz", {0.0, 1000.0, true, false}));
  n.sigma_lateral = m.number("sigma_lateral_mps", Range::open(0.0, 10.0));
  n.sigma_vertical = m.number("sigma_vertical_mps", Range::open(0.0, 10.0));
  n.tau_lateral = m.number("tau_lateral_s", Range::closed(0.0, 100.0));
  n.tau_vertical = m.number("tau_vertical_s", Range::closed(0.0, 100.0));
  n.slip_per_lateral_accel = m.number("slip_deg_per_g", Range::closed(0.0, 10.0), kDeg / kStandardGravity);
  n.mounting_rpy = m.vector3("mounting_rpy_deg", Range::closed(-180.0, 180.0), kDeg, false);
  setIf(n.lever_arm_b, m.vector3("lever_arm_m", Range::closed(-10.0, 10.0), 1.0, false));
  return n;
}

ZuptSettings readZuptSettings(MapReader& m) {
  ZuptSettings z;
  setIf(z.window, m.number("window_s", Range::closed(0.02, 2.0)));
  setIf(z.false_alarm, m.number("false_alarm", Range::open(0.0, 0.5)));
  z.threshold = m.number("threshold", Range::positive());
  setIf(z.max_speed, m.number("max_speed_mps", Range::closed(0.0, 10.0)));
  z.sigma_velocity = m.number("sigma_velocity_mps", Range::open(0.0, 1.0));
  return z;
}

}  // namespace

FilterSettings readFilterSettings(MapReader& m) {
  FilterSettings f;
  if (auto nhc = m.map("nhc")) {
    f.nhc = readNhcSettings(*nhc);
    nhc->finish();
  }
  if (auto zupt = m.map("zupt")) {
    f.zupt = readZuptSettings(*zupt);
    zupt->finish();
  }
  if (auto odo = m.map("odometer")) {
    f.odometer = readOdometerSettings(*odo);
    odo->finish();
  }
  if (auto items = m.list("estimators")) {
    if (items->empty()) m.fail("estimators", "needs at least one estimator (one of: " + joined(estimatorNames()) + ")");
    f.estimators.clear();
    for (const auto& item : *items) {
      const auto& names = estimatorNames();
      if (!item.node.IsScalar()) yamlio::fail(m.file(), item.line, item.path, "expected an estimator name, got " + describeNode(item.node));
      const std::string name = item.node.Scalar();
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        yamlio::fail(m.file(), item.line, item.path, "unknown estimator '" + name + "' (one of: " + joined(names) + ")");
      }
      if (std::find(f.estimators.begin(), f.estimators.end(), name) != f.estimators.end()) {
        yamlio::fail(m.file(), item.line, item.path, "estimator '" + name + "' is listed twice");
      }
      f.estimators.push_back(name);
    }
  }
  const NoiseKeys k = readNoiseKeys(m);
  f.gyro_arw = k.gyro_arw;
  f.accel_vrw = k.accel_vrw;
  f.gyro_gm_sigma = k.gyro_gm_sigma;
  f.gyro_gm_tau = k.gyro_gm_tau;
  f.accel_gm_sigma = k.accel_gm_sigma;
  f.accel_gm_tau = k.accel_gm_tau;
  setIf(f.q_scale_attitude, m.number("q_scale_attitude", Range::positive()));
  setIf(f.q_scale_velocity, m.number("q_scale_velocity", Range::positive()));
  setIf(f.q_scale_gyro, m.number("q_scale_gyro", Range::positive()));
  setIf(f.q_scale_accel, m.number("q_scale_accel", Range::positive()));
  setIf(f.r_scale_position, m.number("r_scale_position", Range::positive()));
  setIf(f.r_scale_velocity, m.number("r_scale_velocity", Range::positive()));
  setIf(f.gate_probability, m.number("gate_probability", Range::open(0.0, 1.0)));
  f.idle_sigma = m.number("idle_mps", Range::closed(0.0, 0.1));
  f.idle_tau = m.number("idle_tau_s", Range::closed(0.05, 100.0));
  setIf(f.gps_reset_after, m.number("gps_reset_after_s", Range::nonNegative()));
  f.gps_min_pos_sigma = m.number("gps_min_pos_sigma_m", Range::closed(0.0, 100.0));
  f.gps_min_vel_sigma = m.number("gps_min_vel_sigma_mps", Range::closed(0.0, 10.0));
  // The filter's state history holds 1.28 s at 50 Hz (nav::Ekf::History); an older fix is rejected
  // and counted (warning gps_fix_time_rejected), so the range stops at the truth's own 5 s.
  f.gps_latency = m.number("gps_latency_s", Range::closed(0.0, 5.0));
  f.gps_error_sigma_h = m.number("gps_error_sigma_h_m", Range::closed(0.0, 100.0));
  f.gps_error_sigma_v = m.number("gps_error_sigma_v_m", Range::closed(0.0, 100.0));
  f.gps_error_tau = m.number("gps_error_tau_s", Range::closed(1.0, 1e6));
  f.gyro_scale_sigma = m.vector3("gyro_scale_sigma_ppm", Range::closed(0.0, 1e5), 1e-6);
  f.accel_scale_sigma = m.vector3("accel_scale_sigma_ppm", Range::closed(0.0, 1e5), 1e-6);
  f.gyro_g_sensitivity_sigma = m.number("gyro_g_sensitivity_sigma_dph_per_g", Range::closed(0.0, 1e5),
                                        kDegPerHour / kStandardGravity);
  setIf(f.alignment_speed, m.number("alignment_speed_mps", Range::positive()));
  if (auto az = m.choice("azimuth", {"given", "gps", "unknown"}, "azimuth source")) {
    f.azimuth_given = *az != "gps";
    f.azimuth_unknown = *az == "unknown";
    // Uniform in +-180 deg: its standard deviation, 360 deg / sqrt(12).
    if (f.azimuth_unknown) f.azimuth_sigma = std::numbers::pi / std::sqrt(3.0);
  }
  if (auto s = m.number("azimuth_sigma_deg", Range::closed(0.0, 180.0), kDeg)) {
    if (!f.azimuth_given || f.azimuth_unknown)
      m.fail("azimuth_sigma_deg", "applies only with 'azimuth: given' (the GPS-derived azimuth has no preset sigma, an "
                                  "unknown one is uniform in +-180 deg)");
    f.azimuth_sigma = *s;
  }
  setIf(f.output_rate_hz, m.number("output_rate_hz", Range::positive()));
  f.p0_pos = m.vector3("p0_pos_m", kSigma);
  f.p0_vel = m.vector3("p0_vel_mps", kSigma);
  f.p0_att = m.vector3("p0_att_deg", Range::closed(0.0, 180.0), kDeg);
  // The SI forms let a written-out configuration (insmc export) read back to the same bits.
  f.p0_gyro_bias =
      quantity3(m, {{"p0_gyro_bias_dph", kDegPerHour}, {"p0_gyro_bias_dps", kDeg}, {"p0_gyro_bias_rad_s", 1.0}}, kSigma);
  f.p0_accel_bias =
      quantity3(m, {{"p0_accel_bias_mg", kMg}, {"p0_accel_bias_ug", kUg}, {"p0_accel_bias_mps2", 1.0}}, kSigma);
  if (auto n = m.integer("covariance_decimation", 1, 1000)) f.covariance_decimation = static_cast<int>(*n);
  return f;
}

ImuConfig parseImuConfig(const YAML::Node& node, const std::string& file, const std::string& key_path) {
  MapReader m(node, file, key_path, node.Mark().line + 1);
  ImuConfig cfg = readImuConfig(m);
  m.finish();
  return cfg;
}

FilterSettings parseFilterSettings(const YAML::Node& node, const std::string& file, const std::string& key_path) {
  MapReader m(node, file, key_path, node.Mark().line + 1);
  FilterSettings f = readFilterSettings(m);
  m.finish();
  return f;
}

// ---- Segments and the drive plan ----

namespace {

const std::vector<std::string> kSegmentKinds = {"accelerate", "cruise", "turn", "climb", "brake", "wait"};

Segment readSegment(const MapReader::Item& item, const std::string& file) {
  const std::string example = "a segment is one mapping such as '- cruise: {duration_s: 10}' (kinds: " + joined(kSegmentKinds) + ")";
  if (!item.node.IsMap() || item.node.size() != 1) yamlio::fail(file, item.line, item.path, example);
  const auto it = item.node.begin();
  if (!it->first.IsScalar()) yamlio::fail(file, item.line, item.path, example);
  const std::string kind = it->first.Scalar();
  const auto k = std::find(kSegmentKinds.begin(), kSegmentKinds.end(), kind);
  if (k == kSegmentKinds.end()) {
    yamlio::fail(file, item.line, item.path, "unknown segment kind '" + kind + "' (one of: " + joined(kSegmentKinds) + ")");
  }
  Segment s;
  s.kind = static_cast<Segment::Kind>(k - kSegmentKinds.begin());
  s.yaml_line = item.line;
  if (it->second.IsNull()) yamlio::fail(file, item.line, item.path + "." + kind, "needs its parameters, e.g. '- cruise: {duration_s: 10}'");
  MapReader m(it->second, file, item.path + "." + kind, item.line);
  const Range kAccel = {0.0, 10.0, true, false};  // (0, ~1 g]: beyond that no car drives
  switch (s.kind) {
    case Segment::Kind::Accelerate:
      s.speed = m.requiredNumber("speed_mps", {0.0, 100.0, true, false});
      s.accel = m.requiredNumber("accel_mps2", kAccel);
      break;
    case Segment::Kind::Cruise:
    case Segment::Kind::Wait:
      s.duration = m.requiredNumber("duration_s", Range::positive());
      break;
    case Segment::Kind::Turn: {
      s.turn_angle = m.requiredNumber("angle_deg", Range::closed(-1080.0, 1080.0), kDeg);
      if (s.turn_angle == 0.0) m.fail("angle_deg", "must not be 0");
      const bool has_rate = m.has("rate_dps"), has_radius = m.has("radius_m");
      if (has_rate && has_radius) {
        m.fail(m.keyLine("radius_m") >= m.keyLine("rate_dps") ? "radius_m" : "rate_dps",
               "give either rate_dps or radius_m, not both");
      }
      if (!has_rate && !has_radius) m.fail("rate_dps", "missing: a turn needs either rate_dps or radius_m");
      s.turn_rate = m.number("rate_dps", {0.0, 180.0, true, false}, kDeg).value_or(0.0);
      s.turn_radius = m.number("radius_m", Range::positive()).value_or(0.0);
      break;
    }
    case Segment::Kind::Climb:
      s.grade = m.requiredNumber("grade_pct", Range::closed(-50.0, 50.0), 1e-2);
      if (s.grade == 0.0) m.fail("grade_pct", "must not be 0 (a level segment is a cruise)");
      s.duration = m.requiredNumber("duration_s", Range::positive());
      break;
    case Segment::Kind::Brake:
      s.accel = m.requiredNumber("accel_mps2", kAccel);
      break;
  }
  setIf(s.jerk_time, m.number("jerk_time_s", {0.0, 10.0, true, false}));
  m.finish();
  return s;
}

// Ramp factor in [0, 1]: linear up over [0, tj], 1, linear down over [T - tj, T] (a triangle if
// T = 2 tj). Its integral over [0, T] is T - tj for any symmetric ramp shape, so the speed and
// heading changes match the truth generator's raised-cosine ramps exactly, the path to first order.
double trapezoid(double tau, double T, double tj) {
  if (tau <= 0.0 || tau >= T) return 0.0;
  return std::min({1.0, tau / tj, (T - tau) / tj});
}

}  // namespace

DrivePlan planDrive(const Scenario& sc, double dt) {
  DrivePlan plan;
  double t = sc.alignment_duration;
  double v = 0.0;
  double psi = sc.start.azimuth;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < sc.segments.size(); ++i) {
    const Segment& s = sc.segments[i];
    const std::string path = "segments[" + std::to_string(i) + "]";
    const auto bad = [&](const std::string& msg) { yamlio::fail(sc.source_path, s.yaml_line, path, msg); };
    // A pulse of a command (acceleration, yaw rate) whose integral is `area`, at `peak` with ramps
    // of jerk_time; too small an area for the peak gives two ramps with a lower peak (as the truth
    // generator's profile does). Returns the signed peak and sets the duration T.
    double T = 0.0;
    const auto pulse = [&](double area, double peak) {
      double hold = std::abs(area) / peak - s.jerk_time;
      if (hold < 1e-9) {
        hold = 0.0;
        peak = std::abs(area) / s.jerk_time;
      }
      T = 2.0 * s.jerk_time + hold;
      return area > 0.0 ? peak : -peak;
    };
    double a_cmd = 0.0, rate_cmd = 0.0, grade_cmd = 0.0;  // peak commands of the segment
    double v_target = v;
    switch (s.kind) {
      case Segment::Kind::Accelerate:
        if (std::abs(s.speed - v) < 1e-9) bad("the vehicle is already at " + formatNumber(v) + " m/s");
        a_cmd = pulse(s.speed - v, s.accel);
        v_target = s.speed;
        break;
      case Segment::Kind::Brake:
        if (v <= 0.0) bad("brake at standstill: the vehicle is not moving");
        a_cmd = pulse(-v, s.accel);
        v_target = 0.0;
        break;
      case Segment::Kind::Cruise:
        if (v <= 0.0) bad("cruise at standstill: accelerate first, or use wait");
        T = s.duration;
        break;
      case Segment::Kind::Wait:
        if (v > 0.0) bad("wait while moving at " + formatNumber(v) + " m/s: brake first");
        T = s.duration;
        break;
      case Segment::Kind::Turn:
        if (v <= 0.0) bad("turn at standstill: a car turns only while moving");
        rate_cmd = pulse(s.turn_angle, s.turn_rate > 0.0 ? s.turn_rate : v / s.turn_radius);
        break;
      case Segment::Kind::Climb:
        if (v <= 0.0) bad("climb at standstill: accelerate first");
        if (s.duration < 2.0 * s.jerk_time) {
          bad("the climb's " + formatNumber(s.duration) + " s cannot hold its grade ramps in and out (2 x jerk_time_s " +
              formatNumber(s.jerk_time) + " s)");
        }
        T = s.duration;
        grade_cmd = s.grade;
        break;
    }
    // RK4 over the shaped commands; state (v, psi, E, N, U).
    const int n = std::max(1, static_cast<int>(std::ceil(T / dt)));
    const double h = T / n;
    const auto deriv = [&](double tau, double vv, double pp) {
      const double a = a_cmd * trapezoid(tau, T, s.jerk_time);
      const double r = rate_cmd * trapezoid(tau, T, s.jerk_time);
      const double th = std::atan(grade_cmd * trapezoid(tau, T, s.jerk_time));
      struct D {
        double dv, dpsi;
        Eigen::Vector3d dp;
      };
      return D{a, r, Eigen::Vector3d(vv * std::cos(th) * std::sin(pp), vv * std::cos(th) * std::cos(pp), vv * std::sin(th))};
    };
    const double v0 = v;
    double dist = 0.0;
    for (int k = 0; k < n; ++k) {
      const double tau = k * h;
      const auto k1 = deriv(tau, v, psi);
      const auto k2 = deriv(tau + h / 2, v + h / 2 * k1.dv, psi + h / 2 * k1.dpsi);
      const auto k3 = deriv(tau + h / 2, v + h / 2 * k2.dv, psi + h / 2 * k2.dpsi);
      const auto k4 = deriv(tau + h, v + h * k3.dv, psi + h * k3.dpsi);
      const double dv = h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
      dist += h * (v + 0.5 * dv);
      v += dv;
      psi += h / 6 * (k1.dpsi + 2 * k2.dpsi + 2 * k3.dpsi + k4.dpsi);
      p += h / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    }
    v = v_target;  // exact by construction; removes the integration's rounding
    plan.distance += dist;
    PlannedSegment ps;
    ps.t_start = t;
    t += T;
    ps.t_end = t;
    ps.speed_start = v0;
    ps.speed_end = v;
    ps.end_enu = p;
    ps.azimuth_end = psi;
    plan.segments.push_back(ps);
  }
  plan.duration = t;
  plan.end_enu = p;
  return plan;
}

// ---- The whole file ----

Scenario loadScenarioFromString(const std::string& text, const std::string& pseudo_path) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    yamlio::fail(pseudo_path, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  MapReader m(root, pseudo_path, "", std::max(1, root.Mark().line + 1));
  Scenario sc;
  sc.source_path = pseudo_path;
  sc.name = std::filesystem::path(pseudo_path).stem().string();
  setIf(sc.name, m.string("name"));
  setIf(sc.description, m.string("description"));
  if (auto st = m.map("start")) {
    setIf(sc.start.lat, st->number("lat_deg", Range::open(-90.0, 90.0), kDeg));
    setIf(sc.start.lon, st->number("lon_deg", Range::closed(-180.0, 180.0), kDeg));
    setIf(sc.start.h, st->number("h_m", Range::closed(-1000.0, 10000.0)));
    setIf(sc.start.azimuth, st->number("azimuth_deg", Range::closed(-360.0, 360.0), kDeg));
    st->finish();
  }
  setIf(sc.alignment_duration, m.number("alignment_s", Range::nonNegative()));
  const auto segments = m.list("segments");
  if (!segments) m.failMissing("segments");
  if (segments->empty()) m.fail("segments", "needs at least one segment (a static test is one 'wait')");
  for (const auto& item : *segments) sc.segments.push_back(readSegment(item, pseudo_path));

  std::optional<MapReader> imu = m.map("imu");
  if (!imu) imu.emplace(YAML::Node(), pseudo_path, "imu", 1);
  sc.imu = readImuConfig(*imu);
  imu->finish();
  if (auto vehicle = m.map("vehicle")) {
    sc.vehicle = readVehicleConfig(*vehicle);
    vehicle->finish();
  }
  if (auto odo = m.map("odometer")) {
    sc.odometer = readOdometerSensor(*odo);
    const double every = sc.imu.rate_hz / sc.odometer.rate_hz;
    if (std::abs(every - std::round(every)) > 1e-9 * every)
      odo->fail("rate_hz", "must divide imu.rate_hz (" + formatNumber(sc.imu.rate_hz) + " Hz): the counter is read at IMU samples");
    odo->finish();
  }

  const DrivePlan plan = planDrive(sc);

  std::optional<MapReader> gps = m.map("gps");
  if (!gps) gps.emplace(YAML::Node(), pseudo_path, "gps", 1);
  sc.gps = readGpsConfig(*gps, plan.duration);
  gps->finish();
  if (sc.gps.rate_hz > sc.imu.rate_hz) {
    gps->fail("rate_hz", "must not exceed imu.rate_hz (" + formatNumber(sc.imu.rate_hz) + " Hz)");
  }

  if (auto n = m.integer("trials", 1, 10'000'000)) sc.trials = static_cast<int>(*n);
  setIf(sc.seed, m.unsignedInteger("seed"));

  std::optional<MapReader> filter = m.map("filter");
  if (!filter) filter.emplace(YAML::Node(), pseudo_path, "filter", 1);
  sc.filter = readFilterSettings(*filter);
  filter->finish();
  // The stop detector of the *_zupt estimators holds at most StopDetector::kMaxWindow samples and
  // needs two.
  const bool zupt = std::any_of(sc.filter.estimators.begin(), sc.filter.estimators.end(),
                                [](const std::string& e) { return e.ends_with("_zupt"); });
  if (const std::string why = zuptWindowProblem(sc.filter.zupt.window, sc.imu.rate_hz); zupt && !why.empty())
    filter->fail("zupt", why);
  // The ekf16_odo* estimators read the car's odometer.
  for (const std::string& e : sc.filter.estimators)
    if (estimatorLayout(e) == nav::state::kOdo && !sc.odometer.present)
      filter->fail("estimators", "'" + e + "' reads the wheel odometer, but the scenario has no odometer: block");
  if (sc.filter.output_rate_hz > sc.imu.rate_hz) {
    filter->fail("output_rate_hz", "must not exceed imu.rate_hz (" + formatNumber(sc.imu.rate_hz) + " Hz)");
  }
  m.finish();
  return sc;
}

Scenario loadScenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open the scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  return loadScenarioFromString(text.str(), path);
}

}  // namespace sim
