// Reading recorded IMU logs, streamed record by record, for `insmc replay` and `insmc allan`.
//
// Formats:
//   csv    one sample per line, configurable columns (0-based), delimiter, header lines, time unit,
//          specific force in g, m/s^2 or raw MPU-6050 counts, angular rate in rad/s, deg/s or raw
//          counts (counts need the full-scale setting: PS-MPU-6000A-00 rev 3.4 sensitivities,
//          references.md). A sample is a rate (average over the interval that ends at its time).
//   i2nav  the i2Nav / KF-GINS text increments (references.md): `sow dtheta_xyz [rad] dvel_xyz [m/s]`,
//          each over the interval since the previous line; the axes are that format's
//          forward-right-down, so a replay config maps them to the body with mounting_rpy_deg
//          [180, 0, -90] (see replay_config.hpp).
// Output: ImuRecord in the log's own sensor axes (s), SI: rad/s and m/s^2 for rate logs, rad and
// m/s for increment logs; time in seconds in the log's own time scale.
//
// Input faults are caught here, each recorded in LogIssues with its line, none stopping the reading:
//   - a malformed line, or a value that is not a finite number: dropped;
//   - a rate or specific force beyond what the sensor can report (max_rate, max_specific_force: the
//     full scale of the configured sensor, or the MPU-6050's largest ranges, 2000 deg/s and 16 g):
//     dropped (the next record's interval bridges it); within 2 % of the limit: reported as
//     saturated and kept;
//   - a time equal to the previous record's (duplicate): dropped;
//   - a step of time that is negative or longer than clock_jump: decided by the record after it
//     (one line of look-ahead). If that one follows the previous record regularly, this record's
//     time stamp is an outlier: dropped. If it follows this record regularly, the clock jumped:
//     this and every later time are shifted back to continue at the nominal interval, and the
//     jump is reported (the log is re-synchronised, not cut). Otherwise dropped;
//   - an interval longer than gap_factor times the nominal one (up to clock_jump): reported as a
//     gap and bridged (the record's rate held over it; for increments, scaled by the ratio).
// So records come out with strictly increasing time and physically possible values.
//
// ImuLogFormat is a plain struct: fill it field by field (command-line options) or from a YAML
// mapping with readImuLogFormat (the keys are listed there); validateImuLogFormat checks either.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "nav/nav_state.hpp"
#include "replay/log_text.hpp"

namespace sim::yamlio {
class MapReader;
}

namespace replay {

enum class ImuLogType { kCsv, kI2nav };
enum class AccelUnit { kMps2, kG, kCounts };
enum class GyroUnit { kRadPerS, kDegPerS, kCounts };

struct ImuLogFormat {
  ImuLogType type = ImuLogType::kCsv;
  // csv only:
  std::string delimiter = ",";  // one character, or "whitespace" (runs of blanks and tabs)
  int header_lines = 0;         // lines skipped at the top of the file
  int time_column = 0;          // 0-based column indices
  std::array<int, 3> accel_columns{1, 2, 3};
  std::array<int, 3> gyro_columns{4, 5, 6};
  double time_scale = 1.0;  // seconds per unit of the time column (s 1, ms 1e-3, us 1e-6, ns 1e-9)
  AccelUnit accel_unit = AccelUnit::kMps2;
  GyroUnit gyro_unit = GyroUnit::kRadPerS;
  int accel_full_scale_g = 2;     // counts only: +-2, 4, 8 or 16 g
  int gyro_full_scale_dps = 250;  // counts only: +-250, 500, 1000 or 2000 deg/s
  // every type:
  double gap_factor = 2.0;        // an interval > gap_factor x nominal is reported as a gap [-]
  double nominal_interval = 0.0;  // [s]; 0: learned from the log as it is read
  double clock_jump = 1.0;        // a step beyond this (or negative) is a clock jump or outlier [s]
  double max_rate = 0.0;            // [rad/s]; 0: 2000 deg/s
  double max_specific_force = 0.0;  // [m/s^2]; 0: 16 g
  bool limits_are_full_scale = false;  // the limits are the sensor's full scale: report saturation
};

// Names accepted for the enums (the YAML values and command-line choices).
ImuLogType imuLogTypeFromName(std::string_view name);    // "csv", "i2nav"
AccelUnit accelUnitFromName(std::string_view name);      // "mps2", "g", "counts"
GyroUnit gyroUnitFromName(std::string_view name);        // "rad_s", "deg_s", "counts"
double timeScaleFromName(std::string_view name);         // "s", "ms", "us", "ns"
const std::vector<std::string>& imuLogTypeNames();
const std::vector<std::string>& accelUnitNames();
const std::vector<std::string>& gyroUnitNames();
const std::vector<std::string>& timeUnitNames();
// (the *FromName functions throw std::invalid_argument listing the accepted names)

// Throws std::invalid_argument naming the field for an inconsistent format (negative column,
// unsupported full scale, delimiter longer than one character, non-positive scale or factor).
void validateImuLogFormat(const ImuLogFormat& f);

// Reads the format keys of a YAML mapping, leaving finish() (and any other keys, such as `file`)
// to the caller; errors are sim::ScenarioError "FILE:LINE: key '...': ...". Keys:
//   format: csv | i2nav          delimiter: "," | whitespace     header_lines: N
//   columns: {time: 0, accel: [1, 2, 3], gyro: [4, 5, 6]}
//   time_unit: s | ms | us | ns   accel_unit: mps2 | g | counts   gyro_unit: rad_s | deg_s | counts
//   accel_full_scale_g: 2|4|8|16  gyro_full_scale_dps: 250|500|1000|2000
//   gap_factor: 2                 nominal_interval_s: 0.01       clock_jump_s: 1
//   max_rate_dps: 2000            max_accel_g: 16
// The csv-only keys under an i2nav log are refused: that format's columns and units are fixed.
ImuLogFormat readImuLogFormat(sim::yamlio::MapReader& m);

// SI per unit of a log value: [m/s^2 per unit], [rad/s per unit] (counts: 1 / sensitivity).
double accelToSi(const ImuLogFormat& f);
double gyroToSi(const ImuLogFormat& f);

struct ImuRecord {
  double t = 0.0;         // [s] time of the sample (end of its interval)
  double dt = 0.0;        // [s] since the previous record returned (0 for the first record of a rate log)
  double own_dt = 0.0;    // [s] the interval the values cover (increments: since the line before,
                          // even if that one was dropped; dt spans more when a record was dropped)
  std::size_t line = 0;   // 1-based line in the log
  bool increments = false;  // gyro/accel hold increments over own_dt instead of rates
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // sensor axes: [rad/s] or [rad]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // sensor axes: [m/s^2] or [m/s]

  // Angular rate and specific force in the sensor axes (increments divided by their interval).
  Eigen::Vector3d omega_ib_s() const { return increments ? Eigen::Vector3d(gyro / own_dt) : gyro; }
  Eigen::Vector3d f_ib_s() const { return increments ? Eigen::Vector3d(accel / own_dt) : accel; }
};

// The body-frame increment of a record (dt > 0), with R_bs the sensor-to-body mounting rotation.
// A rate is taken as the average over the interval ending at t (as nav::incrementFromRates), so
// the increment is rate * dt; for a gap or a dropped record that holds the rate over dt.
nav::ImuIncrement toIncrement(const ImuRecord& r, const Eigen::Matrix3d& R_bs);

class ImuLogReader {
 public:
  // Throws std::invalid_argument for a bad format, std::runtime_error if the file cannot be read.
  ImuLogReader(const std::string& path, const ImuLogFormat& format, LogIssues& issues);
  ImuLogReader(LineReader lines, const ImuLogFormat& format, LogIssues& issues);

  // The next good record; false at the end of the log. The first line of an increment log only
  // sets the time origin (its interval is unknown) and is not returned.
  bool next(ImuRecord& r);

  const std::string& name() const { return lines_.name(); }
  double nominalInterval() const { return nominal_dt_; }  // [s]; 0 until learned
  std::size_t records() const { return records_; }        // returned so far

 private:
  struct Parsed {
    double t = 0.0, own_dt = 0.0;  // raw time (before any re-synchronisation)
    Eigen::Vector3d gyro, accel;
    std::size_t line = 0;
  };
  bool parse(std::string_view line, double& t, Eigen::Vector3d& gyro, Eigen::Vector3d& accel);
  bool readParsed(Parsed& p);  // the next line with finite, possible values (or the peeked one)

  LineReader lines_;
  ImuLogFormat fmt_;
  LogIssues* issues_;
  char delim_ = ',';
  bool whitespace_ = false;
  int needed_fields_ = 0;
  double accel_si_ = 1.0, gyro_si_ = 1.0;
  bool have_prev_ = false;
  double t_prev_ = 0.0;
  double offset_ = 0.0;             // added to every raw time after a clock jump [s]
  bool have_last_raw_ = false;
  double t_last_raw_ = 0.0;         // raw time of the last parsed line (increments' own interval)
  bool have_peek_ = false;
  Parsed peek_;
  double max_rate_ = 0.0, max_force_ = 0.0;
  double nominal_dt_ = 0.0;
  bool learn_nominal_ = true;
  std::size_t records_ = 0;
  Fields fields_;
};

}  // namespace replay
