// The replay log readers, each format parsed from a small inline sample that includes malformed
// lines, and their time handling (duplicate, backwards, gap) reported with the line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "replay/gnss_log.hpp"
#include "replay/imu_log.hpp"
#include "replay/reference_log.hpp"
#include "replay/replay_config.hpp"
#include "sim/scenario_io.hpp"

namespace {

using replay::LineReader;
using replay::LogIssues;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG = 9.80665;
// Parsed text must reproduce the written decimal to double rounding.
constexpr double kTight = 1e-12;

std::vector<replay::ImuRecord> readImu(const std::string& text, const replay::ImuLogFormat& f, LogIssues& issues) {
  replay::ImuLogReader r(LineReader(text, "imu.csv"), f, issues);
  std::vector<replay::ImuRecord> out;
  replay::ImuRecord rec;
  while (r.next(rec)) out.push_back(rec);
  return out;
}

std::vector<replay::GnssRecord> readGnss(const std::string& text, const replay::GnssLogFormat& f, LogIssues& issues) {
  replay::GnssLogReader r(LineReader(text, "gnss.log"), f, issues);
  std::vector<replay::GnssRecord> out;
  replay::GnssRecord rec;
  while (r.next(rec)) out.push_back(rec);
  return out;
}

// NMEA checksum: XOR of the characters between '$' and '*'.
std::string nmea(const std::string& body) {
  unsigned x = 0;
  for (char c : body) x ^= static_cast<unsigned char>(c);
  char cs[8];
  std::snprintf(cs, sizeof cs, "*%02X", x);
  return "$" + body + cs + "\r\n";
}

TEST(ImuLogCsv, GivenGAndRadPerSecondWithBadLinesWhenReadThenValuesInSiAndEveryProblemReportedWithItsLine) {
  // Given: a header line, a duplicate, a backwards time, a non-number, a short line, a comment
  // and a gap of 8 nominal intervals.
  const std::string text =
      "time,ax,ay,az,gx,gy,gz\n"    // 1
      "1.00,0,0,1,0.1,0.2,0.3\n"    // 2
      "1.01,0,0,1,0.1,0.2,0.3\n"    // 3
      "1.01,0,0,1,0.1,0.2,0.3\n"    // 4 duplicate
      "1.005,0,0,1,0.1,0.2,0.3\n"   // 5 backwards
      "1.02,0,abc,1,0.1,0.2,0.3\n"  // 6 not a number
      "1.02,0,0\n"                  // 7 too few fields
      "# a comment\n"               // 8
      "1.02,0.5,0,1,0.1,0.2,0.3\r\n"  // 9 (CRLF)
      "1.10,0,0,1,0.1,0.2,0.3";     // 10 gap, no final newline
  replay::ImuLogFormat f;
  f.header_lines = 1;
  f.accel_unit = replay::AccelUnit::kG;
  f.gyro_unit = replay::GyroUnit::kRadPerS;
  LogIssues issues;
  // When
  const auto recs = readImu(text, f, issues);
  // Then: the four good records, in SI, with their intervals and lines.
  ASSERT_EQ(recs.size(), 4u);
  EXPECT_EQ(recs[0].line, 2u);
  EXPECT_EQ(recs[0].dt, 0.0);
  EXPECT_NEAR(recs[1].dt, 0.01, kTight);
  EXPECT_EQ(recs[2].line, 9u);
  EXPECT_NEAR(recs[2].accel.x(), 0.5 * kG, kTight);
  EXPECT_NEAR(recs[2].accel.z(), kG, kTight);
  EXPECT_NEAR(recs[2].gyro.z(), 0.3, kTight);
  EXPECT_NEAR(recs[3].dt, 0.08, kTight);
  EXPECT_EQ(issues.count(), 5u);
  EXPECT_EQ(issues.count("duplicate_time"), 1u);
  EXPECT_EQ(issues.count("backwards_time"), 1u);
  EXPECT_EQ(issues.count("malformed"), 2u);
  EXPECT_EQ(issues.count("gap"), 1u);
  ASSERT_EQ(issues.first().size(), 5u);
  EXPECT_EQ(issues.first()[0].line, 4u);
  EXPECT_EQ(issues.first()[1].line, 5u);
  EXPECT_EQ(issues.first()[2].line, 6u);
  EXPECT_EQ(issues.first()[3].line, 7u);
  EXPECT_EQ(issues.first()[4].line, 10u);
  EXPECT_NE(issues.summary().find("imu.csv:4:"), std::string::npos);
}

TEST(ImuLogCsv, GivenRawMpu6050CountsWhenReadThenTheDatasheetSensitivityOfTheFullScaleApplies) {
  // Given: PS-MPU-6000A-00 sensitivities: 16384 LSB/g and 131 LSB/(deg/s) at +-2 g / +-250 deg/s;
  // 2048 LSB/g and 16.4 LSB/(deg/s) at +-16 g / +-2000 deg/s. Whitespace columns, time in ms.
  replay::ImuLogFormat f;
  f.delimiter = "whitespace";
  f.time_scale = replay::timeScaleFromName("ms");
  f.accel_unit = replay::AccelUnit::kCounts;
  f.gyro_unit = replay::GyroUnit::kCounts;
  LogIssues issues;
  const auto a = readImu("1000  16384 0 -8192   131 0 -262\n", f, issues);
  f.accel_full_scale_g = 16;
  f.gyro_full_scale_dps = 2000;
  const auto b = readImu("2000\t2048 0 0 16.4 0 0\n", f, issues);
  // Then
  ASSERT_EQ(a.size(), 1u);
  EXPECT_NEAR(a[0].t, 1.0, kTight);
  EXPECT_NEAR(a[0].accel.x(), kG, kTight);
  EXPECT_NEAR(a[0].accel.z(), -0.5 * kG, kTight);
  EXPECT_NEAR(a[0].gyro.x(), 1.0 * kDeg, kTight);
  EXPECT_NEAR(a[0].gyro.z(), -2.0 * kDeg, kTight);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR(b[0].accel.x(), kG, kTight);
  EXPECT_NEAR(b[0].gyro.x(), 1.0 * kDeg, kTight);
  EXPECT_EQ(issues.count(), 0u);
}

TEST(ImuLogFormat, GivenAFullScaleTheMpu6050DoesNotHaveWhenValidatedThenItIsRefusedNamingTheField) {
  replay::ImuLogFormat f;
  f.accel_unit = replay::AccelUnit::kCounts;
  f.accel_full_scale_g = 3;
  try {
    replay::validateImuLogFormat(f);
    FAIL() << "accepted a +-3 g full scale";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("accel_full_scale_g"), std::string::npos) << e.what();
  }
  EXPECT_THROW(replay::gyroUnitFromName("rpm"), std::invalid_argument);
}

TEST(ImuLogFormat, GivenAYamlMappingWithABadUnitWhenReadThenTheErrorNamesFileLineAndKey) {
  const YAML::Node n = YAML::Load("format: csv\ncolumns: {time: 0, accel: [1, 2, 3], gyro: [4, 5, 6]}\naccel_unit: furlongs\n");
  sim::yamlio::MapReader m(n, "cfg.yaml", "imu_log", 1);
  try {
    replay::readImuLogFormat(m);
    FAIL() << "accepted accel_unit: furlongs";
  } catch (const sim::ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cfg.yaml:3:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("imu_log.accel_unit"), std::string::npos) << msg;
  }
}

TEST(ImuLogI2nav, GivenIncrementLinesWhenReadThenTheFirstSetsTheOriginAndRatesAreIncrementsOverDt) {
  const std::string text =
      "100.000 0.001 0.002 0.003 0.01 0.02 0.098\n"
      "100.010 0.001 -0.002 0.003 0.01 0.02 0.098\n"
      "100.020 0.001 0.002\n"  // malformed
      "100.020 0.002 0.002 0.003 0.01 0.02 0.098\n";
  replay::ImuLogFormat f;
  f.type = replay::ImuLogType::kI2nav;
  LogIssues issues;
  const auto recs = readImu(text, f, issues);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_TRUE(recs[0].increments);
  EXPECT_NEAR(recs[0].dt, 0.01, kTight);
  EXPECT_NEAR(recs[0].gyro.y(), -0.002, kTight);
  EXPECT_NEAR(recs[0].omega_ib_s().y(), -0.2, 1e-9);
  EXPECT_NEAR(recs[1].f_ib_s().z(), 9.8, 1e-9);
  EXPECT_EQ(issues.count("malformed"), 1u);
  // The body increment with a mounting: R_bs = diag(-1, -1, 1) (yaw 180 deg).
  const nav::ImuIncrement inc = replay::toIncrement(recs[0], Eigen::Vector3d(-1, -1, 1).asDiagonal());
  EXPECT_NEAR(inc.dtheta_b.y(), 0.002, kTight);
}

TEST(GnssLogRtklib, GivenCalendarAndWeekTowLinesWhenReadThenTimesPositionsVelocitiesAndSigmasMatch) {
  const std::string text =
      "% program   : RTKLIB\n"
      "%  GPST latitude(deg) longitude(deg) height(m) Q ns sdn(m) sde(m) sdu(m) sdne sdeu sdun age ratio vn ve vu\n"
      "2025/08/28 17:30:39.749 40.0966916 -105.1471665 1601.4350000 1 25 0.0098 0.0097 0.0100 0 0 0 0 0 "
      "0.0010 -0.0020 0.0270 0.0494 0.0493 0.0492 0 0 0\n"
      "2025/08/28 17:30:39.749 40.0966916 -105.1471665 1601.4350000 1 25 0.01 0.01 0.01 0 0 0 0 0\n"  // duplicate
      "2025/08/28 17:30:39.999 40.09 abc 1601.4 1 25 0.01 0.01 0.01 0 0 0 0 0\n"                   // bad lon
      "2381 408640.000 40.0966917 -105.1471664 1601.5 2 20 0.02 0.03 0.04 0 0 0 1.0 0\n";          // week/tow, no velocity
  replay::GnssLogFormat f;
  LogIssues issues;
  const auto recs = readGnss(text, f, issues);
  ASSERT_EQ(recs.size(), 2u);
  // 2025-08-28 17:30:39.749 counted as seconds since 1970 without leap seconds (the IMU log's scale).
  EXPECT_NEAR(recs[0].fix.t, 1756402239.749, 1e-6);
  EXPECT_NEAR(recs[0].fix.lat, 40.0966916 * kDeg, kTight);
  EXPECT_NEAR(recs[0].fix.lon, -105.1471665 * kDeg, kTight);
  EXPECT_TRUE(recs[0].fix.has_velocity);
  EXPECT_NEAR(recs[0].fix.v_l.x(), -0.0020, kTight);  // ve
  EXPECT_NEAR(recs[0].fix.v_l.y(), 0.0010, kTight);   // vn
  EXPECT_NEAR(recs[0].fix.pos_std_enu.x(), 0.0097, kTight);  // sde
  EXPECT_NEAR(recs[0].fix.pos_std_enu.y(), 0.0098, kTight);  // sdn
  EXPECT_NEAR(recs[0].fix.vel_std_enu.x(), 0.0493, kTight);
  EXPECT_EQ(recs[0].quality, 1);
  // GPS week 2381, tow 408640 s = 2025-08-28 17:30:40 GPST.
  EXPECT_NEAR(recs[1].fix.t, 1756402240.0, 1e-6);
  EXPECT_FALSE(recs[1].fix.has_velocity);
  EXPECT_EQ(recs[1].quality, 2);
  EXPECT_EQ(recs[1].line, 6u);
  EXPECT_EQ(issues.count("duplicate_time"), 1u);
  EXPECT_EQ(issues.count("malformed"), 1u);
  EXPECT_EQ(issues.first()[1].line, 5u);
}

TEST(GnssLogNmea, GivenGgaWithRmcOrVtgWhenReadThenOneFixPerEpochWithEllipsoidalHeightVelocityAndGpsTime) {
  const std::string text =
      nmea("GPGGA,173040.00,4005.80150,N,10508.82999,W,4,12,0.9,1580.0,M,21.4,M,,") +
      nmea("GPRMC,173040.00,A,4005.80150,N,10508.82999,W,2.0,90.0,280825,,,A") +
      nmea("GPGSV,3,1,12,01,40,083,46") +
      nmea("GPGGA,173041.00,4005.80160,N,10508.82999,W,1,12,1.5,1580.0,M,21.4,M,,") +
      nmea("GPVTG,180.0,T,,M,1.0,N,1.852,K,A") +
      "$GPGGA,173042.00,4005.80170,N,10508.82999,W,1,12,1.5,1580.0,M,21.4,M,,*00\r\n" +  // bad checksum
      nmea("GPGGA,173043.00,,,,,0,0,,,M,,M,,");                                          // no fix
  replay::GnssLogFormat f;
  f.type = replay::GnssLogType::kNmea;
  LogIssues issues;
  const auto recs = readGnss(text, f, issues);
  ASSERT_EQ(recs.size(), 2u);
  const double day = replay::daysFromCivilSeconds(2025, 8, 28);
  EXPECT_NEAR(recs[0].fix.t, day + 17 * 3600 + 30 * 60 + 40 + 18, 1e-6);  // UTC + 18 leap seconds = GPST
  EXPECT_NEAR(recs[1].fix.t, recs[0].fix.t + 1.0, 1e-6);
  EXPECT_NEAR(recs[0].fix.lat, (40.0 + 5.80150 / 60.0) * kDeg, kTight);
  EXPECT_NEAR(recs[0].fix.lon, -(105.0 + 8.82999 / 60.0) * kDeg, kTight);
  EXPECT_NEAR(recs[0].fix.h, 1601.4, 1e-9);  // above the geoid + geoid separation
  EXPECT_EQ(recs[0].quality, 4);
  EXPECT_NEAR(recs[0].hdop, 0.9, kTight);
  EXPECT_TRUE(recs[0].fix.has_velocity);
  EXPECT_NEAR(recs[0].fix.v_l.x(), 2.0 * 1852.0 / 3600.0, 1e-9);  // 2 kn east
  EXPECT_NEAR(recs[0].fix.v_l.y(), 0.0, 1e-9);
  EXPECT_NEAR(recs[1].fix.v_l.y(), -1852.0 / 3600.0, 1e-9);  // 1 kn south
  EXPECT_EQ(issues.count("malformed"), 1u);
  EXPECT_EQ(issues.count("no_fix"), 1u);
  EXPECT_FALSE(recs[0].has_pos_sigma);
}

TEST(GnssLogI2navAndCsv, GivenBothColumnVariantsAndABadLineWhenReadThenAxesAreMappedToEnu) {
  replay::GnssLogFormat f;
  f.type = replay::GnssLogType::kI2nav;
  LogIssues issues;
  const auto a = readGnss(
      "100.0 30.0 114.0 20.0 0.01 0.02 0.03\n"
      "101.0 30.0 114.0 20.0 0.01 0.02 0.03 1 2 3\n"  // 10 fields: neither variant
      "102.0 30.0 114.0 20.0 0.01 0.02 0.03 1 2 3 0.1 0.2 0.3\n",
      f, issues);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_FALSE(a[0].fix.has_velocity);
  EXPECT_NEAR(a[0].fix.pos_std_enu.x(), 0.02, kTight);  // std_E
  EXPECT_NEAR(a[0].fix.pos_std_enu.y(), 0.01, kTight);  // std_N
  EXPECT_NEAR(a[1].fix.v_l.x(), 2.0, kTight);           // vE
  EXPECT_NEAR(a[1].fix.v_l.y(), 1.0, kTight);           // vN
  EXPECT_NEAR(a[1].fix.v_l.z(), -3.0, kTight);          // up = -down
  EXPECT_NEAR(a[1].fix.vel_std_enu.x(), 0.2, kTight);
  EXPECT_EQ(issues.count("malformed"), 1u);

  f.type = replay::GnssLogType::kCsv;
  f.header_lines = 1;
  LogIssues csv_issues;
  const auto b = readGnss("t_s,lat,lon,h\n10.0,30.0,114.0,20.0\n11.0,30.0,114.0,20.0,0.5,0.6,0.7,1,2,3\n12,a,b,c\n", f,
                          csv_issues);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_FALSE(b[0].has_pos_sigma);
  EXPECT_NEAR(b[1].fix.pos_std_enu.z(), 0.7, kTight);
  EXPECT_NEAR(b[1].fix.v_l.z(), 3.0, kTight);
  EXPECT_EQ(csv_issues.count("malformed"), 1u);
}

TEST(GnssNoise, GivenQualityScaleFloorAndHdopWhenAppliedThenTheFilterSigmasFollowThePolicy) {
  replay::GnssNoise n;
  n.min_pos_sigma_m = 0.05;
  replay::GnssRecord fixed, flt, code;
  fixed.rtklib = flt.rtklib = true;
  fixed.has_pos_sigma = flt.has_pos_sigma = true;
  fixed.quality = 1;
  flt.quality = 2;
  fixed.fix.pos_std_enu = flt.fix.pos_std_enu = Eigen::Vector3d::Constant(0.01);
  code.hdop = 0.9;
  ASSERT_TRUE(n.apply(fixed));
  ASSERT_TRUE(n.apply(flt));
  ASSERT_TRUE(n.apply(code));
  EXPECT_NEAR(fixed.fix.pos_std_enu.x(), 0.05, kTight);  // the floor
  EXPECT_NEAR(flt.fix.pos_std_enu.x(), 0.10, kTight);    // 10 x for float
  EXPECT_NEAR(code.fix.pos_std_enu.x(), 0.9 * 2.12, kTight);
  n.max_quality = 1;
  replay::GnssRecord flt2 = flt;
  EXPECT_FALSE(n.apply(flt2));
}

TEST(ReferenceLog, GivenAnI2navNavLineWhenReadThenVelocityIsEnuAndTheAttitudeIsTheSameEulerAngles) {
  replay::ReferenceLogFormat f;
  f.type = replay::ReferenceLogType::kI2navNav;
  LogIssues issues;
  replay::ReferenceLogReader r(LineReader("2200 100.0 30.0 114.0 20.0 1.0 2.0 3.0 1.0 2.0 90.0\n2200 99.0 bad\n", "ref.nav"), f,
                               issues);
  replay::ReferenceRecord rec;
  ASSERT_TRUE(r.next(rec));
  EXPECT_NEAR(rec.v_l.x(), 2.0, kTight);
  EXPECT_NEAR(rec.v_l.z(), -3.0, kTight);
  ASSERT_TRUE(rec.has_attitude);
  // Yaw 90 deg, pitch 2 deg: the body's forward axis points east, 2 deg up.
  const Eigen::Vector3d fwd = nav::rotationLbFromEuler(rec.attitude).col(1);
  EXPECT_NEAR(fwd.x(), std::cos(2.0 * kDeg), 1e-12);
  EXPECT_NEAR(fwd.z(), std::sin(2.0 * kDeg), 1e-12);
  EXPECT_FALSE(r.next(rec));
  EXPECT_EQ(issues.count("malformed"), 1u);
}

TEST(ReferenceLog, GivenAnRtklibReferenceWithMaxQualityWhenReadThenOnlyFixedEpochsRemain) {
  replay::ReferenceLogFormat f;
  f.max_quality = 1;
  LogIssues issues;
  replay::ReferenceLogReader r(LineReader("2381 408640.00 40.1 -105.1 1600 2 20 0.01 0.01 0.01 0 0 0 0 0\n"
                                          "2381 408640.25 40.1 -105.1 1600 1 20 0.01 0.01 0.01 0 0 0 0 0\n",
                                          "ref.pos"),
                               f, issues);
  replay::ReferenceRecord rec;
  ASSERT_TRUE(r.next(rec));
  EXPECT_EQ(rec.quality, 1);
  EXPECT_NEAR(rec.t, 1756402240.25, 1e-6);
  EXPECT_FALSE(r.next(rec));
}

TEST(ReplayConfig, GivenConfigErrorsWhenLoadedThenEachIsAScenarioErrorNamingFileLineAndKey) {
  const auto message = [](const std::string& text) {
    try {
      replay::loadReplayConfigFromString(text, "bad.yaml", "/nonexistent");
    } catch (const sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A log that does not exist: at the file key's line.
  const std::string missing = message("gnss_log: {file: x.pos}\nimu_log:\n  file: nowhere.csv\n");
  EXPECT_NE(missing.find("bad.yaml:3: key 'imu_log.file': file not found"), std::string::npos) << missing;
  // A misspelt key of the format, found after the file (this test file stands in for the logs).
  const std::string self = __FILE__;
  const std::string typo = message("imu_log:\n  file: " + self + "\n  colums: {time: 0}\ngnss_log: {file: " + self + "}\n");
  EXPECT_NE(typo.find("bad.yaml:3: key 'imu_log.colums'"), std::string::npos) << typo;
  // Two estimators: a replay runs one filter.
  const std::string logs = "imu_log: {file: " + self + "}\ngnss_log: {file: " + self + "}\n";
  const std::string two = message(logs + "alignment: {level_s: 10}\nfilter:\n  estimators: [ekf15_full, ekf9_full]\n");
  EXPECT_NE(two.find("bad.yaml:5: key 'filter.estimators'"), std::string::npos) << two;
  // No alignment: the start must be said, not assumed level.
  const std::string none = message(logs);
  EXPECT_NE(none.find("key 'alignment': missing"), std::string::npos) << none;
  // No levelling without a given attitude's sigma, and a given attitude only without levelling.
  const std::string no_sigma = message(logs + "alignment: {level_s: 0, roll_deg: 1}\n");
  EXPECT_NE(no_sigma.find("bad.yaml:3: key 'alignment.level_s': 0 (no levelling) needs tilt_sigma_deg"), std::string::npos)
      << no_sigma;
  const std::string both = message(logs + "alignment:\n  level_s: 10\n  roll_deg: 1\n");
  EXPECT_NE(both.find("bad.yaml:5: key 'alignment.roll_deg': is the given attitude at the log's start: only with level_s: 0"),
            std::string::npos)
      << both;
  const std::string sigma_alone = message(logs + "alignment:\n  level_s: 10\n  start_velocity_sigma_mps: [1, 1, 1]\n");
  EXPECT_NE(sigma_alone.find("key 'alignment.start_velocity_sigma_mps': needs start_velocity_mps"), std::string::npos)
      << sigma_alone;
  // The land-vehicle aids: the NHC and the stop detector run on logs, the odometer estimators need
  // an odometer_log, and the detector's window must fit the IMU's rate.
  const std::string odo = message(logs + "alignment: {level_s: 10}\nfilter:\n  estimators: [ekf16_odo_nhc]\n");
  EXPECT_NE(odo.find("bad.yaml:5: key 'filter.estimators': ekf16_odo_nhc reads the wheel odometer: give an odometer_log"),
            std::string::npos)
      << odo;
  const std::string window =
      message(logs + "imu: {rate_hz: 100}\nalignment: {level_s: 10}\nfilter:\n  estimators: [ekf15_zupt]\n  zupt: {window_s: 2}\n");
  EXPECT_NE(window.find("key 'filter.zupt': window_s 2"), std::string::npos) << window;
  EXPECT_NE(window.find("200 samples at imu.rate_hz 100 Hz: must be 2 to 100"), std::string::npos) << window;
  const std::string drop = message(logs + "odometer_log:\n  file: " + self + "\n  dropout_probability: 0.1\n" +
                                   "alignment: {level_s: 10}\nfilter: {estimators: [ekf16_odo_nhc]}\n");
  EXPECT_NE(drop.find("bad.yaml:5: key 'odometer_log.dropout_probability': is the simulated odometer's"), std::string::npos)
      << drop;
  const std::string nhc = message(logs + "alignment: {level_s: 10}\nfilter:\n  estimators: [ekf15_nhc]\n  nhc: {tau_lateral_s: 1}\n");
  EXPECT_EQ(nhc.find("filter"), std::string::npos) << nhc;  // accepted (the logs themselves are this file)
}

}  // namespace
