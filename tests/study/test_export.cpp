// Closure of `insmc export` (study/export.hpp): trial K exported as i2Nav / RTKLIB files, replayed by
// `insmc replay` through the exported configs, against `insmc trial`'s CSV of the same K.
//
// Requirement (issue 13): both paths run the same flight code (nav::Ekf, nav::Aligner, configured by
// sim::filterConfigOf / alignmentSettingsOf), so the replay of the i2Nav files is the trial: within
// 1 mm horizontally and vertically at every IMU epoch the trial has (solution.csv at every epoch,
// output.interval_s 0), velocity within 1 mm/s and attitude within 0.001 deg. Scenarios: a GPS
// outage with modelled errors; no outage with a given azimuth, ekf9_paper and covariance decimation
// 5; every MPU-6050 error the i2Nav format has no field for, with latency, lever arm and outliers;
// and an unknown start heading with the yaw bank (its reset rebuilt by the replay) and ekf15_so.
//
// The RTKLIB path differs from the i2Nav one only in the rounding of gnss.pos's fixed decimals
// (quanta q: lat/lon 1e-9 deg, h 1e-4 m, velocity 1e-5 m/s; sigmas 1e-4 m and 1e-5 m/s; the time's
// 3 decimals carry the IMU epochs exactly, its reading as seconds since 1970 is 0.24 us coarse,
// which replay/'s fix-to-epoch rule absorbs). Its tolerance follows from those quanta. A rounding
// error is uniform, variance q^2/12, independent from fix to fix. To first order the filter's
// estimate moves by the same gains S_j it applies to the fixes' noise, and its covariance holds that
// noise's share, sum_j S_j R_j S_j^T <= P (the Joseph form unrolled), so the rounding's share obeys
//   Cov(dx) = sum_j S_j Q_j S_j^T <= rho_z^2 P,   rho_z = max over fix components of (q / sqrt 12) / sigma.
// A sigma rounded by dsigma changes R by 2 dsigma / sigma relatively, and the update by at most that
// fraction of the gain's action: rho_s = max 2 (q_sigma / sqrt 12) / sigma. With rho^2 = rho_z^2 +
// rho_s^2, every state's difference has a standard deviation of at most rho times its sigma; at 5
// of those (the differences sum many roundings, so near Gaussian) the bound per epoch is
//   |d| <= r + 5 rho sigma(t),
// sigma(t) the trial's own (horizontal: the root-sum-square of east and north), r the rounding of
// solution.csv itself (9 decimals of a degree, 4 of a metre, m/s or degree), which bounds the i2Nav
// comparison's resolution too. With the fixtures' sigmas (2.12 m horizontal, 0.1 m/s) rho = 6.5e-5:
// 0.3 mm per metre of position sigma.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "mc/trial.hpp"
#include "nav/earth.hpp"
#include "replay/imu_log.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"
#include "study/export.hpp"
#include "study/replay_run.hpp"
#include "study/result_dir.hpp"
#include "study/run.hpp"
#include "tests/study/test_files.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

fs::path sourceDir() {
  if (const char* s = std::getenv("INSMC_SOURCE_DIR")) return s;
  return fs::current_path();
}
fs::path fixture(const std::string& name) { return sourceDir() / "tests" / "data" / "export" / (name + ".yaml"); }

// A CSV as columns of text by name.
struct Csv {
  std::map<std::string, std::size_t> col;
  std::vector<std::vector<std::string>> rows;
  double num(std::size_t r, const std::string& c) const { return std::stod(rows[r].at(col.at(c))); }
  const std::string& text(std::size_t r, const std::string& c) const { return rows[r].at(col.at(c)); }
};
Csv readCsv(const fs::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in.good()) << p;
  Csv c;
  std::string line;
  const auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream s(l);
    std::string x;
    while (std::getline(s, x, ',')) f.push_back(x);
    return f;
  };
  std::getline(in, line);
  const auto head = split(line);
  for (std::size_t i = 0; i < head.size(); ++i) c.col[head[i]] = i;
  while (std::getline(in, line)) c.rows.push_back(split(line));
  return c;
}

// One epoch's solution in SI and its sigmas (the trial's).
struct Solution {
  double lat = 0, lon = 0, h = 0;  // [rad, rad, m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();    // E, N, U [m/s]
  Eigen::Vector3d att = Eigen::Vector3d::Zero();  // pitch, roll, azimuth [deg]
  double sd_h = 0, sd_u = 0, sd_vel = 0, sd_att = 0;  // [m, m, m/s, deg]
};

// insmc trial's rows of one estimator, by time in units of 0.1 ms.
std::map<long long, Solution> trialRows(const fs::path& file, const std::string& estimator) {
  const Csv c = readCsv(file);
  std::map<long long, Solution> out;
  for (std::size_t r = 0; r < c.rows.size(); ++r) {
    if (c.text(r, "estimator") != estimator) continue;
    Solution s;
    s.lat = c.num(r, "est_lat_deg") * kDeg;
    s.lon = c.num(r, "est_lon_deg") * kDeg;
    s.h = c.num(r, "est_h_m");
    s.v = {c.num(r, "est_vE_mps"), c.num(r, "est_vN_mps"), c.num(r, "est_vU_mps")};
    s.att = {c.num(r, "est_pitch_deg"), c.num(r, "est_roll_deg"), c.num(r, "est_azimuth_deg")};
    s.sd_h = std::hypot(c.num(r, "sigma_pos_e_m"), c.num(r, "sigma_pos_n_m"));
    s.sd_u = c.num(r, "sigma_pos_u_m");
    s.sd_vel = std::hypot(c.num(r, "sigma_vel_e_mps"), c.num(r, "sigma_vel_n_mps"), c.num(r, "sigma_vel_u_mps"));
    s.sd_att = std::max({c.num(r, "sigma_att_e_deg"), c.num(r, "sigma_att_n_deg"), c.num(r, "sigma_att_u_deg")});
    out[std::llround(c.num(r, "t_s") * 1e4)] = s;
  }
  return out;
}

// The replay's solution.csv rows, by scenario time (t_s - start_sow) in units of 0.1 ms.
std::map<long long, Solution> replayRows(const fs::path& file, double start_sow) {
  const Csv c = readCsv(file);
  std::map<long long, Solution> out;
  for (std::size_t r = 0; r < c.rows.size(); ++r) {
    Solution s;
    s.lat = c.num(r, "lat_deg") * kDeg;
    s.lon = c.num(r, "lon_deg") * kDeg;
    s.h = c.num(r, "h_m");
    s.v = {c.num(r, "vE_mps"), c.num(r, "vN_mps"), c.num(r, "vU_mps")};
    s.att = {c.num(r, "pitch_deg"), c.num(r, "roll_deg"), c.num(r, "azimuth_deg")};
    out[std::llround((c.num(r, "t_s") - start_sow) * 1e4)] = s;
  }
  return out;
}

// Replay minus trial at one epoch.
struct Difference {
  double h = 0, v = 0, vel = 0, att = 0;  // [m, m, m/s, deg]
};
Difference difference(const Solution& r, const Solution& t) {
  const nav::earth::Radii rr = nav::earth::radii(t.lat);
  Difference d;
  d.h = std::hypot((r.lat - t.lat) * (rr.M + t.h), (r.lon - t.lon) * (rr.N + t.h) * std::cos(t.lat));
  d.v = std::abs(r.h - t.h);
  d.vel = (r.v - t.v).norm();
  for (int i = 0; i < 3; ++i) d.att = std::max(d.att, std::abs(std::remainder(r.att(i) - t.att(i), 360.0)));
  return d;
}

// solution.csv's own rounding: half a unit of its last decimal [m, m, m/s, deg].
Difference csvRounding(double lat) {
  const nav::earth::Radii rr = nav::earth::radii(lat);
  return {std::hypot(0.5e-9 * kDeg * rr.M, 0.5e-9 * kDeg * rr.N * std::cos(lat)), 0.5e-4, std::sqrt(3.0) * 0.5e-4, 0.5e-4};
}

struct Case {
  std::string scenario;
  std::uint32_t trial;
  std::string estimator;
  int decimation;  // the --decimation override of both export and trial (0: the scenario's)
};
std::ostream& operator<<(std::ostream& o, const Case& c) { return o << c.scenario << "/" << c.estimator; }

// Exports the case and writes insmc trial's CSV of it beside, once per test.
struct Exported {
  fs::path dir, export_dir;
  sim::Scenario scenario;
  std::map<long long, Solution> trial;
};
Exported exportAndTrial(const Case& c, const std::string& tag) {
  Exported e;
  e.dir = testfiles::freshDir("export_" + tag);
  e.export_dir = e.dir / "export";
  study::ExportConfig cfg;
  cfg.scenario = fixture(c.scenario);
  cfg.trial = c.trial;
  cfg.out_dir = e.export_dir;
  cfg.estimator = c.estimator;
  cfg.decimation = c.decimation;
  study::exportTrial(cfg);
  e.scenario = study::loadWithOverrides(cfg.scenario, std::nullopt, std::nullopt);
  study::runSingleTrial(e.scenario, c.trial, c.decimation, e.dir / "trial.csv");
  e.trial = trialRows(e.dir / "trial.csv", c.estimator);
  return e;
}

// The NHC updates the trial's gate rejected (the Monte Carlo trial itself, mc::runTrial).
std::int64_t trialNhcRejections(const sim::Scenario& sc, std::uint32_t trial, const std::string& estimator) {
  const sim::Trajectory truth = sim::generateTruth(sc);
  const std::vector<mc::EstimatorSpec> specs = mc::estimatorsOf(sc);
  const mc::TrialRun run = mc::runTrial(sc, truth, specs, trial, mc::TrialOptions{}, [](const mc::TrialEpoch&) {});
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].name == estimator) return static_cast<std::int64_t>(run.nhc_rejections[i]);
  return -1;
}

// A replay warns of nothing, except the NHC updates its gate rejected, which must be the trial's own.
std::map<long long, Solution> replay(const Exported& e, const Case& c, const char* config, const char* out) {
  replay::ReplayOptions opt;
  opt.output_interval = 0.0;
  const study::ReplayOutput r = study::runReplayStudy(e.export_dir / config, opt, e.dir / out);
  for (const auto& w : r.warnings) {
    if (w.code == "nhc_rejected") {
      EXPECT_EQ(w.count, trialNhcRejections(e.scenario, c.trial, c.estimator)) << w.message;
      continue;
    }
    ADD_FAILURE() << w.code << ": " << w.message;
  }
  return replayRows(e.dir / out / "solution.csv", study::ExportConfig{}.start_sow);
}

class ExportClosure : public ::testing::TestWithParam<Case> {};

TEST_P(ExportClosure, GivenAnExportedTrial_WhenItsI2navFilesAreReplayed_ThenTheReplayIsTheTrialToAMillimetreAtEveryEpoch) {
  // Given trial K exported, and insmc trial's CSV of the same K
  const Exported e = exportAndTrial(GetParam(), "i2nav");
  ASSERT_GT(e.trial.size(), 1000u);
  // When the exported i2Nav config is replayed at every IMU epoch
  const auto rep = replay(e, GetParam(), "replay.yaml", "replay_i2nav");
  // Then it has exactly the trial's epochs, and at each the same solution
  ASSERT_EQ(rep.size(), e.trial.size());
  Difference worst;
  for (const auto& [key, t] : e.trial) {
    const auto it = rep.find(key);
    ASSERT_NE(it, rep.end()) << "no replay row at t = " << static_cast<double>(key) * 1e-4 << " s";
    const Difference d = difference(it->second, t);
    const double at = static_cast<double>(key) * 1e-4;
    ASSERT_LE(d.h, 1e-3) << "horizontal at t = " << at << " s";
    ASSERT_LE(d.v, 1e-3) << "vertical at t = " << at << " s";
    ASSERT_LE(d.vel, 1e-3) << "velocity at t = " << at << " s";
    ASSERT_LE(d.att, 1e-3) << "attitude at t = " << at << " s";
    worst = {std::max(worst.h, d.h), std::max(worst.v, d.v), std::max(worst.vel, d.vel), std::max(worst.att, d.att)};
  }
  std::cout << "[closure] " << GetParam() << " i2nav: " << rep.size() << " epochs, max horizontal " << worst.h * 1e3
            << " mm, vertical " << worst.v * 1e3 << " mm, velocity " << worst.vel * 1e3 << " mm/s, attitude " << worst.att
            << " deg (solution.csv rounds to " << csvRounding(e.trial.begin()->second.lat).h * 1e3 << " mm, 0.05 mm)\n";
}

TEST_P(ExportClosure, GivenAnExportedTrial_WhenItsRtklibFileIsReplayed_ThenTheReplayIsTheTrialWithinTheBoundOfTheFormatsRounding) {
  // Given trial K exported, insmc trial's CSV of it, and the bound's rho from gnss.pos's quanta and
  // the smallest sigmas the fixes report (gnss.txt holds them at full precision)
  const Exported e = exportAndTrial(GetParam(), "rtklib");
  double sd_pos_h = 1e9, sd_pos_v = 1e9, sd_vel = 1e9, lat = 0.0;
  std::ifstream g(e.export_dir / "gnss.txt");
  for (std::string line; std::getline(g, line);) {
    std::istringstream s(line);
    std::vector<double> v(13);
    for (double& x : v) s >> x;
    lat = v[1] * kDeg;
    sd_pos_h = std::min({sd_pos_h, v[4], v[5]});
    sd_pos_v = std::min(sd_pos_v, v[6]);
    sd_vel = std::min({sd_vel, v[10], v[11], v[12]});
  }
  const nav::earth::Radii rr = nav::earth::radii(lat);
  const double q_h = 1e-9 * kDeg * rr.M, q_u = 1e-4, q_vel = 1e-5, q_sd_pos = 1e-4, q_sd_vel = 1e-5;
  const double s12 = std::sqrt(12.0);
  const double rho_z = std::max({q_h / s12 / sd_pos_h, q_u / s12 / sd_pos_v, q_vel / s12 / sd_vel});
  const double rho_s = std::max({2.0 * q_sd_pos / s12 / sd_pos_h, 2.0 * q_sd_pos / s12 / sd_pos_v, 2.0 * q_sd_vel / s12 / sd_vel});
  const double rho = std::hypot(rho_z, rho_s);
  const Difference r = csvRounding(lat);
  // When the exported RTKLIB config is replayed at every IMU epoch
  const auto rep = replay(e, GetParam(), "replay_rtklib.yaml", "replay_rtklib");
  // Then it has the trial's epochs, and at each the difference is within r + 5 rho sigma(t)
  ASSERT_EQ(rep.size(), e.trial.size());
  double worst_h = 0.0, worst_ratio = 0.0;
  for (const auto& [key, t] : e.trial) {
    const auto it = rep.find(key);
    ASSERT_NE(it, rep.end()) << "no replay row at t = " << static_cast<double>(key) * 1e-4 << " s";
    const Difference d = difference(it->second, t);
    const double at = static_cast<double>(key) * 1e-4;
    ASSERT_LE(d.h, r.h + 5.0 * rho * t.sd_h) << "horizontal at t = " << at << " s, sigma " << t.sd_h << " m";
    ASSERT_LE(d.v, r.v + 5.0 * rho * t.sd_u) << "vertical at t = " << at << " s, sigma " << t.sd_u << " m";
    ASSERT_LE(d.vel, r.vel + 5.0 * rho * t.sd_vel) << "velocity at t = " << at << " s, sigma " << t.sd_vel << " m/s";
    ASSERT_LE(d.att, r.att + 5.0 * rho * t.sd_att) << "attitude at t = " << at << " s, sigma " << t.sd_att << " deg";
    worst_h = std::max(worst_h, d.h);
    worst_ratio = std::max(worst_ratio, std::max(0.0, d.h - r.h) / (rho * t.sd_h));
  }
  std::cout << "[closure] " << GetParam() << " rtklib: rho " << rho << ", max horizontal " << worst_h * 1e3
            << " mm, at most " << worst_ratio << " rho sigma_h beyond the csv rounding (bound 5)\n";
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ExportClosure,
                         ::testing::Values(Case{"modelled_outage", 2, "ekf15_full", 0},
                                           Case{"given_azimuth_no_outage", 1, "ekf9_paper", 3},
                                           Case{"full_errors_latency", 2, "ekf15_paper", 0},
                                           Case{"full_errors_latency", 2, "ekf24", 0},
                                           Case{"full_errors_latency", 2, "ekf33", 0},
                                           Case{"unknown_azimuth", 3, "iekf15_gsf", 0},
                                           Case{"unknown_azimuth", 3, "ekf15_gsf", 0},
                                           Case{"unknown_azimuth", 3, "ekf15_so", 0},
                                           Case{"nhc_zupt", 2, "ekf15_nhc_zupt", 0},
                                           Case{"nhc_zupt", 2, "ekf17_nhc", 0},
                                           Case{"nhc_zupt", 2, "ekf19_nhc", 0},
                                           Case{"nhc_zupt", 2, "ekf16_odo_nhc", 0}),
                         [](const ::testing::TestParamInfo<Case>& p) { return p.param.scenario + "_" + p.param.estimator; });

TEST(Export, GivenSensorErrorsTheI2navFormatCannotCarry_WhenExported_ThenTheIncrementsAndFixesReadBackAsTheTrialsOwn) {
  // Given the full-error fixture (scale factor, misalignment, g-sensitivity, quantisation, turn-on
  // biases: none has an i2Nav field) and the data its trial 2's filter sees, tapped from runTrial
  const fs::path dir = testfiles::freshDir("export_exact");
  const sim::Scenario sc = study::loadWithOverrides(fixture("full_errors_latency"), std::nullopt, std::nullopt);
  const sim::Trajectory truth = sim::generateTruth(sc);
  std::vector<nav::ImuIncrement> incs;
  std::vector<std::pair<nav::GpsFix, double>> fixes;
  mc::TrialOptions opt;
  opt.on_imu = [&](double, const nav::ImuIncrement& inc) { incs.push_back(inc); };
  opt.on_fix = [&](const sim::GpsMeasurement& gm, double t) { fixes.emplace_back(gm.fix, t); };
  mc::runTrial(sc, truth, mc::estimatorsOf(sc), 2, opt, [](const mc::TrialEpoch&) {});
  // When the trial is exported
  study::ExportConfig cfg;
  cfg.scenario = fixture("full_errors_latency");
  cfg.trial = 2;
  cfg.out_dir = dir;
  study::exportTrial(cfg);
  // Then the i2Nav reader gives back every increment bit for bit (forward-right-down to
  // right-forward-up: (y, x, -z)), each interval the trial's to the rounding of seconds of week
  replay::LogIssues issues;
  replay::ImuLogFormat fmt;
  fmt.type = replay::ImuLogType::kI2nav;
  replay::ImuLogReader reader((dir / "imu.txt").string(), fmt, issues);
  replay::ImuRecord rec;
  std::size_t k = 0;
  for (; reader.next(rec); ++k) {
    ASSERT_LT(k, incs.size());
    const nav::ImuIncrement& inc = incs[k];
    ASSERT_EQ(Eigen::Vector3d(rec.gyro.y(), rec.gyro.x(), -rec.gyro.z()), inc.dtheta_b) << "line " << rec.line;
    ASSERT_EQ(Eigen::Vector3d(rec.accel.y(), rec.accel.x(), -rec.accel.z()), inc.dvel_b) << "line " << rec.line;
    ASSERT_NEAR(rec.dt, inc.dt, 1e-9) << "line " << rec.line;
  }
  EXPECT_EQ(k, incs.size());
  EXPECT_EQ(issues.count(), 0u) << issues.summary();
  // and gnss.txt every delivered fix, at the epoch the filter took it, to the last bit (degrees
  // read back as radians: within one rounding)
  std::ifstream g(dir / "gnss.txt");
  std::size_t j = 0;
  for (std::string line; std::getline(g, line); ++j) {
    ASSERT_LT(j, fixes.size());
    std::istringstream s(line);
    std::vector<double> v(13);
    for (double& x : v) s >> x;
    const auto& [f, t] = fixes[j];
    EXPECT_EQ(v[0], study::ExportConfig{}.start_sow + t);
    EXPECT_NEAR(v[1] * kDeg, f.lat, 2e-16 * std::abs(f.lat));
    EXPECT_NEAR(v[2] * kDeg, f.lon, 2e-16 * std::abs(f.lon));
    EXPECT_EQ(v[3], f.h);
    EXPECT_EQ(Eigen::Vector3d(v[8], v[7], -v[9]), f.v_l);
    EXPECT_EQ(Eigen::Vector3d(v[5], v[4], v[6]), f.pos_std_enu);
    EXPECT_EQ(Eigen::Vector3d(v[11], v[10], v[12]), f.vel_std_enu);
  }
  EXPECT_EQ(j, fixes.size());
  // and the directory holds one complete export (its manifest matches the files)
  EXPECT_EQ(study::checkResultDir(dir, "export.json"), "");
}

TEST(Export, GivenAnEstimatorReplayCannotRun_WhenExported_ThenItIsRefusedByNameAndNothingIsWritten) {
  // Given a scenario whose estimators include ins_only and gps_only
  const fs::path dir = testfiles::freshDir("export_refused");
  study::ExportConfig cfg;
  cfg.scenario = fixture("modelled_outage");
  cfg.out_dir = dir / "out";
  for (const char* name : {"ins_only", "gps_only", "ekf15_paper"}) {
    // When one of them, or one the scenario does not run, is asked for
    cfg.estimator = name;
    // Then the export stops with a message that names it, before writing anything
    try {
      study::exportTrial(cfg);
      FAIL() << name << " was exported";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--estimator ") + name), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(cfg.out_dir / "export.json"));
  }
}

TEST(Export, GivenADriveThatWouldCrossTheEndOfTheGpsWeek_WhenExported_ThenTheStartSowIsRefused) {
  study::ExportConfig cfg;
  cfg.scenario = fixture("modelled_outage");
  cfg.out_dir = testfiles::freshDir("export_week") / "out";
  cfg.start_sow = 604700.0;  // the drive is 180 s
  try {
    study::exportTrial(cfg);
    FAIL() << "exported across the week's end";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--start-sow"), std::string::npos) << e.what();
  }
}

TEST(Export, GivenABadScenarioFile_WhenExported_ThenTheErrorNamesTheFileLineAndKey) {
  study::ExportConfig cfg;
  cfg.scenario = sourceDir() / "tests" / "data" / "bad_scenarios" / "out_of_range.yaml";
  cfg.out_dir = testfiles::freshDir("export_bad") / "out";
  try {
    study::exportTrial(cfg);
    FAIL() << "a bad scenario was exported";
  } catch (const sim::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("out_of_range.yaml:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("key '"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(cfg.out_dir));
}

}  // namespace
