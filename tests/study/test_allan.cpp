// insmc allan (study/allan.hpp): a synthetic static record from sim::ImuSynthesizer with known
// noise terms, written as a configurable CSV, read back through replay::ImuLogReader and analysed,
// recovers every term inside its interval: the chi-square interval of the ADEV where the term is
// read (edf of Howe's formula for that record length), for K and the GM sigma widened by the joint
// fit's bounded covariance (analysis/allan.hpp); the profile it writes loads through sim::loadScenario
// and reaches the filter; a broken log is refused with its FILE:LINE.
//
// Family-wise threshold: 30 interval checks on one record, each at 1 - 0.01 / 30 (Bonferroni), so
// if the intervals were exact a correct analysis would fail with probability <= 1 %. The K and GM
// sigma intervals are bounds (Minkowski on correlated ADEV points, analysis/allan.hpp), so it is
// at most about that: on 200 other seeds no record missed a check (29 did before the bounds, all
// on K or sigma, where the joint fit trades the GM tail against the rate random walk). Seeds are
// fixed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "study/allan.hpp"
#include "study/result_dir.hpp"
#include "mc/trial.hpp"
#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "sim/filter_setup.hpp"
#include "sim/imu_model.hpp"
#include "sim/imu_profiles.hpp"
#include "sim/scenario_io.hpp"
#include "tests/sim/static_truth.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG0 = 9.80665;  // standard gravity: the g of mg and of the CSV's g unit
constexpr int kChecks = 30;
constexpr double kConfidence = 1.0 - 0.01 / kChecks;

// Known noise terms per sensor axis: the same curve shape on every axis, scaled per axis so a mixed
// up column would show. Chosen so that each term has its own decade of tau: white to ~1 s, the
// GM peak at 1.89 T_c = 57 s, rate random walk dominating from ~1000 s; 8 h leaves the +1/2
// region ~30 clusters deep. B and sigma follow the scenario keys' convention, sigma = 1.076 B
// (sim/imu_profiles.hpp).
constexpr double kAxisScale[3] = {1.0, 1.25, 0.8};
constexpr double kGyroArwDegRth = 0.1;       // [deg/sqrt(h)]
constexpr double kGyroBiasDph = 10.0;        // [deg/h] (MPU-6050 published 4-16 deg/h, references.md)
constexpr double kGyroRrwDphRth = 30.0;      // [deg/h/sqrt(h)]
constexpr double kAccelVrwUgRthz = 150.0;    // [ug/sqrt(Hz)]
constexpr double kAccelBiasMg = 0.1;         // [mg]
constexpr double kAccelRrwMgRth = 0.3;       // [mg/sqrt(h)]
constexpr double kTc = 30.0;                 // [s]
constexpr double kRateHz = 10.0, kHours = 8.0;

sim::ImuConfig knownImu() {
  sim::ImuConfig c;
  c.rate_hz = kRateHz;
  sim::ImuErrors& e = c.errors;
  for (int i = 0; i < 3; ++i) {
    const double s = kAxisScale[i];
    e.gyro_arw[i] = s * kGyroArwDegRth * kDeg / 60.0;
    e.gyro_gm_sigma[i] = s * sim::kBiasInstabilityToGmSigma * kGyroBiasDph * kDeg / 3600.0;
    e.gyro_rrw[i] = s * kGyroRrwDphRth * kDeg / 3600.0 / 60.0;
    e.accel_vrw[i] = s * kAccelVrwUgRthz * 1e-6 * kG0;
    e.accel_gm_sigma[i] = s * sim::kBiasInstabilityToGmSigma * kAccelBiasMg * 1e-3 * kG0;
    e.accel_rrw[i] = s * kAccelRrwMgRth * 1e-3 * kG0 / 60.0;
  }
  e.gyro_gm_tau.setConstant(kTc);
  e.accel_gm_tau.setConstant(kTc);
  // A turn-on bias: constant over the record, invisible to the Allan deviation.
  e.gyro_turn_on.setConstant(0.5 * kDeg);
  e.accel_turn_on.setConstant(30e-3 * kG0);
  return c;
}

using testtruth::staticTrajectory;  // at rest at the paper's start point, level, facing north

// A fresh directory per process (ctest runs each test in its own process, possibly in parallel),
// removed when the process ends.
struct ScratchDirs {
  std::vector<fs::path> dirs;
  ~ScratchDirs() {
    std::error_code ec;
    for (const fs::path& d : dirs) fs::remove_all(d, ec);
  }
};

fs::path scratch(const std::string& name) {
  static ScratchDirs made;
  const fs::path d = fs::temp_directory_path() / ("insmc_test_allan_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  made.dirs.push_back(d);
  return d;
}

// The CSV layout the test writes: a header line, time in ms, gyro in deg/s in columns 1-3 and
// accel in g in columns 4-6 (the reader's default order is the other way round).
replay::ImuLogFormat csvFormat() {
  replay::ImuLogFormat f;
  f.header_lines = 1;
  f.time_column = 0;
  f.gyro_columns = {1, 2, 3};
  f.accel_columns = {4, 5, 6};
  f.time_scale = 1e-3;
  f.gyro_unit = replay::GyroUnit::kDegPerS;
  f.accel_unit = replay::AccelUnit::kG;
  return f;
}

const std::string kHeader = "t_ms,gyro_x_dps,gyro_y_dps,gyro_z_dps,accel_x_g,accel_y_g,accel_z_g\n";

fs::path writeKnownRecord(const fs::path& dir) {
  const sim::ImuConfig c = knownImu();
  const double dt = 1.0 / kRateHz;
  const sim::Trajectory tr = staticTrajectory(dt, kHours * 3600.0);
  sim::ImuSynthesizer imu(c, tr, 20261214, 0);
  const fs::path file = dir / "static_8h.csv";
  std::FILE* fp = std::fopen(file.c_str(), "w");
  EXPECT_NE(fp, nullptr);
  std::fputs(kHeader.c_str(), fp);
  while (imu.hasNext()) {
    const nav::ImuIncrement inc = imu.next();
    const Eigen::Vector3d w = inc.dtheta_b / dt / kDeg, f = inc.dvel_b / dt / kG0;
    std::fprintf(fp, "%.1f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", inc.t * 1e3, w[0], w[1], w[2], f[0], f[1], f[2]);
  }
  std::fclose(fp);
  return file;
}

// One analysis of the known record, shared by the tests below (it takes a few seconds).
struct Analysed {
  fs::path dir, log;
  study::AllanOutput out;
};

const Analysed& analysed() {
  static const Analysed a = [] {
    Analysed r;
    r.dir = scratch("known");
    r.log = writeKnownRecord(r.dir);
    study::AllanConfig cfg;
    cfg.imu_file = r.log;
    cfg.format = csvFormat();
    cfg.out_dir = r.dir / "out";
    cfg.confidence = kConfidence;
    r.out = study::runAllan(cfg);
    return r;
  }();
  return a;
}

void expectInside(double truth, const analysis::Interval& in, const std::string& what) {
  EXPECT_LT(in.lo, truth) << what;
  EXPECT_GT(in.hi, truth) << what;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace

TEST(AllanCommand, RecoversKnownNoiseTermsWithinTheirEdfIntervals) {
  // Given the 8 h static record of known terms, as CSV in ms, deg/s and g
  // When insmc allan's function analyses it at the family-wise 99 % confidence
  const Analysed& a = analysed();
  const sim::ImuConfig truth = knownImu();
  ASSERT_EQ(a.out.samples, static_cast<std::size_t>(kHours * 3600.0 * kRateHz));
  EXPECT_NEAR(a.out.dt, 1.0 / kRateHz, 1e-9);
  for (std::size_t k = 0; k < 6; ++k) {
    const study::AllanAxis& ax = a.out.axes[k];
    const auto i = static_cast<Eigen::Index>(k % 3);
    const bool gyro = k < 3;
    const std::string what = ax.sensor + " " + ax.axis;
    const double N = gyro ? truth.errors.gyro_arw[i] : truth.errors.accel_vrw[i];
    const double sigma = gyro ? truth.errors.gyro_gm_sigma[i] : truth.errors.accel_gm_sigma[i];
    const double K = gyro ? truth.errors.gyro_rrw[i] : truth.errors.accel_rrw[i];
    const analysis::AxisNoiseFit& f = ax.fit;
    ASSERT_TRUE(f.random_walk.valid && f.rate_random_walk.valid && f.gm_sigma.valid && f.joint.valid &&
                f.joint_rrw.valid)
        << what;
    // Then the -1/2 line at 1 s and the joint fit's white term hold N inside the 1 s interval
    expectInside(N, f.random_walk.interval, what + " random walk (line)");
    expectInside(N, analysis::deviationInterval(f.joint.white, f.random_walk.edf, kConfidence), what + " N (joint)");
    // And the GM sigma lies inside the wider of the GM-peak ADEV's and the joint fit's interval
    expectInside(sigma, f.gm_sigma.interval, what + " GM sigma");
    // And the +1/2 line and the joint fit's K lie inside the wider of the line's (bounded edf) and
    // the joint fit's interval
    expectInside(K, f.rate_random_walk.interval, what + " rate random walk (line)");
    expectInside(K, f.joint_rrw.interval, what + " K (joint)");
  }
  // And allan.json gives the same terms in datasheet units: the configured figures are inside them
  const nlohmann::json& j = a.out.json;
  const auto inJson = [&](const nlohmann::json& t, const char* unit, double v, const std::string& what) {
    ASSERT_TRUE(t.at("valid").get<bool>()) << what;
    EXPECT_LT(t.at(unit).at("lo").get<double>(), v) << what;
    EXPECT_GT(t.at(unit).at("hi").get<double>(), v) << what;
  };
  for (int i = 0; i < 3; ++i) {
    const std::string axis(1, static_cast<char>('x' + i));
    const double s = kAxisScale[i];
    inJson(j["gyro"][axis]["angle_random_walk"], "deg/sqrt(h)", s * kGyroArwDegRth, "json ARW " + axis);
    inJson(j["gyro"][axis]["bias_instability_gm"], "deg/h", s * kGyroBiasDph, "json gyro B " + axis);
    inJson(j["gyro"][axis]["rate_random_walk"], "deg/h/sqrt(h)", s * kGyroRrwDphRth, "json gyro RRW " + axis);
    inJson(j["accel"][axis]["velocity_random_walk"], "ug/sqrt(Hz)", s * kAccelVrwUgRthz, "json VRW " + axis);
    inJson(j["accel"][axis]["velocity_random_walk"], "m/s/sqrt(h)", s * kAccelVrwUgRthz * 1e-6 * kG0 * 60.0,
           "json VRW m/s/sqrt(h) " + axis);
    inJson(j["accel"][axis]["bias_instability_gm"], "mg", s * kAccelBiasMg, "json accel B " + axis);
    inJson(j["accel"][axis]["rate_random_walk"], "mg/sqrt(h)", s * kAccelRrwMgRth, "json accel RRW " + axis);
  }
}

TEST(AllanCommand, WritesCsvJsonProfileAndPlot) {
  // Given the analysed record
  const Analysed& a = analysed();
  const fs::path out = a.dir / "out";
  // Then allan.csv has the tau column and four columns per axis with units, one row per point
  std::ifstream csv(out / "allan.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("tau_s,gyro_x_adev_rad_s,gyro_x_adev_lo_rad_s,gyro_x_adev_hi_rad_s,gyro_x_edf,", 0), 0u);
  EXPECT_NE(header.find("accel_z_adev_hi_mps2,accel_z_edf"), std::string::npos);
  std::size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, a.out.axes[0].curve.points.size());
  // And allan.json and profile.yaml are the returned texts, and no temporary file is left
  EXPECT_EQ(nlohmann::json::parse(readText(out / "allan.json")), a.out.json);
  EXPECT_EQ(readText(out / "profile.yaml"), a.out.profile_yaml);
  // And allan.json, written last, names the run and lists the two data files, which match it
  EXPECT_EQ(study::checkResultDir(out, "allan.json"), "");
  ASSERT_EQ(a.out.json["run"]["files"].size(), 2u);
  EXPECT_EQ(a.out.json["run"]["files"][0]["name"], "allan.csv");
  EXPECT_EQ(a.out.json["run"]["files"][1]["name"], "profile.yaml");
  for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  // And the plot was drawn (python3 and matplotlib are project dependencies, scripts/deps)
  EXPECT_TRUE(a.out.plot_written) << a.out.plot_error;
  EXPECT_GT(fs::exists(out / "allan.png") ? fs::file_size(out / "allan.png") : 0u, 10000u);
}

TEST(AllanCommand, ProfileYamlRoundTripsThroughTheScenarioLoaderAndReachesTheFilter) {
  // Given the profile.yaml of the analysed record and scenarios that use it by file and pasted
  const Analysed& a = analysed();
  const fs::path dir = scratch("profile");
  fs::copy_file(a.dir / "out" / "profile.yaml", dir / "profile.yaml");
  const std::string drive = "segments:\n  - wait: {duration_s: 10}\n";
  std::ofstream(dir / "by_file.yaml") << drive << "imu: {profile_file: profile.yaml}\n";
  std::ofstream(dir / "override.yaml") << drive << "imu:\n  profile_file: profile.yaml\n  gyro_arw_deg_rth: 0.2\n";
  // When they are loaded
  const sim::Scenario by_file = sim::loadScenario((dir / "by_file.yaml").string());
  const sim::Scenario pasted = sim::loadScenarioFromString(drive + a.out.profile_yaml, "pasted.yaml");
  const sim::Scenario over = sim::loadScenario((dir / "override.yaml").string());
  // Then both carry the fitted noise terms (to the printing's round trip) on the base profile
  const sim::ImuErrors& p = a.out.profile;
  const sim::ImuErrors base = sim::imuProfile("mpu6050");
  for (const sim::Scenario* sc : {&by_file, &pasted}) {
    const sim::ImuErrors& e = sc->imu.errors;
    for (const auto& [got, want] : {std::pair{&e.gyro_arw, &p.gyro_arw}, {&e.accel_vrw, &p.accel_vrw},
                                    {&e.gyro_gm_sigma, &p.gyro_gm_sigma}, {&e.gyro_gm_tau, &p.gyro_gm_tau},
                                    {&e.accel_gm_sigma, &p.accel_gm_sigma}, {&e.accel_gm_tau, &p.accel_gm_tau},
                                    {&e.gyro_rrw, &p.gyro_rrw}, {&e.accel_rrw, &p.accel_rrw}}) {
      for (int i = 0; i < 3; ++i) EXPECT_NEAR((*got)[i] / (*want)[i], 1.0, 1e-12) << sc->source_path;
    }
    EXPECT_EQ(sc->imu.profile, "mpu6050");
    EXPECT_EQ(e.gyro_turn_on, base.gyro_turn_on);
    EXPECT_EQ(e.gyro_lsb, base.gyro_lsb);
  }
  // And the values are the fitted ones, not the base profile's
  EXPECT_NEAR(by_file.imu.errors.gyro_gm_tau[0] / a.out.axes[0].fit.joint.tau_c, 1.0, 1e-12);
  // And a scenario key overrides the file's value, leaving the others
  EXPECT_NEAR(over.imu.errors.gyro_arw[1], 0.2 * kDeg / 60.0, 1e-18);
  EXPECT_EQ(over.imu.errors.accel_vrw, by_file.imu.errors.accel_vrw);
  // And with no filter keys the filter's noise is the profile's by the rule of sim/effective_error.hpp
  // (the matched-filter default): the white noise itself, and bias states whose driving noise is the
  // fitted Gauss-Markov and rate-random-walk PSD while their sigma also covers the base profile's
  // turn-on and g-sensitivity terms
  const nav::FilterConfig fc = sim::filterConfigOf(by_file, nav::ErrorModel::kFull, sim::DriveMotion::atRest());
  const sim::ImuErrors& fe = by_file.imu.errors;
  const double dt = 1.0 / by_file.imu.rate_hz;
  for (int i = 0; i < 3; ++i) {
    // the quantisation counts as white noise of variance LSB^2 / 12 per sample
    EXPECT_NEAR(fc.imu.gyro_arw[i], std::sqrt(std::pow(fe.gyro_arw[i], 2) + fe.gyro_lsb * fe.gyro_lsb * dt / 12.0), 1e-18);
    EXPECT_NEAR(fc.imu.accel_vrw[i], std::sqrt(std::pow(fe.accel_vrw[i], 2) + fe.accel_lsb * fe.accel_lsb * dt / 12.0), 1e-15);
    const double q_gyro = 2.0 * std::pow(fe.gyro_gm_sigma[i], 2) / fe.gyro_gm_tau[i] + std::pow(fe.gyro_rrw[i], 2);
    const double q_accel = 2.0 * std::pow(fe.accel_gm_sigma[i], 2) / fe.accel_gm_tau[i] + std::pow(fe.accel_rrw[i], 2);
    EXPECT_NEAR(2.0 * std::pow(fc.imu.gyro_drift.sigma[i], 2) / fc.imu.gyro_drift.tau[i] / q_gyro, 1.0, 1e-12);
    EXPECT_NEAR(2.0 * std::pow(fc.imu.accel_bias.sigma[i], 2) / fc.imu.accel_bias.tau[i] / q_accel, 1.0, 1e-12);
    const double var_gyro = std::pow(fe.gyro_turn_on[i], 2) + std::pow(fe.gyro_gm_sigma[i], 2) +
                            std::pow(fe.gyro_g_sensitivity * 9.80665, 2);
    EXPECT_NEAR(fc.imu.gyro_drift.sigma[i] / std::sqrt(var_gyro), 1.0, 1e-12);
  }
}

TEST(AllanCommand, ProfileFileErrorsNameTheFileLineAndKey) {
  const fs::path dir = scratch("profile_errors");
  const std::string drive = "segments:\n  - wait: {duration_s: 10}\n";
  const auto error = [&](const std::string& scenario) {
    std::ofstream(dir / "s.yaml") << scenario;
    try {
      sim::loadScenario((dir / "s.yaml").string());
    } catch (const sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded without error)");
  };
  const std::string s = (dir / "s.yaml").string(), pf = (dir / "pf.yaml").string();
  // Given a missing profile file: the scenario's line of the key
  EXPECT_EQ(error(drive + "imu:\n  profile_file: nope.yaml\n").rfind(s + ":4: key 'imu.profile_file': cannot open", 0), 0u);
  // Given a profile file with a misspelt key: that file's line
  std::ofstream(dir / "pf.yaml") << "imu:\n  profile: tactical\n  gyro_arw_deg: 0.1\n";
  EXPECT_EQ(error(drive + "imu: {profile_file: pf.yaml}\n").rfind(pf + ":3: key 'imu.gyro_arw_deg': unknown key", 0), 0u);
  // Given a profile file without an imu: block
  std::ofstream(dir / "pf.yaml") << "gyro_arw_deg_rth: 0.1\n";
  EXPECT_EQ(error(drive + "imu: {profile_file: pf.yaml}\n").rfind(pf + ":1: key 'imu': missing required value", 0), 0u)
      << error(drive + "imu: {profile_file: pf.yaml}\n");
  // Given both a profile and a profile file
  std::ofstream(dir / "pf.yaml") << "imu: {profile: tactical}\n";
  EXPECT_EQ(error(drive + "imu:\n  profile_file: pf.yaml\n  profile: mpu6050\n").rfind(s + ":5: key 'imu.profile': give either", 0),
            0u);
}

TEST(AllanCommand, MalformedOrBrokenLogIsRefusedWithItsLineAndNoResults) {
  const fs::path dir = scratch("malformed");
  // Given 200 samples at 10 Hz with a bad field on file line 6; and 200 with the sample of file line 9
  // left out, so that line 9 holds the record after the gap
  const auto write = [&](const std::string& name, int bad_line, int skip_line) {
    std::ofstream f(dir / name);
    f << kHeader;
    for (int k = 1; k <= 200; ++k) {
      const int line = k + 1;
      if (line == skip_line) continue;
      f << 100 * k << "," << (line == bad_line ? "abc" : "0.01") << ",0.02,0.03,0.0,0.0,1.0\n";
    }
    return dir / name;
  };
  for (const auto& [name, bad, skip, kind] :
       {std::tuple{"bad_field.csv", 6, 0, "malformed"}, std::tuple{"missing_sample.csv", 0, 9, "gap"}}) {
    study::AllanConfig cfg;
    cfg.imu_file = write(name, bad, skip);
    cfg.format = csvFormat();
    cfg.out_dir = dir / ("out_" + std::string(name));
    cfg.plot = false;
    // When insmc allan reads it
    // Then it throws the file error (exit 2) naming FILE:LINE and the kind, and writes nothing
    std::string msg = "(no error)";
    try {
      study::runAllan(cfg);
    } catch (const sim::ScenarioError& e) {
      msg = e.what();
    }
    const std::string want = cfg.imu_file.string() + ":" + std::to_string(bad ? bad : skip) + ": " + kind;
    EXPECT_EQ(msg.rfind(want, 0), 0u) << "expected " << want << "\n     got " << msg;
    EXPECT_FALSE(fs::exists(*cfg.out_dir / "allan.json"));
  }
}
