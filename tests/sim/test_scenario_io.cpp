// Scenario files: every kind of bad file is rejected with FILE:LINE: key 'PATH': message before
// anything runs; the library in scenarios/ loads; units are converted to SI; profile overrides
// work; the paper's drive ends at the paper's end point.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "nav/earth.hpp"
#include "sim/filter_setup.hpp"
#include "sim/imu_profiles.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"
#include "sim/truth_profile.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG0 = 9.80665;

fs::path sourceDir() {
  const char* d = std::getenv("INSMC_SOURCE_DIR");
  return d ? fs::path(d) : fs::current_path();
}

// A valid drive of 60 s alignment + 11 + 100 + 11 + 10 s = 192 s.
const std::string kDrive = R"(segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - cruise: {duration_s: 100}
  - brake: {accel_mps2: 1}
  - wait: {duration_s: 10}
)";

// 1-based line of the first occurrence of `needle` in `text`: the line an error must name.
int lineOf(const std::string& text, const std::string& needle) {
  const std::size_t pos = text.find(needle);
  if (pos == std::string::npos) return -1;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

std::string loadError(const std::string& text, const std::string& file = "bad.yaml") {
  try {
    sim::loadScenarioFromString(text, file);
  } catch (const sim::ScenarioError& e) {
    return e.what();
  }
  return "(loaded without error)";
}

// The message must start with "bad.yaml:LINE: " + rest, LINE being where `needle` sits.
void expectError(const std::string& text, const std::string& needle, const std::string& rest) {
  const std::string expected = "bad.yaml:" + std::to_string(lineOf(text, needle)) + ": " + rest;
  const std::string msg = loadError(text);
  EXPECT_EQ(msg.rfind(expected, 0), 0u) << "expected: " << expected << "\n     got: " << msg;
}

sim::Scenario load(const std::string& text) { return sim::loadScenarioFromString(text, "test.yaml"); }

}  // namespace

// ---- Bad files ----

TEST(ScenarioErrors, GivenAnOutageWithNegativeDuration_WhenLoaded_ThenTheMessageIsFileLineKeyPathAndRule) {
  const std::string text = kDrive + R"(gps:
  outages:
    - {start_s: 80, duration_s: 10}
    - {start_s: 120, duration_s: -5}
)";
  const std::string msg = loadError(text);
  EXPECT_EQ(msg, "bad.yaml:" + std::to_string(lineOf(text, "duration_s: -5")) +
                     ": key 'gps.outages[1].duration_s': must be > 0, got -5");
}

TEST(ScenarioErrors, GivenUnknownKeys_WhenLoaded_ThenEachIsNamedWithTheClosestAcceptedKey) {
  const std::string top = kDrive + "trails: 5\n";
  expectError(top, "trails", "key 'trails': unknown key (did you mean 'trials'?)");
  const std::string unit = kDrive + "imu:\n  gyro_arw_dps: 0.005\n";
  expectError(unit, "gyro_arw_dps", "key 'imu.gyro_arw_dps': unknown key (did you mean 'gyro_arw_dps_rthz'?)");
  const std::string seg = "segments:\n  - wait: {duration_s: 10, speed_mps: 3}\n";
  expectError(seg, "speed_mps", "key 'segments[0].wait.speed_mps': unknown key");
  const std::string kind = "segments:\n  - reverse: {duration_s: 10}\n";
  expectError(kind, "reverse", "key 'segments[0]': unknown segment kind 'reverse'");
}

TEST(ScenarioErrors, GivenValuesOfTheWrongType_WhenLoaded_ThenTheExpectedTypeIsNamed) {
  expectError(kDrive + "trials: many\n", "trials", "key 'trials': expected an integer, got 'many'");
  expectError(kDrive + "trials: 2.5\n", "trials", "key 'trials': expected an integer");
  expectError(kDrive + "alignment_s: \"60\"\n", "alignment_s", "key 'alignment_s': expected a number, got the string \"60\"");
  expectError(kDrive + "gps:\n  lever_arm_m: 1\n", "lever_arm_m", "key 'gps.lever_arm_m': expected a list [x, y, z]");
  expectError(kDrive + "gps:\n  lever_arm_m: [0, 1]\n", "lever_arm_m", "key 'gps.lever_arm_m': expected 3 values (x, y, z), got 2");
  expectError(kDrive + "imu:\n  gyro_turn_on_dps: [0.1, x, 0.1]\n", "gyro_turn_on_dps",
              "key 'imu.gyro_turn_on_dps[1]': expected a number, got 'x'");
  expectError(kDrive + "imu: [mpu6050]\n", "imu", "key 'imu': expected a mapping");
  expectError(kDrive + "imu:\n  gyro_misalignment_mrad: [1, 1, 1]\n", "gyro_misalignment_mrad",
              "key 'imu.gyro_misalignment_mrad': expected a number");
}

TEST(ScenarioErrors, GivenMissingRequiredValues_WhenLoaded_ThenTheMissingKeyIsNamedAtItsMapping) {
  EXPECT_EQ(loadError("name: nothing\n"), "bad.yaml:1: key 'segments': missing required value");
  const std::string acc = "segments:\n  - accelerate: {speed_mps: 10}\n";
  expectError(acc, "accelerate", "key 'segments[0].accelerate.accel_mps2': missing required value");
  const std::string out = kDrive + "gps:\n  outages:\n    - {duration_s: 10}\n";
  expectError(out, "- {duration_s", "key 'gps.outages[0].start_s': missing required value");
  const std::string outl = kDrive + "gps:\n  outliers: {rate: 0.01}\n";
  expectError(outl, "outliers", "key 'gps.outliers.size_m': missing required value");
  const std::string empty = "segments: []\n";
  expectError(empty, "segments", "key 'segments': needs at least one segment");
}

TEST(ScenarioErrors, GivenValuesOutOfRange_WhenLoaded_ThenTheRuleIsStated) {
  expectError(kDrive + "start: {lat_deg: 95}\n", "start", "key 'start.lat_deg': must be in (-90, 90), got 95");
  expectError(kDrive + "imu:\n  rate_hz: 0\n", "rate_hz", "key 'imu.rate_hz': must be in (0, 10000], got 0");
  expectError(kDrive + "gps:\n  rate_hz: -1\n", "rate_hz", "key 'gps.rate_hz': must be in (0, 100], got -1");
  expectError(kDrive + "filter:\n  gate_probability: 1\n", "gate_probability",
              "key 'filter.gate_probability': must be in (0, 1), got 1");
  expectError(kDrive + "filter:\n  gate_probability: 0\n", "gate_probability",
              "key 'filter.gate_probability': must be in (0, 1), got 0");
  expectError(kDrive + "alignment_s: -1\n", "alignment_s", "key 'alignment_s': must be >= 0, got -1");
  expectError(kDrive + "trials: 0\n", "trials", "key 'trials': must be in [1, 10000000], got 0");
  expectError(kDrive + "gps:\n  outliers: {rate: 1.5, size_m: 10}\n", "outliers", "key 'gps.outliers.rate': must be in [0, 1), got 1.5");
  expectError(kDrive + "imu:\n  gyro_gm_tau_s: 0\n", "gyro_gm_tau_s", "key 'imu.gyro_gm_tau_s': must be > 0, got 0");
  expectError(kDrive + "imu:\n  accel_vrw_ug_rthz: -400\n", "accel_vrw", "key 'imu.accel_vrw_ug_rthz': must be >= 0, got -400");
  const std::string cruise = "segments:\n  - accelerate: {speed_mps: 5, accel_mps2: 1}\n  - cruise: {duration_s: -3}\n";
  expectError(cruise, "cruise", "key 'segments[1].cruise.duration_s': must be > 0, got -3");
  expectError(kDrive + "gps:\n  rate_hz: 60\n", "rate_hz", "key 'gps.rate_hz': must not exceed imu.rate_hz (50 Hz)");
}

TEST(ScenarioErrors, GivenATurnWithBothOrNeitherOfRateAndRadius_WhenLoaded_ThenItIsRejected) {
  const std::string both = "segments:\n  - accelerate: {speed_mps: 5, accel_mps2: 1}\n  - turn: {angle_deg: 90, rate_dps: 10, radius_m: 20}\n";
  expectError(both, "- turn", "key 'segments[1].turn.radius_m': give either rate_dps or radius_m, not both");
  const std::string neither = "segments:\n  - accelerate: {speed_mps: 5, accel_mps2: 1}\n  - turn: {angle_deg: 90}\n";
  expectError(neither, "- turn", "key 'segments[1].turn.rate_dps': missing: a turn needs either rate_dps or radius_m");
}

TEST(ScenarioErrors, GivenADriveACarCannotDo_WhenLoaded_ThenTheSegmentIsNamed) {
  expectError("segments:\n  - turn: {angle_deg: 90, rate_dps: 10}\n", "- turn", "key 'segments[0]': turn at standstill");
  expectError("segments:\n  - accelerate: {speed_mps: 5, accel_mps2: 1}\n  - wait: {duration_s: 5}\n", "- wait",
              "key 'segments[1]': wait while moving");
  expectError("segments:\n  - brake: {accel_mps2: 1}\n", "- brake", "key 'segments[0]': brake at standstill");
  expectError("segments:\n  - accelerate: {speed_mps: 5, accel_mps2: 1}\n  - accelerate: {speed_mps: 5, accel_mps2: 2}\n",
              "- accelerate: {speed_mps: 5, accel_mps2: 2", "key 'segments[1]': the vehicle is already at 5 m/s");
  expectError("segments:\n  - accelerate: {speed_mps: 5, accel_mps2: 1}\n  - climb: {grade_pct: 3, duration_s: 1, jerk_time_s: 1}\n",
              "- climb", "key 'segments[1]': the climb's 1 s cannot hold its grade ramps");
}

TEST(ScenarioErrors, GivenAnOutageBeyondTheDrive_WhenLoaded_ThenItsEndAndTheDrivesEndAreStated) {
  const std::string text = kDrive + "gps:\n  outages:\n    - {start_s: 150, duration_s: 60}\n";
  expectError(text, "start_s: 150", "key 'gps.outages[0].duration_s': outage ends at 210 s, after the end of the drive (192 s)");
  const std::string overlap = kDrive + "gps:\n  outages:\n    - {start_s: 100, duration_s: 30}\n    - {start_s: 120, duration_s: 5}\n";
  expectError(overlap, "start_s: 120", "key 'gps.outages[1].start_s': outages must be in time order and not overlap");
}

TEST(ScenarioErrors, GivenAYamlSyntaxError_WhenLoaded_ThenFileAndLineAreNamed) {
  const std::string text = kDrive + "trials: 3\n  seed: 4\n";
  expectError(text, "  seed: 4", "YAML syntax error: ");
  const std::string flow = kDrive + "trials: [1, 2]]\n";
  expectError(flow, "trials", "YAML syntax error: ");
}

TEST(ScenarioErrors, GivenAnUnknownProfileOrEstimator_WhenLoaded_ThenTheChoicesAreListed) {
  expectError(kDrive + "imu:\n  profile: mpu9250\n", "profile",
              "key 'imu.profile': unknown IMU profile 'mpu9250' (one of: mpu6050, mpu6050_raw, tactical, navigation)");
  expectError(kDrive + "filter:\n  estimators: [ekf15_full, ukf]\n", "estimators",
              "key 'filter.estimators[1]': unknown estimator 'ukf' (one of: ins_only, gps_only, ekf15_full, ekf15_paper, "
              "ekf9_paper, ekf9_full, ekf18_gps, ekf21_sf, ekf24, ekf27_gs, ekf33, ekf15_oc, iekf9, iekf15, iekf18_gps, iekf21_sf, "
              "iekf24, iekf27_gs, iekf33, ekf48, iekf48, ekf15_gsf, iekf15_gsf, ekf15_so, ekf15_nhc, ekf33_nhc, ekf15_zupt, ekf15_nhc_zupt, ekf16_odo, ekf16_odo_nhc, ekf16_odo_nhc_zupt, ekf17_nhc, ekf17_nhc_zupt, ekf19_nhc, ekf19_nhc_zupt)");
  expectError(kDrive + "filter:\n  estimators: [ekf15_full, ekf15_full]\n", "estimators",
              "key 'filter.estimators[1]': estimator 'ekf15_full' is listed twice");
  expectError(kDrive + "filter:\n  azimuth: compass\n", "azimuth", "key 'filter.azimuth': unknown azimuth source 'compass'");
}

TEST(ScenarioErrors, GivenContradictoryKeys_WhenLoaded_ThenBothAreNamed) {
  const std::string dup = kDrive + "trials: 3\nseed: 1\ntrials: 4\n";
  expectError(dup, "trials: 4", "key 'trials': duplicate key (first given at line " + std::to_string(lineOf(dup, "trials: 3")) + ")");
  const std::string alias = kDrive + "imu:\n  gyro_arw_dps_rthz: 0.005\n  gyro_arw_deg_rth: 0.3\n";
  expectError(alias, "gyro_arw_deg_rth", "key 'imu.gyro_arw_deg_rth': conflicts with 'gyro_arw_dps_rthz' (line " +
                                             std::to_string(lineOf(alias, "gyro_arw_dps_rthz")) + ")");
  const std::string az = kDrive + "filter:\n  azimuth: gps\n  azimuth_sigma_deg: 2\n";
  expectError(az, "azimuth_sigma_deg", "key 'filter.azimuth_sigma_deg': applies only with 'azimuth: given'");
  // An unknown azimuth is uniform in +-180 deg: it has its own sigma and takes no other.
  expectError(kDrive + "filter:\n  azimuth: unknown\n  azimuth_sigma_deg: 2\n", "azimuth_sigma_deg",
              "key 'filter.azimuth_sigma_deg': applies only with 'azimuth: given'");
  const std::string fs = kDrive + "imu:\n  gyro_full_scale_dps: 300\n";
  expectError(fs, "gyro_full_scale_dps",
              "key 'imu.gyro_full_scale_dps': must be one of 0 (ideal), 250, 500, 1000, 2000 for profile 'mpu6050', got 300");
  const std::string zero = kDrive + "gps:\n  pos_sigma_h_m: 0\n  gm_sigma_h_m: 0\n";
  expectError(zero, "pos_sigma_h_m", "key 'gps.pos_sigma_h_m': the fixes would report a zero sigma");
}

// Each fixture's first line is "# expect: LINE: message-prefix", written from the file's content.
TEST(ScenarioErrors, GivenTheBadScenarioFixtures_WhenLoadedFromDisk_ThenEachGivesItsMessageWithPathAndLine) {
  const fs::path dir = sourceDir() / "tests" / "data" / "bad_scenarios";
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    const std::string tag = "# expect: ";
    ASSERT_EQ(first.rfind(tag, 0), 0u) << entry.path();
    const std::string expected = entry.path().string() + ":" + first.substr(tag.size());
    std::string msg = "(loaded without error)";
    try {
      sim::loadScenario(entry.path().string());
    } catch (const sim::ScenarioError& e) {
      msg = e.what();
    }
    EXPECT_EQ(msg.rfind(expected, 0), 0u) << "expected: " << expected << "\n     got: " << msg;
    ++n;
  }
  EXPECT_GE(n, 8);
}

TEST(ScenarioErrors, GivenAMissingFile_WhenLoaded_ThenThePathIsNamed) {
  try {
    sim::loadScenario("/nonexistent/dir/x.yaml");
    FAIL() << "no error";
  } catch (const sim::ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/dir/x.yaml: cannot open", 0), 0u) << e.what();
  }
}

// ---- The library ----

TEST(ScenarioLibrary, GivenEveryFileInScenarios_WhenLoaded_ThenItLoadsAndOpensWithAComment) {
  const fs::path dir = sourceDir() / "scenarios";
  std::vector<std::string> stems;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first.rfind("# " + entry.path().stem().string() + ":", 0), 0u) << "first line: " << first;
    sim::Scenario sc;
    EXPECT_NO_THROW(sc = sim::loadScenario(entry.path().string()));
    EXPECT_EQ(sc.name, entry.path().stem().string());
    EXPECT_FALSE(sc.description.empty());
    stems.push_back(entry.path().stem().string());
  }
  for (const char* required : {"paper_drive", "urban_outages", "urban_outages_full_errors", "urban_outages_mpu6050", "highway", "figure_eight",
                               "static_1h", "tunnel_120s"}) {
    EXPECT_NE(std::find(stems.begin(), stems.end(), required), stems.end()) << required << ".yaml is missing";
  }
}

// Issue 3: paper_drive and urban_outages together under 2 minutes at ~1 us per IMU epoch per
// estimator; counted here without the second core, i.e. at most 120 s of single-core work.
TEST(ScenarioLibrary, GivenTheDefaultTrials_WhenPaperDriveAndUrbanOutagesAreCounted_ThenTheWorkFitsTwoMinutes) {
  double work = 0.0;
  for (const char* name : {"paper_drive", "urban_outages"}) {
    const sim::Scenario sc = sim::loadScenario((sourceDir() / "scenarios" / (std::string(name) + ".yaml")).string());
    const double epochs = sim::planDrive(sc).duration * sc.imu.rate_hz;
    work += epochs * static_cast<double>(sc.filter.estimators.size()) * sc.trials;
    EXPECT_GE(sc.trials, 100) << name << ": too few trials for Monte Carlo statistics";
  }
  EXPECT_LE(work * 1e-6, 120.0);
}

TEST(ScenarioLibrary, GivenPaperDrive_WhenItsSegmentsAreDriven_ThenItEndsAtThePapersEndPoint) {
  const sim::Scenario sc = sim::loadScenario((sourceDir() / "scenarios" / "paper_drive.yaml").string());
  // The paper, section 3.2: from (30.093283, 31.376692, 101.4 m) to (30.094885, 31.376750, 94.2 m).
  EXPECT_NEAR(sc.start.lat, 30.093283 * kDeg, 1e-9);
  EXPECT_NEAR(sc.start.lon, 31.376692 * kDeg, 1e-9);
  EXPECT_DOUBLE_EQ(sc.start.h, 101.4);
  const Eigen::Vector3d end_enu =
      nav::earth::enuOffset(sc.start.lat, sc.start.lon, sc.start.h, 30.094885 * kDeg, 31.376750 * kDeg, 94.2);
  EXPECT_DOUBLE_EQ(sc.imu.rate_hz, 50.0);  // the paper's 20 ms
  EXPECT_DOUBLE_EQ(sc.gps.rate_hz, 1.0);   // and 1 s
  // "Within a few metres": 3 m horizontally, 1 m vertically.
  const sim::DrivePlan plan = sim::planDrive(sc);
  EXPECT_LT((plan.end_enu - end_enu).head<2>().norm(), 3.0) << plan.end_enu.transpose() << " vs " << end_enu.transpose();
  EXPECT_LT(std::abs(plan.end_enu.z() - end_enu.z()), 1.0);
  // The truth generator's trajectory over the ellipsoid must end there too.
  const sim::Trajectory truth = sim::generateTruth(sc);
  const nav::NavState& last = truth.samples().back().state;
  const Eigen::Vector3d miss = nav::earth::enuOffset(30.094885 * kDeg, 31.376750 * kDeg, 94.2, last.lat, last.lon, last.h);
  EXPECT_LT(miss.head<2>().norm(), 3.0) << miss.transpose();
  EXPECT_LT(std::abs(miss.z()), 1.0) << miss.transpose();
}

// The plan validates outages against the drive's duration; it must time segments as the truth
// generator does.
TEST(ScenarioLibrary, GivenEveryLibraryFile_WhenPlanned_ThenSegmentTimesMatchTheTruthProfile) {
  for (const auto& entry : fs::directory_iterator(sourceDir() / "scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const sim::Scenario sc = sim::loadScenario(entry.path().string());
    const sim::DrivePlan plan = sim::planDrive(sc);
    const sim::detail::MotionProfile profile(sc);
    ASSERT_EQ(plan.segments.size(), profile.segmentSpans().size());
    for (std::size_t i = 0; i < plan.segments.size(); ++i) {
      EXPECT_NEAR(plan.segments[i].t_start, profile.segmentSpans()[i].t0, 1e-6) << "segment " << i;
      EXPECT_NEAR(plan.segments[i].t_end, profile.segmentSpans()[i].t1, 1e-6) << "segment " << i;
      EXPECT_NEAR(plan.segments[i].speed_end, profile.at(profile.segmentSpans()[i].t1).speed, 1e-9) << "segment " << i;
    }
    EXPECT_NEAR(plan.duration, profile.endTime(), 1e-6);
  }
}

// ---- Units, defaults, profiles ----

TEST(ScenarioUnits, GivenUnitSuffixedKeys_WhenLoaded_ThenValuesAreSi) {
  const sim::Scenario sc = load(kDrive + R"(start: {lat_deg: 45, lon_deg: -90, h_m: 12, azimuth_deg: 90}
imu:
  gyro_gm_sigma_dph: 10
  accel_vrw_ug_rthz: 400
  accel_turn_on_mg: [1, 2, 3]
  gyro_g_sensitivity_dps_per_g: 0.1
  mounting_rpy_deg: [0, 0, 180]
gps:
  latency_s: 0.25
filter:
  azimuth: given
  azimuth_sigma_deg: 2
  p0_gyro_bias_dph: 36
)");
  EXPECT_NEAR(sc.imu.errors.gyro_gm_sigma.x(), 4.848137e-5, 1e-11);  // 10 deg/h
  EXPECT_NEAR(sc.imu.errors.accel_vrw.y(), 400e-6 * kG0, 1e-15);
  EXPECT_NEAR(sc.imu.errors.accel_turn_on.z(), 3e-3 * kG0, 1e-15);
  EXPECT_NEAR(sc.imu.errors.gyro_g_sensitivity, 0.1 * kDeg / kG0, 1e-15);
  EXPECT_NEAR(sc.imu.mounting_rpy.z(), std::numbers::pi, 1e-15);
  EXPECT_NEAR(sc.start.lat, std::numbers::pi / 4, 1e-15);
  EXPECT_NEAR(sc.start.lon, -std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(sc.start.azimuth, std::numbers::pi / 2, 1e-15);
  EXPECT_DOUBLE_EQ(sc.gps.latency, 0.25);
  EXPECT_TRUE(sc.filter.azimuth_given);
  EXPECT_NEAR(sc.filter.azimuth_sigma, 2 * kDeg, 1e-15);
  ASSERT_TRUE(sc.filter.p0_gyro_bias.has_value());
  EXPECT_NEAR(sc.filter.p0_gyro_bias->x(), 1e-2 * kDeg, 1e-15);  // 36 deg/h = 0.01 deg/s

  const sim::Scenario seg = load(R"(segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1, jerk_time_s: 0.5}
  - turn: {angle_deg: -90, rate_dps: 10}
  - climb: {grade_pct: -4, duration_s: 10}
)");
  EXPECT_NEAR(seg.segments[1].turn_angle, -std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(seg.segments[1].turn_rate, 10 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(seg.segments[2].grade, -0.04);
  EXPECT_DOUBLE_EQ(seg.segments[0].jerk_time, 0.5);
  EXPECT_DOUBLE_EQ(seg.segments[1].jerk_time, 1.0);
  EXPECT_EQ(seg.segments[2].yaml_line, 4);
}

TEST(ScenarioUnits, GivenOneQuantityInDifferentUnits_WhenLoaded_ThenTheSiValuesAgree) {
  // 0.005 deg/s/sqrt(Hz) is 0.3 deg/sqrt(h); 0.2 % is 2000 ppm; 400 ug/sqrt(Hz) is 400e-6 * 9.80665 * 60
  // = 0.2353596 m/s/sqrt(h).
  const sim::Scenario a = load(kDrive + "imu:\n  gyro_arw_dps_rthz: 0.005\n  gyro_scale_factor_pct: 0.2\n  accel_vrw_ug_rthz: 400\n");
  const sim::Scenario b = load(kDrive + "imu:\n  gyro_arw_deg_rth: 0.3\n  gyro_scale_factor_ppm: 2000\n  accel_vrw_mps_rth: 0.2353596\n");
  EXPECT_NEAR(a.imu.errors.gyro_arw.x(), b.imu.errors.gyro_arw.x(), 1e-15);
  EXPECT_NEAR(a.imu.errors.gyro_scale_sigma.y(), b.imu.errors.gyro_scale_sigma.y(), 1e-15);
  EXPECT_NEAR(a.imu.errors.accel_vrw.z(), b.imu.errors.accel_vrw.z(), 1e-9);
}

// A bias instability B becomes the Gauss-Markov sigma whose Allan-deviation peak equals the
// flicker floor 0.664 B. The peak is found here from the closed-form Allan variance of a GM process,
// sigma_A^2(T) = (2 sigma^2 tau / T) [1 - tau/(2T) (3 - 4 e^{-T/tau} + e^{-2T/tau})].
TEST(ScenarioUnits, GivenABiasInstability_WhenLoaded_ThenItIsTheAllanMatchedGaussMarkovSigma) {
  double peak = 0.0;
  for (double x = 0.01; x < 20.0; x += 1e-4) {  // x = T / tau, sigma = tau = 1
    peak = std::max(peak, std::sqrt(2.0 / x * (1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x))));
  }
  const double factor = std::sqrt(2.0 * std::log(2.0) / std::numbers::pi) / peak;
  const sim::Scenario sc = load(kDrive + "imu:\n  gyro_bias_instability_dph: 10\n  accel_bias_instability_ug: 50\n");
  EXPECT_NEAR(sc.imu.errors.gyro_gm_sigma.x() / (10 * kDeg / 3600), factor, 1e-3);
  EXPECT_NEAR(sc.imu.errors.accel_gm_sigma.x() / (50e-6 * kG0), factor, 1e-3);
}

TEST(ScenarioDefaults, GivenAFileWithOnlySegments_WhenLoaded_ThenThePapersAndNeo6DefaultsApply) {
  const sim::Scenario sc = load(kDrive);
  EXPECT_EQ(sc.name, "test");
  EXPECT_NEAR(sc.start.lat, 30.093283 * kDeg, 1e-9);
  EXPECT_NEAR(sc.start.lon, 31.376692 * kDeg, 1e-9);
  EXPECT_DOUBLE_EQ(sc.start.h, 101.4);
  EXPECT_DOUBLE_EQ(sc.imu.rate_hz, 50.0);
  EXPECT_EQ(sc.imu.profile, "mpu6050");
  EXPECT_EQ(sc.imu.errors.gyro_arw, sim::imuProfile("mpu6050").gyro_arw);
  EXPECT_EQ(sc.imu.errors.gyro_turn_on, sim::imuProfile("mpu6050").gyro_turn_on);
  EXPECT_DOUBLE_EQ(sc.gps.rate_hz, 1.0);
  // NEO-6: 2.5 m CEP horizontal; CEP = 1.1774 sigma for a circular Gaussian. Velocity 0.1 m/s.
  EXPECT_NEAR(1.1774 * std::hypot(sc.gps.pos_sigma_h, sc.gps.gm_sigma_h), 2.5, 0.025);
  EXPECT_GT(sc.gps.gm_sigma_h, sc.gps.pos_sigma_h);  // "time-correlated ..., not white"
  EXPECT_DOUBLE_EQ(sc.gps.vel_sigma, 0.1);
}

TEST(ImuProfiles, GivenMpu6050Raw_ThenItCarriesTheDatasheetOffsetsAndTolerances) {
  const sim::ImuErrors e = sim::imuProfile("mpu6050_raw");
  EXPECT_NEAR(e.gyro_turn_on.x(), 20 * kDeg, 1e-12);                 // initial ZRO +-20 deg/s
  EXPECT_NEAR(e.accel_turn_on.x(), 50e-3 * kG0, 1e-12);              // zero-g +-50 mg x, y
  EXPECT_NEAR(e.accel_turn_on.z(), 80e-3 * kG0, 1e-12);              // +-80 mg z
  EXPECT_NEAR(e.gyro_scale_sigma.x(), 0.03, 1e-12);                  // +-3 %
  EXPECT_NEAR(e.gyro_misalign_sigma, 0.02, 1e-12);                   // cross-axis +-2 %
  EXPECT_NEAR(e.gyro_g_sensitivity, 0.1 * kDeg / kG0, 1e-12);        // 0.1 deg/s/g
  EXPECT_NEAR(e.gyro_arw.x(), 0.005 * kDeg, 1e-12);                  // 0.005 deg/s/sqrt(Hz)
  EXPECT_NEAR(e.accel_vrw.x(), 400e-6 * kG0, 1e-12);                 // 400 ug/sqrt(Hz)
  EXPECT_NEAR(e.gyro_lsb, kDeg / 131.0, 1e-15);                      // +-250 deg/s: 131 LSB/(deg/s)
  EXPECT_NEAR(e.accel_lsb, kG0 / 16384.0, 1e-15);                    // +-2 g: 16384 LSB/g
  EXPECT_NEAR(e.gyro_full_scale, 250 * kDeg, 1e-12);
  EXPECT_NEAR(e.accel_full_scale, 2 * kG0, 1e-12);
}

TEST(ImuProfiles, GivenTheCalibratedMpu6050_ThenEachResidualIsBelowTheRawSensorsAndTheNoiseIsUnchanged) {
  const sim::ImuErrors cal = sim::imuProfile("mpu6050"), raw = sim::imuProfile("mpu6050_raw");
  EXPECT_TRUE((cal.gyro_turn_on.array() < raw.gyro_turn_on.array()).all());
  EXPECT_TRUE((cal.accel_turn_on.array() < raw.accel_turn_on.array()).all());
  EXPECT_TRUE((cal.gyro_scale_sigma.array() < raw.gyro_scale_sigma.array()).all());
  EXPECT_TRUE((cal.accel_scale_sigma.array() < raw.accel_scale_sigma.array()).all());
  EXPECT_LT(cal.gyro_misalign_sigma, raw.gyro_misalign_sigma);
  EXPECT_LT(cal.accel_misalign_sigma, raw.accel_misalign_sigma);
  EXPECT_EQ(cal.gyro_arw, raw.gyro_arw);
  EXPECT_EQ(cal.accel_vrw, raw.accel_vrw);
  // The grades are ordered: navigation < tactical < calibrated MEMS in bias and noise.
  const sim::ImuErrors tac = sim::imuProfile("tactical"), nav = sim::imuProfile("navigation");
  EXPECT_LT(nav.gyro_turn_on.x(), tac.gyro_turn_on.x());
  EXPECT_LT(tac.gyro_turn_on.x(), cal.gyro_turn_on.x());
  EXPECT_LT(nav.gyro_arw.x(), tac.gyro_arw.x());
  EXPECT_LT(tac.gyro_arw.x(), cal.gyro_arw.x());
  // Issue 3's figures: tactical ~1 deg/h, 0.1 deg/sqrt(h), ~1 mg; navigation ~0.01 deg/h.
  EXPECT_NEAR(tac.gyro_turn_on.x(), 1.0 * kDeg / 3600, 1e-12);
  EXPECT_NEAR(tac.gyro_arw.x(), 0.1 * kDeg / 60, 1e-12);
  EXPECT_NEAR(tac.accel_turn_on.x(), 1e-3 * kG0, 1e-12);
  EXPECT_NEAR(nav.gyro_turn_on.x(), 0.01 * kDeg / 3600, 1e-12);
  EXPECT_THROW(sim::imuProfile("mpu9250"), std::invalid_argument);
}

TEST(ImuProfiles, GivenOverridesOfAProfile_WhenLoaded_ThenOnlyTheOverriddenFieldsChange) {
  const sim::Scenario sc = load(kDrive + R"(imu:
  profile: tactical
  gyro_turn_on_dph: [1, 2, 3]
  accel_gm_tau_s: 500
)");
  const sim::ImuErrors base = sim::imuProfile("tactical");
  EXPECT_EQ(sc.imu.profile, "tactical");
  EXPECT_NEAR(sc.imu.errors.gyro_turn_on.y(), 2 * kDeg / 3600, 1e-15);
  EXPECT_NEAR(sc.imu.errors.gyro_turn_on.z(), 3 * kDeg / 3600, 1e-15);
  EXPECT_EQ(sc.imu.errors.accel_gm_tau, Eigen::Vector3d::Constant(500.0));  // a scalar sets all axes
  EXPECT_EQ(sc.imu.errors.gyro_arw, base.gyro_arw);
  EXPECT_EQ(sc.imu.errors.accel_turn_on, base.accel_turn_on);
  EXPECT_EQ(sc.imu.errors.gyro_gm_tau, base.gyro_gm_tau);
  EXPECT_DOUBLE_EQ(sc.imu.errors.gyro_misalign_sigma, base.gyro_misalign_sigma);

  // MPU-6050 range selection sets the datasheet LSB; an explicit LSB wins; 0 means ideal.
  const sim::Scenario fs = load(kDrive + "imu:\n  gyro_full_scale_dps: 1000\n  accel_full_scale_g: 8\n");
  EXPECT_NEAR(fs.imu.errors.gyro_full_scale, 1000 * kDeg, 1e-12);
  EXPECT_NEAR(fs.imu.errors.gyro_lsb, kDeg / 32.8, 1e-15);
  EXPECT_NEAR(fs.imu.errors.accel_full_scale, 8 * kG0, 1e-12);
  EXPECT_NEAR(fs.imu.errors.accel_lsb, kG0 / 4096, 1e-15);
  const sim::Scenario lsb = load(kDrive + "imu:\n  gyro_full_scale_dps: 1000\n  gyro_lsb_dps: 0.01\n");
  EXPECT_NEAR(lsb.imu.errors.gyro_lsb, 0.01 * kDeg, 1e-15);
  const sim::Scenario ideal = load(kDrive + "imu:\n  gyro_full_scale_dps: 0\n");
  EXPECT_EQ(ideal.imu.errors.gyro_full_scale, 0.0);
  EXPECT_EQ(ideal.imu.errors.gyro_lsb, 0.0);
  // Other profiles take any range and keep their own (no) quantisation.
  const sim::Scenario tac = load(kDrive + "imu:\n  profile: tactical\n  gyro_full_scale_dps: 450\n");
  EXPECT_NEAR(tac.imu.errors.gyro_full_scale, 450 * kDeg, 1e-12);
  EXPECT_EQ(tac.imu.errors.gyro_lsb, 0.0);
}

TEST(ScenarioFilter, GivenFilterKeys_WhenLoaded_ThenEverySettingIsSet) {
  const sim::Scenario sc = load(kDrive + R"(filter:
  estimators: [ekf9_paper, ins_only]
  gyro_arw_deg_rth: 0.3
  accel_gm_sigma_mg: 2
  accel_gm_tau_s: 100
  q_scale_attitude: 2
  q_scale_velocity: 3
  q_scale_gyro: 4
  q_scale_accel: 5
  r_scale_position: 6
  r_scale_velocity: 7
  gate_probability: 0.999
  alignment_speed_mps: 3
  output_rate_hz: 10
  p0_att_deg: [1, 1, 5]
  covariance_decimation: 5
)");
  const sim::FilterSettings& f = sc.filter;
  EXPECT_EQ(f.estimators, (std::vector<std::string>{"ekf9_paper", "ins_only"}));
  ASSERT_TRUE(f.gyro_arw && f.accel_gm_sigma && f.accel_gm_tau);
  EXPECT_NEAR(f.gyro_arw->x(), 0.005 * kDeg, 1e-15);
  EXPECT_NEAR(f.accel_gm_sigma->x(), 2e-3 * kG0, 1e-15);
  EXPECT_FALSE(f.gyro_gm_sigma.has_value());  // unset: the harness copies the IMU truth
  EXPECT_DOUBLE_EQ(f.q_scale_attitude, 2);
  EXPECT_DOUBLE_EQ(f.q_scale_velocity, 3);
  EXPECT_DOUBLE_EQ(f.q_scale_gyro, 4);
  EXPECT_DOUBLE_EQ(f.q_scale_accel, 5);
  EXPECT_DOUBLE_EQ(f.r_scale_position, 6);
  EXPECT_DOUBLE_EQ(f.r_scale_velocity, 7);
  EXPECT_DOUBLE_EQ(f.gate_probability, 0.999);
  EXPECT_DOUBLE_EQ(f.alignment_speed, 3);
  EXPECT_FALSE(f.azimuth_given);
  EXPECT_DOUBLE_EQ(f.output_rate_hz, 10);
  ASSERT_TRUE(f.p0_att.has_value());
  EXPECT_NEAR(f.p0_att->z(), 5 * kDeg, 1e-15);
  EXPECT_EQ(f.covariance_decimation, 5);
}

// `insmc replay` reuses the section readers: the same keys, its own file name in messages.
TEST(ScenarioFilter, GivenASectionOfAnotherConfigFile_WhenParsedAlone_ThenTheSameKeysAndMessagesApply) {
  const YAML::Node node = YAML::Load("estimators: [ekf15_full]\nq_scale_gyro: 2\nbogus: 1\n");
  try {
    sim::parseFilterSettings(node, "replay.yaml", "filter");
    FAIL() << "no error";
  } catch (const sim::ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("replay.yaml:3: key 'filter.bogus': unknown key", 0), 0u) << e.what();
  }
  const sim::FilterSettings f = sim::parseFilterSettings(YAML::Load("estimators: [ekf15_full]\nq_scale_gyro: 2\n"), "replay.yaml");
  EXPECT_EQ(f.estimators, std::vector<std::string>{"ekf15_full"});
  EXPECT_DOUBLE_EQ(f.q_scale_gyro, 2.0);
  const sim::ImuConfig imu = sim::parseImuConfig(YAML::Load("profile: navigation\nrate_hz: 200\n"), "replay.yaml");
  EXPECT_EQ(imu.profile, "navigation");
  EXPECT_DOUBLE_EQ(imu.rate_hz, 200.0);
  EXPECT_EQ(imu.errors.gyro_turn_on, sim::imuProfile("navigation").gyro_turn_on);
}

// Every ImuErrors field can be overridden from the file (the navigation profile starts every
// field at a different value from the ones set here).
TEST(ImuProfiles, GivenAnOverrideKeyForEachImuErrorsField_WhenLoaded_ThenThatFieldTakesTheSiValue) {
  using E = sim::ImuErrors;
  struct Case {
    const char* key;
    double value;
    double (*field)(const E&);
    double si;
  };
  const double dph = kDeg / 3600;
  const Case cases[] = {
      {"gyro_arw_rad_rts", 1e-4, [](const E& e) { return e.gyro_arw.x(); }, 1e-4},
      {"accel_vrw_mps2_rthz", 1e-3, [](const E& e) { return e.accel_vrw.y(); }, 1e-3},
      {"gyro_turn_on_dps", 0.5, [](const E& e) { return e.gyro_turn_on.z(); }, 0.5 * kDeg},
      {"accel_turn_on_ug", 300, [](const E& e) { return e.accel_turn_on.x(); }, 300e-6 * kG0},
      {"gyro_gm_sigma_dps", 0.01, [](const E& e) { return e.gyro_gm_sigma.y(); }, 0.01 * kDeg},
      {"gyro_gm_tau_h", 2, [](const E& e) { return e.gyro_gm_tau.z(); }, 7200},
      {"accel_gm_sigma_ug", 70, [](const E& e) { return e.accel_gm_sigma.x(); }, 70e-6 * kG0},
      {"accel_gm_tau_s", 250, [](const E& e) { return e.accel_gm_tau.y(); }, 250},
      {"gyro_rrw_dph_rth", 6, [](const E& e) { return e.gyro_rrw.x(); }, 6 * dph / 60},
      {"accel_rrw_mg_rth", 0.6, [](const E& e) { return e.accel_rrw.z(); }, 0.6e-3 * kG0 / 60},
      {"gyro_scale_factor_pct", 0.5, [](const E& e) { return e.gyro_scale_sigma.x(); }, 5e-3},
      {"accel_scale_factor_ppm", 700, [](const E& e) { return e.accel_scale_sigma.z(); }, 7e-4},
      {"gyro_misalignment_deg", 0.1, [](const E& e) { return e.gyro_misalign_sigma; }, 0.1 * kDeg},
      {"accel_cross_axis_pct", 1.5, [](const E& e) { return e.accel_misalign_sigma; }, 0.015},
      {"gyro_g_sensitivity_dph_per_g", 36, [](const E& e) { return e.gyro_g_sensitivity; }, 36 * dph / kG0},
      {"gyro_full_scale_dps", 400, [](const E& e) { return e.gyro_full_scale; }, 400 * kDeg},
      {"accel_full_scale_g", 10, [](const E& e) { return e.accel_full_scale; }, 10 * kG0},
      {"gyro_lsb_dps", 0.02, [](const E& e) { return e.gyro_lsb; }, 0.02 * kDeg},
      {"accel_lsb_ug", 500, [](const E& e) { return e.accel_lsb; }, 500e-6 * kG0},
  };
  const E base = sim::imuProfile("navigation");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.key);
    ASSERT_NE(c.field(base), c.si);
    std::ostringstream text;
    text << kDrive << "imu:\n  profile: navigation\n  " << c.key << ": " << c.value << "\n";
    const sim::Scenario sc = load(text.str());
    EXPECT_NEAR(c.field(sc.imu.errors), c.si, 1e-12 * std::abs(c.si));
  }
}

TEST(ScenarioFilter, GivenAnUnknownAzimuth_WhenLoaded_ThenItIsGivenWithTheUniformsSigma) {
  const sim::Scenario sc = sim::loadScenarioFromString(kDrive + "filter:\n  azimuth: unknown\n", "unknown.yaml");
  EXPECT_TRUE(sc.filter.azimuth_given);
  EXPECT_TRUE(sc.filter.azimuth_unknown);
  EXPECT_NEAR(sc.filter.azimuth_sigma, 2.0 * std::numbers::pi / std::sqrt(12.0), 1e-15);
}

// ---- The wheel odometer ----

TEST(ScenarioErrors, GivenAnOdometerRateThatDoesNotDivideTheImuRate_WhenLoaded_ThenTheRateLineIsNamed) {
  const std::string text = kDrive + "imu: {rate_hz: 100}\nodometer:\n  pulses_per_rev: 96\n  rate_hz: 30\n";
  expectError(text, "rate_hz: 30", "key 'odometer.rate_hz': must divide imu.rate_hz (100 Hz)");
}

TEST(ScenarioErrors, GivenAnOdometerEstimatorWithoutAnOdometer_WhenLoaded_ThenTheEstimatorsLineIsNamed) {
  const std::string text = kDrive + "filter:\n  estimators: [ekf15_full, ekf16_odo_nhc]\n";
  expectError(text, "[ekf15_full", "key 'filter.estimators': 'ekf16_odo_nhc' reads the wheel odometer, but the scenario has no odometer: block");
}

TEST(ScenarioFile, GivenAnOdometerBlock_WhenLoaded_ThenItsValuesAreInSiAndTheFilterRuleTakesThem) {
  const sim::Scenario sc = load(kDrive + R"(odometer:
  rate_hz: 10
  wheel_radius_m: 0.3
  pulses_per_rev: 48
  scale_factor_sigma_pct: 0.5
  speed_noise_mps: 0.05
  dropout_probability: 0.02
filter:
  estimators: [ekf16_odo_nhc]
  odometer: {scale_sigma_pct: 1}
)");
  EXPECT_TRUE(sc.odometer.present);
  EXPECT_DOUBLE_EQ(sc.odometer.scale_sigma, 0.005);
  EXPECT_NEAR(sc.odometer.quantum(), 2.0 * 3.14159265358979 * 0.3 / 48.0, 1e-12);
  EXPECT_EQ(sim::estimatorLayout("ekf16_odo_nhc"), nav::state::kOdo);
  nav::FilterConfig c = sim::filterConfigOf(sc, nav::ErrorModel::kFull, sim::DriveMotion{});
  sim::applyEstimatorOptions("ekf16_odo_nhc", c);
  EXPECT_TRUE(c.odometer.on);
  EXPECT_TRUE(c.nhc.on);
  EXPECT_DOUBLE_EQ(c.odometer.scale_sigma, 0.01);  // the filter key replaces the truth's
  EXPECT_DOUBLE_EQ(c.odometer.sigma_speed, 0.05);
  EXPECT_DOUBLE_EQ(c.odometer.quantum, sc.odometer.quantum());
  EXPECT_DOUBLE_EQ(c.odometer.nominal_interval, 0.1);
}
