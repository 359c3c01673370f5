#include "study/export.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include <yaml-cpp/yaml.h>

#include "mc/trial.hpp"
#include "replay/replay_config.hpp"
#include "sim/filter_setup.hpp"
#include "sim/imu_profiles.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"
#include "sim/vehicle_motion.hpp"
#include "study/files.hpp"
#include "study/result_dir.hpp"
#include "study/run.hpp"

namespace study {
namespace {

namespace fs = std::filesystem;

// The factors the readers multiply the files' and configs' values by (replay/*.cpp,
// sim/scenario_io.cpp), so values can be written to read back to the same bits.
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDegPerHourPerG = kDeg / 3600.0 / 9.80665;  // deg/h per g -> rad/s per m/s^2
constexpr long long kWeekS = 604800;
constexpr long long kGpsEpochUnixS = 315964800;  // 1980-01-06 in seconds since 1970 (replay/gnss_log.cpp)
constexpr int kRtklibQ = 5;                      // RTKLIB's "single": a stand-alone receiver's fix

const char* kImuFile = "imu.txt";
const char* kGnssFile = "gnss.txt";
const char* kPosFile = "gnss.pos";
const char* kNavFile = "truth.nav";
const char* kOdometerFile = "odometer.csv";
const char* kReplayFile = "replay.yaml";
const char* kReplayRtklibFile = "replay_rtklib.yaml";
const char* kReadmeFile = "README.txt";
const char* kMarker = "export.json";

// The double y nearest x / to_si whose product y * to_si is x again, if one is within a few ulps
// (a reader multiplies the text's value by to_si): then the text reads back to x bit for bit.
double preimage(double x, double to_si) {
  const double y0 = x / to_si;
  if (to_si == 1.0 || !std::isfinite(y0) || y0 * to_si == x) return y0;
  double lo = y0, hi = y0;
  for (int i = 0; i < 8; ++i) {
    hi = std::nextafter(hi, std::numeric_limits<double>::infinity());
    lo = std::nextafter(lo, -std::numeric_limits<double>::infinity());
    if (hi * to_si == x) return hi;
    if (lo * to_si == x) return lo;
  }
  return y0;
}

// For the configs, readable too: the shortest decimal text (1 to 17 significant digits) whose value
// times to_si is x, else preimage's.
std::string num(double x, double to_si = 1.0) {
  if (std::isfinite(x) && std::isfinite(x / to_si)) {
    std::array<char, 40> buf{};
    for (int digits = 1; digits <= 17; ++digits) {
      const auto end = std::to_chars(buf.data(), buf.data() + buf.size(), x / to_si, std::chars_format::general, digits).ptr;
      double y = 0.0;
      std::from_chars(buf.data(), end, y);
      if (y * to_si == x) return fmt(y);
    }
  }
  return fmt(preimage(x, to_si));
}
// For the data files: preimage alone (one division, a few multiplications).
std::string data(double x, double to_si) { return fmt(preimage(x, to_si)); }
std::string vec(const Eigen::Vector3d& v, double to_si = 1.0) {
  std::ostringstream s;
  s << '[' << num(v.x(), to_si) << ", " << num(v.y(), to_si) << ", " << num(v.z(), to_si) << ']';
  return s.str();
}
std::string quoted(const std::string& s) {
  YAML::Emitter e;
  e << YAML::DoubleQuoted << s;
  return e.c_str();
}

// Body right-forward-up to the forward-right-down axes of i2Nav files.
Eigen::Vector3d frd(const Eigen::Vector3d& v_rfu) { return {v_rfu.y(), v_rfu.x(), -v_rfu.z()}; }

// One delivered fix as the trial's filter took it.
struct ExportedFix {
  nav::GpsFix fix;         // fix.t: its time of validity
  double t_applied = 0.0;  // the IMU epoch the trial took it at [s, scenario time]
};

// GPST calendar text "yyyy/mm/dd hh:mm:ss.sss" (`decimals` digits) of week/sow, as RTKLIB writes it.
std::string gpstCalendar(int week, double sow, int decimals) {
  long long scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10;
  const long long units = std::llround(sow * static_cast<double>(scale));
  using namespace std::chrono;
  const sys_seconds ts{seconds{kGpsEpochUnixS + kWeekS * week + units / scale}};
  const sys_days day = floor<days>(ts);
  const year_month_day ymd{day};
  const hh_mm_ss<seconds> hms{ts - day};
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%04d/%02u/%02u %02lld:%02lld:%02lld", static_cast<int>(ymd.year()),
                              static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                              static_cast<long long>(hms.hours().count()), static_cast<long long>(hms.minutes().count()),
                              static_cast<long long>(hms.seconds().count()));
  if (decimals > 0) std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), ".%0*lld", decimals, units % scale);
  return buf;
}

// The fewest decimals (RTKLIB's default 3, up to 9) that put every time stamp within 10 ns of its
// value; RTKLIB's time text then carries the IMU epochs the fixes are stamped at.
int rtklibTimeDecimals(const std::vector<double>& sows) {
  for (int n = 3; n < 9; ++n) {
    const double scale = std::pow(10.0, n);
    bool ok = true;
    for (double s : sows) ok = ok && std::abs(std::round(s * scale) / scale - s) <= 1e-8;
    if (ok) return n;
  }
  return 9;
}

// The configuration `loaded` gives the replay, compared with the trial's field by field, exactly:
// the names of the fields that differ (empty: the replay runs the trial's filter).
std::vector<std::string> configDifferences(const replay::ReplayConfig& loaded, const nav::FilterConfig& trial_cfg,
                                           const nav::AlignmentSettings& trial_align, double given_azimuth) {
  std::vector<std::string> d;
  // Any motion: with every noise value given, the noise rule's motion must not matter, so the
  // configuration is built at rest (DriveMotion{}) where the trial used the drive's.
  const nav::ErrorModel model = sim::estimatorModel(loaded.filter.estimators.front());
  const int layout = mc::estimatorsOf(replay::scenarioView(loaded)).front().states();
  nav::FilterConfig c = sim::filterConfigOf(replay::scenarioView(loaded), model, sim::DriveMotion{}, 0.0, layout);
  sim::applyEstimatorOptions(loaded.filter.estimators.front(), c);
  const nav::FilterConfig& t = trial_cfg;
  const auto same = [&](const char* name, const auto& a, const auto& b) {
    if (!(a == b)) d.push_back(name);
  };
  // Angles the loader reads in degrees only: a double times pi / 180 cannot hit every double, so
  // these may come back one rounding off (2e-16 relative: 1e-9 m at the Earth's radius).
  const auto close = [&](const char* name, const auto& a, const auto& b) {
    const auto differs = [](double x, double y) { return std::abs(x - y) > 2.0 * std::numeric_limits<double>::epsilon() * std::abs(y); };
    bool off = false;
    if constexpr (std::is_same_v<std::decay_t<decltype(a)>, double>) off = differs(a, b);
    else for (int i = 0; i < 3; ++i) off = off || differs(a(i), b(i));
    if (off) d.push_back(name);
  };
  same("model", c.model, t.model);
  same("heading_coupling_min_accel", c.heading_coupling_min_accel, t.heading_coupling_min_accel);
  same("imu.gyro_arw", c.imu.gyro_arw, t.imu.gyro_arw);
  same("imu.accel_vrw", c.imu.accel_vrw, t.imu.accel_vrw);
  same("imu.gyro_drift.sigma", c.imu.gyro_drift.sigma, t.imu.gyro_drift.sigma);
  same("imu.gyro_drift.tau", c.imu.gyro_drift.tau, t.imu.gyro_drift.tau);
  same("imu.accel_bias.sigma", c.imu.accel_bias.sigma, t.imu.accel_bias.sigma);
  same("imu.accel_bias.tau", c.imu.accel_bias.tau, t.imu.accel_bias.tau);
  const nav::LayoutBlocks blocks = nav::layoutBlocks(layout);
  if (blocks.gyro_scale.dof) {
    same("imu.gyro_scale.sigma", c.imu.gyro_scale.sigma, t.imu.gyro_scale.sigma);
    same("imu.gyro_scale.tau", c.imu.gyro_scale.tau, t.imu.gyro_scale.tau);
    same("imu.accel_scale.sigma", c.imu.accel_scale.sigma, t.imu.accel_scale.sigma);
    same("imu.accel_scale.tau", c.imu.accel_scale.tau, t.imu.accel_scale.tau);
  }
  if (blocks.gyro_g_sensitivity.dof) {
    same("imu.gyro_g_sensitivity_sigma", c.imu.gyro_g_sensitivity_sigma, t.imu.gyro_g_sensitivity_sigma);
    same("imu.gyro_g_sensitivity_tau", c.imu.gyro_g_sensitivity_tau, t.imu.gyro_g_sensitivity_tau);
  }
  if (blocks.gps_error.dof) {
    same("gps_pos_error.sigma", c.gps_pos_error.sigma, t.gps_pos_error.sigma);
    same("gps_pos_error.tau", c.gps_pos_error.tau, t.gps_pos_error.tau);
  }
  same("q_scale_velocity", c.q_scale_velocity, t.q_scale_velocity);
  same("q_scale_attitude", c.q_scale_attitude, t.q_scale_attitude);
  same("q_scale_gyro", c.q_scale_gyro, t.q_scale_gyro);
  same("q_scale_accel", c.q_scale_accel, t.q_scale_accel);
  same("r_scale_position", c.r_scale_position, t.r_scale_position);
  same("r_scale_velocity", c.r_scale_velocity, t.r_scale_velocity);
  same("gate_chi2_pos_vel", c.gate_chi2_pos_vel, t.gate_chi2_pos_vel);
  same("gate_chi2_pos", c.gate_chi2_pos, t.gate_chi2_pos);
  same("gps_reset_after", c.gps_reset_after, t.gps_reset_after);
  same("gps_min_pos_sigma", c.gps_min_pos_sigma, t.gps_min_pos_sigma);
  same("gps_min_vel_sigma", c.gps_min_vel_sigma, t.gps_min_vel_sigma);
  same("lever_arm_b", c.lever_arm_b, t.lever_arm_b);
  same("p0.pos_enu", c.p0.pos_enu, t.p0.pos_enu);
  same("p0.vel_enu", c.p0.vel_enu, t.p0.vel_enu);
  close("p0.att_enu", c.p0.att_enu, t.p0.att_enu);
  same("p0.gyro_drift", c.p0.gyro_drift, t.p0.gyro_drift);
  same("p0.accel_bias", c.p0.accel_bias, t.p0.accel_bias);
  same("covariance_decimation", c.covariance_decimation, t.covariance_decimation);
  same("covariance_ceilings.pos_sigma_m", c.covariance_ceilings.pos_sigma_m, t.covariance_ceilings.pos_sigma_m);
  same("covariance_ceilings.vel_sigma_mps", c.covariance_ceilings.vel_sigma_mps, t.covariance_ceilings.vel_sigma_mps);
  same("covariance_ceilings.att_sigma_rad", c.covariance_ceilings.att_sigma_rad, t.covariance_ceilings.att_sigma_rad);
  same("covariance_ceilings.sensor_sigma_factor", c.covariance_ceilings.sensor_sigma_factor,
       t.covariance_ceilings.sensor_sigma_factor);
  same("covariance_full_check_interval", c.covariance_full_check_interval, t.covariance_full_check_interval);
  same("nhc.on", c.nhc.on, t.nhc.on);
  if (t.nhc.on) {
    same("nhc.every_samples", c.nhc.every_samples, t.nhc.every_samples);
    same("nhc.sigma_lateral", c.nhc.sigma_lateral, t.nhc.sigma_lateral);
    same("nhc.sigma_vertical", c.nhc.sigma_vertical, t.nhc.sigma_vertical);
    same("nhc.tau_lateral", c.nhc.tau_lateral, t.nhc.tau_lateral);
    same("nhc.tau_vertical", c.nhc.tau_vertical, t.nhc.tau_vertical);
    same("nhc.slip_per_lateral_accel", c.nhc.slip_per_lateral_accel, t.nhc.slip_per_lateral_accel);
    same("nhc.lever_arm_b", c.nhc.lever_arm_b, t.nhc.lever_arm_b);
    same("nhc.gate_chi2", c.nhc.gate_chi2, t.nhc.gate_chi2);
    same("nhc.fade_speed", c.nhc.fade_speed, t.nhc.fade_speed);
    same("nhc.residual_sigma", c.nhc.residual_sigma, t.nhc.residual_sigma);
    if (blocks.slip.dof) {
      same("nhc.state_tau_lateral", c.nhc.state_tau_lateral, t.nhc.state_tau_lateral);
      same("nhc.state_tau_vertical", c.nhc.state_tau_vertical, t.nhc.state_tau_vertical);
      same("nhc.pair_tau_lateral", c.nhc.pair_tau_lateral, t.nhc.pair_tau_lateral);
      same("nhc.pair_tau_vertical", c.nhc.pair_tau_vertical, t.nhc.pair_tau_vertical);
    }
    if (!((c.nhc.R_vb - t.nhc.R_vb).cwiseAbs().maxCoeff() <= 4.0 * std::numeric_limits<double>::epsilon())) d.push_back("nhc.R_vb");
  }
  same("odometer.on", c.odometer.on, t.odometer.on);
  if (t.odometer.on) {
    same("odometer.sigma_speed", c.odometer.sigma_speed, t.odometer.sigma_speed);
    same("odometer.nominal_interval", c.odometer.nominal_interval, t.odometer.nominal_interval);
    same("odometer.quantum", c.odometer.quantum, t.odometer.quantum);
    same("odometer.scale_sigma", c.odometer.scale_sigma, t.odometer.scale_sigma);
    same("odometer.scale_tau", c.odometer.scale_tau, t.odometer.scale_tau);
    same("odometer.slip_fade_speed", c.odometer.slip_fade_speed, t.odometer.slip_fade_speed);
    same("odometer.max_interval", c.odometer.max_interval, t.odometer.max_interval);
    same("odometer.window", c.odometer.window, t.odometer.window);
    same("odometer.gate_chi2", c.odometer.gate_chi2, t.odometer.gate_chi2);
  }
  if (t.nhc.on || t.zupt.on || t.odometer.on) {
    same("idle.sigma", c.idle.sigma, t.idle.sigma);
    same("idle.tau", c.idle.tau, t.idle.tau);
    same("idle.fade_speed", c.idle.fade_speed, t.idle.fade_speed);
  }
  same("zupt.on", c.zupt.on, t.zupt.on);
  if (t.zupt.on) {
    same("zupt.window_samples", c.zupt.window_samples, t.zupt.window_samples);
    same("zupt.threshold", c.zupt.threshold, t.zupt.threshold);
    same("zupt.false_alarm", c.zupt.false_alarm, t.zupt.false_alarm);
    same("zupt.max_speed", c.zupt.max_speed, t.zupt.max_speed);
    same("zupt.sigma_velocity", c.zupt.sigma_velocity, t.zupt.sigma_velocity);
  }
  const nav::AlignmentSettings a = replay::alignmentSettingsOf(loaded), &b = trial_align;
  same("alignment.level_s", a.level_s, b.level_s);
  close("alignment.roll", a.roll, b.roll);
  close("alignment.pitch", a.pitch, b.pitch);
  close("alignment.tilt_sigma", a.tilt_sigma, b.tilt_sigma);
  same("alignment.azimuth_given", a.azimuth_given, b.azimuth_given);
  close("alignment.azimuth_sigma", a.azimuth_sigma, b.azimuth_sigma);
  same("alignment.alignment_speed", a.alignment_speed, b.alignment_speed);
  same("alignment.gyro_bias_from_static", a.gyro_bias_from_static, b.gyro_bias_from_static);
  same("alignment.has_start_velocity", a.has_start_velocity, b.has_start_velocity);
  same("alignment.start_velocity_l", a.start_velocity_l, b.start_velocity_l);
  same("alignment.start_velocity_sigma", a.start_velocity_sigma, b.start_velocity_sigma);
  same("alignment.p0_pos_enu", a.p0_pos_enu, b.p0_pos_enu);
  same("alignment.p0_vel_enu", a.p0_vel_enu, b.p0_vel_enu);
  close("alignment.p0_att_enu", a.p0_att_enu, b.p0_att_enu);
  if (b.azimuth_given) close("alignment.azimuth_deg (the given azimuth)", loaded.azimuth, given_azimuth);
  return d;
}

struct ReplayYamlInputs {
  const sim::Scenario* sc;
  std::string estimator;
  const mc::TrialRun* run;
  const nav::FilterConfig* cfg;
  double latency_s;
  std::vector<sim::OutageWindow> outages;  // [s] from the replay's first IMU record
  double gnss_gap_factor;
  std::optional<double> max_rate_dps, max_accel_g;  // IMU log limits, when the scenario's sensor has no full scale
  int gps_week;
};

// A replay config over the exported files; `rtklib`: over gnss.pos instead of gnss.txt.
std::string replayYaml(const ReplayYamlInputs& in, bool rtklib, const std::string& name, std::uint32_t trial) {
  const sim::Scenario& sc = *in.sc;
  const nav::FilterConfig& c = *in.cfg;
  const sim::FilterSettings& f = sc.filter;
  std::ostringstream y;
  y << "# insmc replay config written by `insmc export`: trial " << trial << " of scenario " << sc.name << " (seed "
    << sc.seed << "), " << in.estimator << ", GNSS from " << (rtklib ? kPosFile : kGnssFile) << ".\n"
    << "# Every filter value is the one the trial's filter used (sim::filterConfigOf at the trial's drive),\n"
    << "# written out so that the noise rule, which in a replay would use the log's measured motion\n"
    << "# instead of the truth's, plays no part. The export checked this file by loading it back.\n"
    << "#   insmc replay --config " << (rtklib ? kReplayRtklibFile : kReplayFile) << "\n"
    << "name: " << quoted(name) << "\n"
    << "description: " << quoted("insmc export of " + sc.name + " trial " + std::to_string(trial) + ", " + in.estimator +
                                 (rtklib ? ", RTKLIB .pos GNSS" : ", i2Nav GNSS"))
    << "\n\n";
  y << "imu_log:\n  file: " << kImuFile << "\n  format: i2nav\n";
  if (in.max_rate_dps)
    y << "  # The scenario's sensor has no full scale and the drive exceeds the reader's default limits.\n"
      << "  max_rate_dps: " << num(*in.max_rate_dps) << "\n  max_accel_g: " << num(*in.max_accel_g) << "\n";
  y << "\ngnss_log:\n";
  if (rtklib) {
    y << "  file: " << kPosFile << "\n  format: rtklib_pos\n"
      << "  # GPST calendar time in seconds since 1970, to seconds of week " << in.gps_week << " (the IMU log's clock).\n"
      << "  time_offset_s: " << num(-static_cast<double>(kGpsEpochUnixS + kWeekS * in.gps_week)) << "\n";
  } else {
    y << "  file: " << kGnssFile << "\n  format: i2nav\n";
  }
  y << "  # Each fix is stamped at the IMU epoch the trial's filter took it at; its time of validity is\n"
    << "  # this much earlier (gps.latency_s on the IMU grid): the alignment carries the start fix over it.\n"
    << "  latency_s: " << num(in.latency_s) << "\n"
    << "  # The gaps in the fixes are the scenario's outages (output.outages); a longer one is still reported.\n"
    << "  gap_factor: " << num(in.gnss_gap_factor) << "\n"
    << "  noise:\n"
    << "    # The fixes' own sigmas are the receiver's reported ones, as the trial's filter took them.\n";
  if (rtklib) y << "    quality_scale: {" << kRtklibQ << ": 1}\n";
  y << "    min_pos_sigma_m: 0\n    min_vel_sigma_mps: 0\n\n";
  y << "reference_log:\n  # The IMU's true state at every IMU epoch.\n  file: " << kNavFile << "\n  format: i2nav_nav\n\n";
  if (sim::estimatorLayout(in.estimator) == nav::state::kOdo) {
    const sim::OdometerSensor& o = sc.odometer;
    y << "odometer_log:\n  # The trial's wheel-odometer readings: GPS second of week, the counter's cumulative distance [m].\n"
      << "  file: " << kOdometerFile << "\n  delimiter: \",\"\n  columns: {time: 0, distance: 1}\n"
      << "  # The sensor as the scenario's odometer: block describes it (the filter's noise rule).\n"
      << "  rate_hz: " << num(o.rate_hz) << "\n  wheel_radius_m: " << num(o.wheel_radius) << "\n"
      << "  pulses_per_rev: " << o.pulses_per_rev << "\n  scale_factor_sigma_pct: " << num(o.scale_sigma, 0.01) << "\n"
      << "  speed_noise_mps: " << num(o.speed_noise) << "\n\n";
  }

  y << "imu:\n  profile: " << sc.imu.profile << "\n  rate_hz: " << num(sc.imu.rate_hz) << "\n"
    << "  # The log's forward-right-down axes into the body's right-forward-up.\n"
    << "  mounting_rpy_deg: [180, 0, -90]\n";
  const sim::ImuErrors& e = sc.imu.errors;
  // The full scale bounds the log reader (saturation reported, beyond it dropped); the sensor's other
  // errors are in the increments and reach the filter only through the noise values below.
  y << "  gyro_full_scale_dps: " << num(e.gyro_full_scale, kDeg) << "\n"
    << "  accel_full_scale_g: " << num(e.accel_full_scale, sim::kStandardGravity) << "\n\n";
  y << "# GNSS antenna from the IMU, body right-forward-up [m].\nlever_arm_m: " << vec(c.lever_arm_b) << "\n\n";

  const nav::AlignmentSettings& a = in.run->alignment;
  y << "alignment:\n  level_s: " << num(a.level_s) << "\n"
    << "  # The Monte Carlo starts the gyro-drift estimate at zero.\n  gyro_bias_from_static: false\n";
  if (!(a.level_s > 0.0))
    y << "  roll_deg: " << num(a.roll, kDeg) << "\n  pitch_deg: " << num(a.pitch, kDeg)
      << "\n  tilt_sigma_deg: " << num(a.tilt_sigma, kDeg) << "\n";
  if (a.azimuth_given)
    y << "  # The trial's given azimuth at its start: the truth's plus its drawn error.\n  azimuth_deg: "
      << num(in.run->given_azimuth, kDeg) << "\n";
  y << "\nfilter:\n  estimators: [" << in.estimator << "]\n"
    << "  gyro_arw_rad_rts: " << vec(c.imu.gyro_arw) << "\n"
    << "  accel_vrw_mps2_rthz: " << vec(c.imu.accel_vrw) << "\n"
    << "  gyro_gm_sigma_rad_s: " << vec(c.imu.gyro_drift.sigma) << "\n"
    << "  gyro_gm_tau_s: " << vec(c.imu.gyro_drift.tau) << "\n"
    << "  accel_gm_sigma_mps2: " << vec(c.imu.accel_bias.sigma) << "\n"
    << "  accel_gm_tau_s: " << vec(c.imu.accel_bias.tau) << "\n"
    << "  q_scale_attitude: " << num(c.q_scale_attitude) << "\n"
    << "  q_scale_velocity: " << num(c.q_scale_velocity) << "\n"
    << "  q_scale_gyro: " << num(c.q_scale_gyro) << "\n"
    << "  q_scale_accel: " << num(c.q_scale_accel) << "\n"
    << "  r_scale_position: " << num(c.r_scale_position) << "\n"
    << "  r_scale_velocity: " << num(c.r_scale_velocity) << "\n"
    << "  # chi-square gates " << num(c.gate_chi2_pos_vel) << " (6 dof) and " << num(c.gate_chi2_pos) << " (3 dof)\n"
    << "  gate_probability: " << num(f.gate_probability) << "\n"
    << "  gps_reset_after_s: " << num(c.gps_reset_after) << "\n"
    << "  gps_min_pos_sigma_m: " << num(c.gps_min_pos_sigma) << "\n"
    << "  gps_min_vel_sigma_mps: " << num(c.gps_min_vel_sigma) << "\n";
  if (f.gps_latency) y << "  gps_latency_s: " << num(*f.gps_latency) << "\n";
  int layout = nav::state::kFull;
  for (const mc::EstimatorSpec& spec : mc::estimatorsOf(sc))
    if (spec.name == in.estimator) layout = spec.states();
  const nav::LayoutBlocks blocks = nav::layoutBlocks(layout);
  if (blocks.gps_error.dof)
    y << "  # The receiver's coloured error the filter carries as states (the scenario's gps: model).\n"
      << "  gps_error_sigma_h_m: " << num(c.gps_pos_error.sigma.x()) << "\n"
      << "  gps_error_sigma_v_m: " << num(c.gps_pos_error.sigma.z()) << "\n"
      << "  gps_error_tau_s: " << num(c.gps_pos_error.tau.x()) << "\n";
  if (blocks.gyro_scale.dof)
    y << "  # The scale-factor states' sigmas, body axes.\n"
      << "  gyro_scale_sigma_ppm: " << vec(c.imu.gyro_scale.sigma, 1e-6) << "\n"
      << "  accel_scale_sigma_ppm: " << vec(c.imu.accel_scale.sigma, 1e-6) << "\n";
  if ((c.nhc.on || c.zupt.on || c.odometer.on) && c.idle.sigma > 0.0)
    y << "  # The stopped car's rocking the aids allow for (the scenario's vehicle: idle_*).\n"
      << "  idle_mps: " << num(c.idle.sigma) << "\n"
      << "  idle_tau_s: " << num(c.idle.tau) << "\n";
  if (c.nhc.on) {
    // The constraint's noise the trial derived from the scenario's vehicle: block, given as keys
    // (a log has no vehicle block), and the vehicle frame.
    const sim::NhcSettings& n = f.nhc;
    y << "  # The non-holonomic constraint as the trial ran it (sim::filterConfigOf from its vehicle: block).\n"
      << "  nhc:\n    rate_hz: " << num(n.rate_hz) << "\n"
      << "    sigma_lateral_mps: " << num(c.nhc.sigma_lateral) << "\n"
      << "    sigma_vertical_mps: " << num(c.nhc.sigma_vertical) << "\n"
      << "    tau_lateral_s: " << num(c.nhc.tau_lateral) << "\n"
      << "    tau_vertical_s: " << num(c.nhc.tau_vertical) << "\n"
      << "    slip_deg_per_g: " << num(c.nhc.slip_per_lateral_accel, kDeg / sim::kStandardGravity) << "\n"
      << "    lever_arm_m: " << vec(c.nhc.lever_arm_b) << "\n";
    if (n.mounting_rpy) y << "    mounting_rpy_deg: " << vec(*n.mounting_rpy, kDeg) << "\n";
  }
  if (c.zupt.on) {
    const sim::ZuptSettings& z = f.zupt;
    y << "  # The stop detector and its updates as the trial ran them.\n"
      << "  zupt:\n    window_s: " << num(z.window) << "\n"
      << "    false_alarm: " << num(c.zupt.false_alarm) << "\n"
      << "    threshold: " << num(c.zupt.threshold) << "\n"
      << "    max_speed_mps: " << num(c.zupt.max_speed) << "\n"
      << "    sigma_velocity_mps: " << num(c.zupt.sigma_velocity) << "\n";
  }
  if (blocks.gyro_g_sensitivity.dof)
    y << "  # The g-sensitivity states' sigma, each element.\n"
      << "  gyro_g_sensitivity_sigma_dph_per_g: " << num(c.imu.gyro_g_sensitivity_sigma(0, 0), kDegPerHourPerG) << "\n";
  y
    << "  alignment_speed_mps: " << num(a.alignment_speed) << "\n"
    << "  azimuth: " << (a.azimuth_given ? "given" : "gps") << "\n";
  if (a.azimuth_given) y << "  azimuth_sigma_deg: " << num(a.azimuth_sigma, kDeg) << "\n";
  y << "  p0_gyro_bias_rad_s: " << vec(c.p0.gyro_drift) << "\n"
    << "  p0_accel_bias_mps2: " << vec(c.p0.accel_bias) << "\n";
  // The position, velocity and attitude sigmas come from the alignment unless the scenario set them
  // (setting them replaces the alignment's own: so only then).
  if (f.p0_pos) y << "  p0_pos_m: " << vec(*f.p0_pos) << "\n";
  if (f.p0_vel) y << "  p0_vel_mps: " << vec(*f.p0_vel) << "\n";
  if (f.p0_att) y << "  p0_att_deg: " << vec(*f.p0_att, kDeg) << "\n";
  y << "  covariance_decimation: " << c.covariance_decimation << "\n\n";

  y << "output:\n  interval_s: 0\n";
  if (!in.outages.empty()) {
    y << "  # The scenario's gps.outages, in seconds from the first IMU increment (" << kImuFile
      << " line 2), shifted by latency_s\n  # and half an IMU interval earlier: the spans without fixes.\n  outages:\n";
    for (const sim::OutageWindow& w : in.outages)
      y << "    - {start_s: " << num(w.start) << ", duration_s: " << num(w.duration) << "}\n";
  }
  return y.str();
}

std::string readmeText(const sim::Scenario& sc, const ExportConfig& cfg, const std::string& estimator,
                       const mc::TrialRun& run, double latency_s, std::size_t imu_lines, std::size_t fixes,
                       int time_decimals) {
  std::ostringstream r;
  r << "insmc export of trial " << cfg.trial << " of scenario " << sc.name << " (" << sc.source_path << "), seed "
    << sc.seed << ".\n"
    << "The data are the trial's own, tapped from the Monte Carlo's trial code: `insmc trial " << sc.source_path
    << " --trial " << cfg.trial << " --seed " << sc.seed
    << (cfg.decimation > 0 ? " --decimation " + std::to_string(cfg.decimation) : "") << "`\n"
    << "simulates the same, and `insmc replay --config " << kReplayFile << "` reproduces its " << estimator
    << " estimate.\n\n"
    << "Time   GPS time. The scenario's t = 0 is GPS week " << cfg.gps_week << ", second of week " << fmt(cfg.start_sow)
    << "; the files count\n"
    << "       seconds of week: sow = " << fmt(cfg.start_sow) << " + t. The filter started at t = " << fmt(run.start_t)
    << " s.\n"
    << "Frames i2Nav's: body forward-right-down (the harness's body is right-forward-up, frd = (y, x, -z)),\n"
    << "       navigation frame north-east-down; positions geodetic WGS-84, heights ellipsoidal.\n"
    << "Units  rad and m/s (increments), degrees, metres, m/s.\n\n"
    << kImuFile << "\n"
    << "  i2Nav / KF-GINS IMU, " << imu_lines << " lines at " << fmt(sc.imu.rate_hz) << " Hz: sow, dtheta_x dtheta_y dtheta_z [rad],\n"
    << "  dvel_x dvel_y dvel_z [m/s], each over the interval since the line before (the first line, at\n"
    << "  t = 0, only opens the first interval). Every error of the simulated sensor (noise, biases, scale\n"
    << "  factor, misalignment, g-sensitivity, quantisation, saturation: as the scenario has them) is in\n"
    << "  the increments, so no format field is needed for any. Numbers read back to the same double.\n"
    << kGnssFile << "\n"
    << "  i2Nav 13-column GNSS, " << fixes << " fixes of the antenna: sow, lat lon [deg], h [m], std_N std_E std_D [m],\n"
    << "  vN vE vD [m/s], std_vN std_vE std_vD [m/s], the receiver's reported sigmas. Only the fixes the\n"
    << "  trial's filter received (none in the outages: the receiver outputs none), each stamped at the\n"
    << "  IMU epoch at which the filter took it";
  if (latency_s > 0.0)
    r << ": its arrival, " << fmt(latency_s) << " s after its time of validity (gps.latency_s;\n"
      << "  the replay configs say so in gnss_log.latency_s)";
  r << ".\n"
    << kPosFile << "\n"
    << "  The same fixes as an RTKLIB solution: GPST calendar time (" << time_decimals
    << " decimals), RTKLIB's column widths (lat/lon\n"
    << "  1e-9 deg, h and sigmas 1e-4 m, velocity and its sigmas 1e-5 m/s), Q 5 (single), ns 0 (the\n"
    << "  simulation has no satellites), off-diagonal sigmas 0 (the simulated errors are independent).\n"
    << kNavFile << "\n"
    << "  i2Nav reference, the IMU's true state at every IMU epoch: week sow lat lon [deg] h [m]\n"
    << "  vN vE vD [m/s] roll pitch yaw [deg] (the forward-right-down body in north-east-down).\n"
    << kReplayFile << ", " << kReplayRtklibFile << "\n"
    << "  insmc replay configs: " << estimator << " on " << kImuFile << " with " << kGnssFile << " (" << kPosFile
    << "), the reference " << kNavFile << ";\n"
    << "  every filter value the trial used, its alignment, lever arm, gates and covariance decimation.\n"
    << kMarker << "\n"
    << "  Provenance and the manifest of these files, written last.\n\n"
    << "GNSS outages of the scenario [s from t = 0]:";
  if (sc.gps.outages.empty()) r << " none";
  for (const auto& w : sc.gps.outages) r << " [" << fmt(w.start) << ", " << fmt(w.start + w.duration) << ")";
  r << "\n";
  return r.str();
}

}  // namespace

// The 48-state layout is Monte Carlo only: the replay config has no keys for its misalignment and
// in-run drift models yet, so its replay could not reproduce the trial's filter.
bool replayCanRun(const std::string& e) {
  const int layout = sim::estimatorLayout(e);
  return layout > 0 && layout != nav::state::kComplete;
}

ExportOutput exportTrial(const ExportConfig& cfg) {
  const auto wall0 = std::chrono::steady_clock::now();
  const sim::Scenario sc = loadWithOverrides(cfg.scenario, std::nullopt, cfg.seed);
  const std::vector<mc::EstimatorSpec> all = mc::estimatorsOf(sc);

  // The estimator: one the replay can run, among the scenario's (so that `insmc trial` has it).
  std::string estimator;
  if (cfg.estimator) {
    estimator = *cfg.estimator;
    if (std::none_of(all.begin(), all.end(), [&](const mc::EstimatorSpec& s) { return s.name == estimator; }))
      throw std::runtime_error("--estimator " + estimator + ": not among the scenario's filter.estimators (" +
                               sc.source_path + ")");
    if (!replayCanRun(estimator))
      throw std::runtime_error("--estimator " + estimator +
                               ": insmc replay cannot run it (it runs one GNSS-aided filter: ekf15_full, ekf15_paper, "
                               "ekf9_full, ekf9_paper, ekf18_gps, ekf21_sf, ekf24, ekf27_gs, ekf33, ekf16_odo, ekf17_nhc, ekf19_nhc or an iekf "
                               "of one of those layouts, with the *_nhc and *_zupt aids; ekf48 is Monte Carlo only)");
  } else {
    for (const auto& s : all)
      if (replayCanRun(s.name)) {
        estimator = s.name;
        break;
      }
    if (estimator.empty())
      throw std::runtime_error(sc.source_path + ": none of the scenario's estimators can be replayed (insmc replay runs "
                               "one GNSS-aided filter: ekf15_full, ekf15_paper, ekf9_full, ekf9_paper, ekf18_gps, ekf21_sf, "
                               "ekf24, ekf27_gs, ekf33 or an iekf of one of those layouts)");
  }
  const mc::EstimatorSpec spec = *std::find_if(all.begin(), all.end(), [&](const auto& s) { return s.name == estimator; });

  // The trial's own truth: the shared drive plus its random slip and roughness, if any
  // (sim/vehicle_motion.hpp), which runTrial adds to the shared one in the same way.
  const sim::Trajectory shared_truth = sim::generateTruth(sc);
  const sim::Trajectory truth = sim::hasRandomVehicleMotion(sc.vehicle)
                                    ? sim::vehicleTruthOfTrial(shared_truth, sc.vehicle, sc.seed, cfg.trial)
                                    : shared_truth;
  if (truth.size() < 2) throw std::runtime_error(sc.source_path + ": the drive has no IMU epoch");
  if (cfg.gps_week < 0) throw std::runtime_error("--gps-week must be >= 0");
  // i2Nav files count seconds of week: a drive across the week's end would run backwards.
  if (!(cfg.start_sow >= 0.0) || cfg.start_sow + truth.duration() >= static_cast<double>(kWeekS))
    throw std::runtime_error("--start-sow " + fmt(cfg.start_sow) + ": the drive (" + fmt(truth.duration()) +
                             " s) must lie within one GPS week (0 <= start-sow, start-sow + duration < 604800)");
  const auto sow = [&](double t) { return cfg.start_sow + t; };

  ResultDir rd(cfg.out_dir, kMarker);
  rd.clean();

  // The IMU as the trial's filters take it, streamed; the fixes collected (one a second).
  AtomicFile imu_file(cfg.out_dir / kImuFile);
  std::ostream& imu_out = imu_file.stream();
  std::size_t imu_lines = 0;
  const auto imuLine = [&](double t, const Eigen::Vector3d& dtheta_frd, const Eigen::Vector3d& dvel_frd) {
    imu_out << fmt(sow(t)) << ' ' << fmt(dtheta_frd.x()) << ' ' << fmt(dtheta_frd.y()) << ' ' << fmt(dtheta_frd.z()) << ' '
            << fmt(dvel_frd.x()) << ' ' << fmt(dvel_frd.y()) << ' ' << fmt(dvel_frd.z()) << '\n';
    ++imu_lines;
  };
  imuLine(truth[0].state.t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  double peak_rate = 0.0, peak_force = 0.0;  // [rad/s, m/s^2] largest sample on any axis
  std::vector<ExportedFix> fixes;
  mc::TrialOptions opt;
  opt.covariance_decimation = cfg.decimation;
  opt.on_imu = [&](double t, const nav::ImuIncrement& inc) {
    imuLine(t, frd(inc.dtheta_b), frd(inc.dvel_b));
    peak_rate = std::max(peak_rate, inc.dtheta_b.cwiseAbs().maxCoeff() / inc.dt);
    peak_force = std::max(peak_force, inc.dvel_b.cwiseAbs().maxCoeff() / inc.dt);
  };
  opt.on_fix = [&](const sim::GpsMeasurement& gm, double t_applied) { fixes.push_back({gm.fix, t_applied}); };
  std::vector<nav::OdometerMeasurement> odometer;
  opt.on_odometer = [&](const nav::OdometerMeasurement& m) { odometer.push_back(m); };
  const mc::TrialRun run = mc::runTrial(sc, shared_truth, {spec}, cfg.trial, opt, [](const mc::TrialEpoch&) {});
  if (!run.started)
    throw std::runtime_error(sc.source_path + ": trial " + std::to_string(cfg.trial) +
                             ": the filters never started: " + run.not_started_reason + "; nothing exported");
  imu_file.commit();
  nav::FilterConfig filter_cfg =
      spec.kind == mc::EstimatorKind::kEkf15Paper || spec.kind == mc::EstimatorKind::kEkf9Paper ? run.config_paper
      : spec.kind == mc::EstimatorKind::kEkf21Scale || spec.kind == mc::EstimatorKind::kEkf24   ? run.config_scale
      : spec.kind == mc::EstimatorKind::kEkf27GSens                                             ? run.config_gsens
      : spec.kind == mc::EstimatorKind::kEkf33                                                  ? run.config_every
                                                                                                  : run.config_full;
  sim::applyEstimatorOptions(spec.name, filter_cfg);

  // The start fix's age when the trial took it, which its alignment carries it over (gps.latency_s,
  // up to the IMU grid). Rounding-level values are the exact ones they round.
  double latency_s = run.start_t - run.start_fix_t;
  if (std::abs(latency_s - sc.gps.latency) < 1e-9) latency_s = sc.gps.latency;
  if (std::abs(latency_s) < 1e-9) latency_s = 0.0;

  // The replay's outage windows: the spans without fixes, in its time (from the first increment).
  const double dt = truth.dt(), t_first = truth[1].state.t;
  std::vector<sim::OutageWindow> windows;
  double longest = 0.0;
  for (const sim::OutageWindow& w : sc.gps.outages) {
    const double start = std::max(0.0, w.start + latency_s - 0.5 * dt - t_first);
    windows.push_back({start, w.start + w.duration + latency_s - 0.5 * dt - t_first - start});
    longest = std::max(longest, w.duration);
  }
  for (const ExportedFix& x : fixes)
    for (const sim::OutageWindow& w : windows) {
      const double rel = x.t_applied - t_first;
      if (rel >= w.start - 1e-6 && rel < w.start + w.duration + 1e-6)
        throw std::runtime_error(sc.source_path + ": the fix valid at t = " + fmt(x.fix.t) + " s, taken at " +
                                 fmt(x.t_applied) + " s, falls in the replay's outage window from " +
                                 fmt(w.start + t_first) + " s: the fixes' delay varies (GPS epochs off the IMU grid); "
                                 "nothing exported");
    }

  // gnss.txt and gnss.pos.
  std::vector<double> stamps;
  for (const ExportedFix& x : fixes) stamps.push_back(sow(x.t_applied));
  const int decimals = rtklibTimeDecimals(stamps);
  {
    AtomicFile g(cfg.out_dir / kGnssFile);
    std::ostream& o = g.stream();
    for (const ExportedFix& x : fixes) {
      const nav::GpsFix& f = x.fix;
      o << fmt(sow(x.t_applied)) << ' ' << data(f.lat, kDeg) << ' ' << data(f.lon, kDeg) << ' ' << fmt(f.h) << ' '
        << fmt(f.pos_std_enu.y()) << ' ' << fmt(f.pos_std_enu.x()) << ' ' << fmt(f.pos_std_enu.z()) << ' ' << fmt(f.v_l.y())
        << ' ' << fmt(f.v_l.x()) << ' ' << fmt(-f.v_l.z()) << ' ' << fmt(f.vel_std_enu.y()) << ' ' << fmt(f.vel_std_enu.x())
        << ' ' << fmt(f.vel_std_enu.z()) << '\n';
    }
    g.commit();
  }
  {
    AtomicFile p(cfg.out_dir / kPosFile);
    std::ostream& o = p.stream();
    o << "% program   : insmc export (simulated receiver: scenario " << sc.name << ", trial " << cfg.trial << ", seed "
      << sc.seed << ")\n"
      << "% pos mode  : single (Q " << kRtklibQ << "); ns 0: the simulation has no satellites\n"
      << "% time      : GPST, week " << cfg.gps_week << " starting at " << gpstCalendar(cfg.gps_week, 0.0, 0)
      << "; each fix stamped at the IMU epoch the trial's filter took it at\n"
      << "% height    : ellipsoidal; position of the antenna\n"
      << "%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  "
         "sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    vu(m/s)      sdvn     sdve     sdvu    sdvne    "
         "sdveu    sdvun\n";
    constexpr double kRadToDeg = 180.0 / std::numbers::pi;
    char line[512];
    for (const ExportedFix& x : fixes) {
      const nav::GpsFix& f = x.fix;
      // RTKLIB's outpos(): lat/lon %14.9f, h %10.4f, Q and ns %3d, sigmas %8.4f, age %6.2f, ratio
      // %6.1f, velocity %10.5f, its sigmas %9.5f %8.5f ...
      std::snprintf(line, sizeof line,
                    "%s %14.9f %14.9f %10.4f %3d %3d %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %6.2f %6.1f %10.5f %10.5f %10.5f "
                    "%9.5f %8.5f %8.5f %8.5f %8.5f %8.5f\n",
                    gpstCalendar(cfg.gps_week, sow(x.t_applied), decimals).c_str(), f.lat * kRadToDeg, f.lon * kRadToDeg,
                    f.h, kRtklibQ, 0, f.pos_std_enu.y(), f.pos_std_enu.x(), f.pos_std_enu.z(), 0.0, 0.0, 0.0, 0.0, 0.0,
                    f.v_l.y(), f.v_l.x(), f.v_l.z(), f.vel_std_enu.y(), f.vel_std_enu.x(), f.vel_std_enu.z(), 0.0, 0.0, 0.0);
      o << line;
    }
    p.commit();
  }

  // odometer.csv: the readings as a cumulative count (a lost reading's distance is in the next).
  if (sim::estimatorLayout(estimator) == nav::state::kOdo && !odometer.empty()) {
    AtomicFile od(cfg.out_dir / kOdometerFile);
    std::ostream& o = od.stream();
    o << "# sow_s,cumulative_distance_m (insmc export: scenario " << sc.name << ", trial " << cfg.trial << ")\n";
    double cumulative = 0.0;
    o << fmt(sow(odometer.front().t0)) << ',' << fmt(cumulative) << '\n';
    for (const nav::OdometerMeasurement& m : odometer) {
      cumulative += m.distance;
      o << fmt(sow(m.t1)) << ',' << fmt(cumulative) << '\n';
    }
    od.commit();
  }

  // truth.nav: the IMU's true state at every epoch.
  {
    AtomicFile n(cfg.out_dir / kNavFile);
    std::ostream& o = n.stream();
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const nav::NavState& s = truth[k].state;
      const nav::EulerAngles e = nav::eulerFromRotationLb(s.q_lb.toRotationMatrix());
      o << cfg.gps_week << ' ' << fmt(sow(s.t)) << ' ' << data(s.lat, kDeg) << ' ' << data(s.lon, kDeg) << ' ' << fmt(s.h)
        << ' ' << fmt(s.v_l.y()) << ' ' << fmt(s.v_l.x()) << ' ' << fmt(-s.v_l.z()) << ' ' << data(e.roll, kDeg) << ' '
        << data(e.pitch, kDeg) << ' ' << data(e.azimuth, kDeg) << '\n';
    }
    n.commit();
  }

  // The replay configs, each loaded back and compared with the trial's configuration.
  ReplayYamlInputs in{&sc, estimator, &run, &filter_cfg, latency_s, windows, 0.0, std::nullopt, std::nullopt, cfg.gps_week};
  in.gnss_gap_factor = std::max(3.0, std::ceil(longest * sc.gps.rate_hz) + 2.0);
  const sim::ImuErrors& e = sc.imu.errors;
  // Without the sensor's full scale the replay's reader bounds samples at 2000 deg/s and 16 g.
  if (!(e.gyro_full_scale > 0.0 && e.accel_full_scale > 0.0) &&
      (peak_rate >= 0.98 * 2000.0 * kDeg || peak_force >= 0.98 * 16.0 * sim::kStandardGravity)) {
    in.max_rate_dps = std::max(2000.0, 2.0 * peak_rate / kDeg);
    in.max_accel_g = std::max(16.0, 2.0 * peak_force / sim::kStandardGravity);
  }
  const std::string base = sc.name + "_trial" + std::to_string(cfg.trial);
  for (const bool rtklib : {false, true}) {
    const std::string file = rtklib ? kReplayRtklibFile : kReplayFile;
    const std::string text = replayYaml(in, rtklib, rtklib ? base + "_rtklib" : base, cfg.trial);
    AtomicFile f(cfg.out_dir / file);
    f.stream() << text;
    f.commit();
    const replay::ReplayConfig loaded = replay::loadReplayConfig((cfg.out_dir / file).string());
    const std::vector<std::string> diff = configDifferences(loaded, filter_cfg, run.alignment, run.given_azimuth);
    if (!diff.empty()) {
      std::string list;
      for (const auto& d : diff) list += (list.empty() ? "" : ", ") + d;
      throw std::logic_error((cfg.out_dir / file).string() + ": the replay would not run the trial's filter: " + list +
                             " differ (an export bug)");
    }
  }

  writeFileAtomic(cfg.out_dir / kReadmeFile, readmeText(sc, cfg, estimator, run, latency_s, imu_lines, fixes.size(), decimals));

  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  nlohmann::json j;
  j["scenario"] = {{"name", sc.name}, {"path", sc.source_path}, {"fnv1a64", fileFnv1a64Hex(cfg.scenario)}};
  j["trial"] = cfg.trial;
  j["seed"] = sc.seed;
  j["estimator"] = estimator;
  j["covariance_decimation"] = filter_cfg.covariance_decimation;
  j["git_commit"] = gitCommit(sourceDir());
  j["time"] = {{"base", "GPS time; files count seconds of week; sow = start_sow + scenario t"},
               {"gps_week", cfg.gps_week},
               {"start_sow", cfg.start_sow},
               {"filter_start_s", run.start_t},
               {"latency_s", latency_s},
               {"rtklib_time_decimals", decimals}};
  j["counts"] = {{"imu_lines", imu_lines}, {"gnss_fixes", fixes.size()}, {"reference_epochs", truth.size()}};
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& w : sc.gps.outages) outs.push_back({{"start_s", w.start}, {"duration_s", w.duration}});
  j["scenario_outages"] = outs;
  j["run"] = {{"wall_s", wall_s}};
  rd.commitMarker(j);

  ExportOutput out;
  out.out_dir = cfg.out_dir;
  out.manifest = j;
  std::ostringstream s;
  s << sc.name << ": trial " << cfg.trial << " (seed " << sc.seed << "), " << estimator << ": " << imu_lines
    << " IMU lines, " << fixes.size() << " GNSS fixes, filter start at t = " << fmt(run.start_t) << " s; "
    << std::llround(wall_s * 1000.0) << " ms\n";
  for (const auto& f : j["run"]["files"])
    s << "  " << (cfg.out_dir / f["name"].get<std::string>()).string() << "  " << f["bytes"].get<std::int64_t>() << " bytes\n";
  s << "  " << (cfg.out_dir / kMarker).string() << "  (provenance and manifest)\n";
  s << "replay: insmc replay --config " << (cfg.out_dir / kReplayFile).string() << " (or " << kReplayRtklibFile << ")\n";
  out.report = s.str();
  return out;
}

}  // namespace study
