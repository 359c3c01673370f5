#include "replay/replay_config.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sim/filter_setup.hpp"
#include "sim/scenario_io.hpp"

namespace replay {
namespace {

namespace fs = std::filesystem;
using sim::yamlio::MapReader;
using sim::yamlio::Range;
constexpr double kDeg = std::numbers::pi / 180.0;

std::string resolve(MapReader& m, const std::string& key, const std::string& base_dir) {
  const int line = m.has(key) ? m.keyLine(key) : m.line();
  auto s = m.string(key);
  if (!s) m.failMissing(key);
  const fs::path p(*s);
  std::vector<fs::path> tried;
  if (p.is_absolute()) {
    tried.push_back(p);
  } else {
    if (!base_dir.empty()) tried.push_back(fs::path(base_dir) / p);
    tried.push_back(p);
    if (const char* src = std::getenv("INSMC_SOURCE_DIR")) tried.push_back(fs::path(src) / p);
  }
  for (const fs::path& t : tried) {
    std::error_code ec;
    if (fs::is_regular_file(t, ec)) return t.lexically_normal().string();
  }
  std::string where;
  for (const fs::path& t : tried) where += (where.empty() ? "" : ", ") + t.string();
  sim::yamlio::fail(m.file(), line, m.keyPath(key), "file not found (tried " + where + ")");
}

// Format problems found by the readers' own checks become file errors at the mapping.
template <class F>
auto atMapping(MapReader& m, F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    sim::yamlio::fail(m.file(), m.line(), m.path(), e.what());
  }
}

}  // namespace

sim::OutageWindow parseOutage(const std::string& text) {
  const std::size_t c = text.find(':');
  double a = 0.0, b = 0.0;
  if (c == std::string::npos || !parseDouble(text.substr(0, c), a) || !parseDouble(text.substr(c + 1), b) || a < 0.0 ||
      !(b > 0.0))
    throw std::invalid_argument("--outage '" + text + "': expected START:DURATION in seconds (START >= 0, DURATION > 0)");
  return {a, b};
}

ReplayConfig loadReplayConfigFromString(const std::string& text, const std::string& pseudo_path,
                                        const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    sim::yamlio::fail(pseudo_path, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  MapReader m(root, pseudo_path, "", std::max(1, root.Mark().line + 1));
  ReplayConfig c;
  c.source_path = pseudo_path;
  c.name = fs::path(pseudo_path).stem().string();
  if (auto s = m.string("name")) c.name = *s;
  if (auto s = m.string("description")) c.description = *s;

  auto imu_log = m.map("imu_log");
  if (!imu_log) m.failMissing("imu_log");
  c.imu_file = resolve(*imu_log, "file", base_dir);
  c.imu_format = readImuLogFormat(*imu_log);
  atMapping(*imu_log, [&] {
    validateImuLogFormat(c.imu_format);
    return 0;
  });
  imu_log->finish();

  auto gnss_log = m.map("gnss_log");
  if (!gnss_log) m.failMissing("gnss_log");
  c.gnss_file = resolve(*gnss_log, "file", base_dir);
  c.gnss_format = readGnssLogFormat(*gnss_log);
  if (auto noise = gnss_log->map("noise")) {
    c.gnss_noise = readGnssNoise(*noise);
    noise->finish();
  }
  gnss_log->finish();

  if (auto ref = m.map("reference_log")) {
    c.reference_file = resolve(*ref, "file", base_dir);
    c.reference_format = readReferenceLogFormat(*ref);
    ref->finish();
  }

  if (auto odo = m.map("odometer_log")) {
    c.odometer_file = resolve(*odo, "file", base_dir);
    c.odometer_format = readOdometerLogFormat(*odo);
    // The simulation's lost-reading rate has no meaning for a log (its lost readings are gaps
    // between records): refused rather than ignored.
    if (odo->has("dropout_probability"))
      odo->fail("dropout_probability", "is the simulated odometer's; a log's lost readings are the gaps between its records");
    c.odometer = sim::readOdometerSensor(*odo);
    odo->finish();
  }

  std::optional<MapReader> imu = m.map("imu");
  if (!imu) imu.emplace(YAML::Node(), pseudo_path, "imu", 1);
  c.imu = sim::readImuConfig(*imu);
  imu->finish();

  if (auto l = m.vector3("lever_arm_m", Range::closed(-10.0, 10.0), 1.0, false)) c.lever_arm_b = *l;

  if (auto a = m.map("alignment")) {
    if (auto v = a->number("level_s", Range::nonNegative())) c.level_s = *v;
    if (auto v = a->number("azimuth_deg", Range::closed(-360.0, 360.0), kDeg)) c.azimuth = *v;
    const bool has_bias_key = a->has("gyro_bias_from_static");
    if (auto b = a->take("gyro_bias_from_static"); b.IsDefined()) {
      try {
        c.gyro_bias_from_static = b.as<bool>();
      } catch (const YAML::Exception&) {
        a->fail("gyro_bias_from_static", "must be true or false");
      }
    }
    // The given attitude exists only without levelling, and then it must say how sure it is.
    for (const char* k : {"roll_deg", "pitch_deg", "tilt_sigma_deg"})
      if (c.level_s > 0.0 && a->has(k)) a->fail(k, "is the given attitude at the log's start: only with level_s: 0");
    if (auto v = a->number("roll_deg", Range::closed(-180.0, 180.0), kDeg)) c.roll = *v;
    if (auto v = a->number("pitch_deg", Range::closed(-90.0, 90.0), kDeg)) c.pitch = *v;
    if (c.level_s <= 0.0) {
      if (!a->has("tilt_sigma_deg")) a->fail("level_s", "0 (no levelling) needs tilt_sigma_deg, the 1-sigma of the given roll_deg / pitch_deg");
      c.tilt_sigma = *a->number("tilt_sigma_deg", Range::closed(0.0, 90.0), kDeg);
      if (has_bias_key && c.gyro_bias_from_static) a->fail("gyro_bias_from_static", "needs a static levelling period (level_s > 0)");
      c.gyro_bias_from_static = false;
    }
    c.start_velocity = a->vector3("start_velocity_mps", Range::closed(-1000.0, 1000.0), 1.0, false);
    if (auto v = a->vector3("start_velocity_sigma_mps", Range::closed(0.0, 100.0))) {
      if (!c.start_velocity) a->fail("start_velocity_sigma_mps", "needs start_velocity_mps");
      c.start_velocity_sigma = *v;
    }
    a->finish();
  } else {
    sim::yamlio::fail(pseudo_path, m.line(), "alignment",
                      "missing: say how the filter starts (level_s, or level_s: 0 with roll_deg, pitch_deg, tilt_sigma_deg)");
  }

  std::optional<MapReader> filter = m.map("filter");
  if (!filter) filter.emplace(YAML::Node(), pseudo_path, "filter", 1);
  const bool has_estimators = filter->has("estimators");
  const int est_line = has_estimators ? filter->keyLine("estimators") : filter->line();
  c.filter = sim::readFilterSettings(*filter);
  filter->finish();
  if (!has_estimators) c.filter.estimators = {"ekf15_full"};
  if (c.filter.estimators.size() != 1 || sim::estimatorLayout(c.filter.estimators[0]) == 0)
    sim::yamlio::fail(pseudo_path, est_line, "filter.estimators",
                      "a replay runs one filter: exactly one of ekf15_full, ekf15_paper, ekf9_full, ekf9_paper, "
                      "ekf18_gps, ekf21_sf, ekf24, ekf27_gs, ekf33, or iekf9, iekf15, iekf18_gps, iekf21_sf, iekf24, iekf27_gs, iekf33");
  const std::string& est = c.filter.estimators[0];
  if (sim::estimatorLayout(est) == nav::state::kComplete)
    sim::yamlio::fail(pseudo_path, est_line, "filter.estimators",
                      est + " is Monte Carlo only: a replay config has no keys for its misalignment and in-run drift "
                            "models yet; use ekf33");
  // The odometer estimators read an odometer_log; no other estimator does, so one given to them
  // would be ignored.
  if ((sim::estimatorLayout(est) == nav::state::kOdo) != c.odometer_file.has_value())
    sim::yamlio::fail(pseudo_path, est_line, "filter.estimators",
                      c.odometer_file ? est + " does not read the odometer_log (the ekf16_odo* estimators do)"
                                      : est + " reads the wheel odometer: give an odometer_log");
  // The stop detector's window must fit it at the IMU's rate, as a scenario's.
  if (const std::string why = sim::zuptWindowProblem(c.filter.zupt.window, c.imu.rate_hz); est.ends_with("_zupt") && !why.empty())
    sim::yamlio::fail(pseudo_path, est_line, "filter.zupt", why);
  if (nav::layoutBlocks(sim::estimatorLayout(est)).gps_error.dof > 0 &&
      !(c.filter.gps_error_sigma_h && c.filter.gps_error_sigma_v && c.filter.gps_error_tau))
    sim::yamlio::fail(pseudo_path, est_line, "filter.estimators",
                      est + " carries the receiver's coloured position error as states: give its model as "
                            "filter.gps_error_sigma_h_m, gps_error_sigma_v_m and gps_error_tau_s (a log has no truth "
                            "to take it from)");

  if (auto o = m.map("output")) {
    if (auto v = o->number("interval_s", Range::nonNegative())) c.output_interval = *v;
    if (auto v = o->number("start_s", Range::nonNegative())) c.start_s = *v;
    if (auto v = o->number("end_s", Range::positive())) c.end_s = *v;
    if (c.end_s <= c.start_s) o->fail("end_s", "must be after start_s");
    if (auto items = o->list("outages")) {
      double prev_end = -1.0;
      for (const auto& it : *items) {
        MapReader w(it.node, pseudo_path, it.path, it.line);
        sim::OutageWindow win;
        win.start = w.requiredNumber("start_s", Range::nonNegative());
        win.duration = w.requiredNumber("duration_s", Range::positive());
        w.finish();
        if (win.start < prev_end) w.fail("start_s", "outages must be sorted and must not overlap");
        prev_end = win.start + win.duration;
        c.outages.push_back(win);
      }
    }
    o->finish();
  }
  m.finish();
  return c;
}

ReplayConfig loadReplayConfig(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw sim::ScenarioError(path + ": cannot open the replay config");
  std::ostringstream text;
  text << in.rdbuf();
  return loadReplayConfigFromString(text.str(), path, fs::path(path).parent_path().string());
}

sim::Scenario scenarioView(const ReplayConfig& c) {
  sim::Scenario sc;
  sc.name = c.name;
  sc.source_path = c.source_path;
  sc.imu = c.imu;
  sc.filter = c.filter;
  sc.gps.lever_arm_b = c.lever_arm_b;
  sc.odometer = c.odometer;
  sc.alignment_duration = c.level_s;
  return sc;
}

nav::AlignmentSettings alignmentSettingsOf(const ReplayConfig& c) {
  nav::AlignmentSettings a = sim::alignmentSettingsOf(scenarioView(c));
  a.roll = c.roll;
  a.pitch = c.pitch;
  a.tilt_sigma = c.tilt_sigma;
  a.gyro_bias_from_static = c.gyro_bias_from_static && c.level_s > 0.0;
  a.has_start_velocity = c.start_velocity.has_value();
  if (c.start_velocity) a.start_velocity_l = *c.start_velocity;
  a.start_velocity_sigma = c.start_velocity_sigma;
  return a;
}

}  // namespace replay
