// Loading a scenario YAML file (scenarios/*.yaml) into sim::Scenario, with every value converted
// to SI and checked before anything runs.
//
// Keys carry their units as suffixes (_deg, _dph, _mg, _ug_rthz, ...) and are converted at load;
// sim::Scenario holds SI only. Every problem (unknown or duplicate key, wrong type, missing
// required value, value out of range, YAML syntax error) throws ScenarioError, whose message is
//   FILE:LINE: key 'gps.outages[1].duration_s': must be > 0
// with the 1-based line and the key's path (list indices 0-based). The file format is documented by
// the scenario library itself (scenarios/*.yaml); the keys are listed in scenario_io.cpp.
//
// The imu:, gps: and filter: readers are exposed (readImuConfig, readFilterSettings, ...) so other
// configuration files, such as that of `insmc replay`, accept the same keys with the same checks.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "nav/error_state.hpp"
#include "sim/scenario.hpp"

namespace sim {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads and checks a scenario file. `name` defaults to the file's stem.
Scenario loadScenario(const std::string& path);

// The same from text; pseudo_path stands for the file in messages and in Scenario::source_path.
Scenario loadScenarioFromString(const std::string& text, const std::string& pseudo_path);

// The estimator names `filter.estimators` accepts.
const std::vector<std::string>& estimatorNames();
// The standard estimator whose layout and noise an estimator shares: iekf<layout> is the invariant
// EKF on ekf<layout>'s (iekf15 -> ekf15_full, iekf9 -> ekf9_full, iekf33 -> ekf33), ekf15_oc is
// ekf15_full with the observability-constrained heading, *_gsf the estimator with the yaw bank
// (ekf15_gsf -> ekf15_full, iekf15_gsf -> ekf15_full), *_so with the second-order tilt term
// (ekf15_so -> ekf15_full). Other names are their own.
std::string standardEstimator(const std::string& name);
// The state layout (nav/error_state.hpp) of a GNSS-aided filter estimator by name: 9, 15, 18, 21,
// 24, 27 or 33; 0 for ins_only, gps_only and unknown names (no filter a replay can run).
int estimatorLayout(const std::string& name);
// The stop detector's window (filter.zupt.window_s) in IMU samples must be 2 to
// nav::StopDetector::kMaxWindow: "" when it is, else what is wrong (for the filter.zupt key).
std::string zuptWindowProblem(double window_s, double imu_rate_hz);
// The error model a filter estimator by name linearises: kInvariant for the iekf* estimators (the
// invariant EKF, nav/invariant_error.hpp), kPaper for *_paper, kFull otherwise.
nav::ErrorModel estimatorModel(const std::string& name);

namespace yamlio {

// A numeric interval for range checks, in the units of the YAML key.
struct Range {
  double lo = -1e300, hi = 1e300;
  bool lo_open = false, hi_open = false;
  static Range positive() { return {0.0, 1e300, true, false}; }
  static Range nonNegative() { return {0.0, 1e300, false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }
  bool contains(double v) const;
  std::string describe() const;  // "must be > 0", "must be in (0, 1)", ...
};

// One YAML mapping being read: looks keys up, converts and checks their values, and remembers which
// keys were read so that finish() can reject the rest as unknown. Duplicate keys are rejected on
// construction. `path` is the mapping's own key path ("gps", "segments[2].turn"; "" for the root).
class MapReader {
 public:
  // A null/absent node is read as an empty mapping; anything else that is not a mapping throws.
  MapReader(const YAML::Node& node, std::string file, std::string path, int line);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  int line() const { return line_; }  // 1-based line of the mapping
  std::string keyPath(const std::string& key) const;

  bool has(const std::string& key) const;
  // Line of a key present in the mapping (1-based).
  int keyLine(const std::string& key) const;
  // The value of a key, marking it as read; an undefined node if absent.
  YAML::Node take(const std::string& key);
  // Marks every key as read without reading it (for a caller that ignores a section).
  void skipAll();

  [[noreturn]] void fail(const std::string& key, const std::string& message) const;  // at the key's line
  [[noreturn]] void failMissing(const std::string& key) const;                        // at the mapping's line

  // Typed readers: nullopt when the key is absent. Numbers are checked against `range` in the key's
  // units and returned multiplied by `to_si`.
  std::optional<double> number(const std::string& key, const Range& range, double to_si = 1.0);
  double requiredNumber(const std::string& key, const Range& range, double to_si = 1.0);
  std::optional<std::int64_t> integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  std::optional<std::uint64_t> unsignedInteger(const std::string& key);
  std::optional<std::string> string(const std::string& key);
  // A scalar applies to all three axes when allow_scalar; otherwise a 3-list (x, y, z) is required.
  std::optional<Eigen::Vector3d> vector3(const std::string& key, const Range& range, double to_si = 1.0,
                                         bool allow_scalar = true);
  // One of the `choices`; the message names `what` ("IMU profile") and lists them.
  std::optional<std::string> choice(const std::string& key, const std::vector<std::string>& choices,
                                    const std::string& what = "value");
  // A nested mapping; the returned reader's path is this path + key.
  std::optional<MapReader> map(const std::string& key);
  // A list; `items` receives each element with its path ("gps.outages[1]") and line.
  struct Item {
    YAML::Node node;
    std::string path;
    int line;
  };
  std::optional<std::vector<Item>> list(const std::string& key);

  // Throws for the first key that was never read (with a suggestion when one is close).
  void finish() const;

 private:
  struct Entry {
    std::string key;
    YAML::Node value;
    int line;  // of the key
    bool used = false;
  };
  Entry* find(const std::string& key);
  const Entry* find(const std::string& key) const;
  int valueLine(const Entry& e) const;

  std::string file_, path_;
  int line_ = 0;
  std::vector<Entry> entries_;
  mutable std::vector<std::string> asked_;  // every key looked up: the accepted keys, for suggestions
};

// "FILE:LINE: key 'PATH': MESSAGE".
[[noreturn]] void fail(const std::string& file, int line, const std::string& key_path, const std::string& message);

}  // namespace yamlio

// ---- Reusable section readers (each reads its keys and leaves finish() to the caller) ----

// imu: profile or profile_file (applied first; a relative profile_file is taken from the directory
// of imu.file()), rate_hz, mounting_rpy_deg and every error override.
ImuConfig readImuConfig(yamlio::MapReader& imu);

// Only the ImuErrors overrides, on top of `errors` (which came from `profile`: the MPU-6050
// full-scale keys accept only the device's ranges and set its LSB).
void readImuErrorOverrides(yamlio::MapReader& map, const std::string& profile, ImuErrors& errors);

// gps: every GpsConfig key. Outages must end by drive_duration [s] (not checked if <= 0).
GpsConfig readGpsConfig(yamlio::MapReader& gps, double drive_duration);

// vehicle: every VehicleConfig key.
VehicleConfig readVehicleConfig(yamlio::MapReader& vehicle);
OdometerSensor readOdometerSensor(yamlio::MapReader& odometer);

// filter: every FilterSettings key.
FilterSettings readFilterSettings(yamlio::MapReader& filter);

// The same as the readers above for a whole YAML node, finishing the mapping (unknown keys throw).
ImuConfig parseImuConfig(const YAML::Node& node, const std::string& file, const std::string& key_path = "imu");
FilterSettings parseFilterSettings(const YAML::Node& node, const std::string& file,
                                   const std::string& key_path = "filter");

// ---- The drive as planned from the segments ----
//
// A flat-earth kinematic plan of the segments, used to check the file (outages within the drive,
// no turn at standstill, ...) and to check where the scenario library's drives end. It follows the
// timing convention the truth generator shapes with: every change of longitudinal acceleration,
// yaw rate or grade ramps over the segment's jerk_time inside the segment, so
//   accelerate / brake: duration = |dv| / accel + jerk_time   (distance = mean speed * duration)
//   turn:               duration = |angle| / rate + jerk_time  (rate = speed / radius if a radius)
//   climb:              grade ramps in over jerk_time and out over jerk_time within duration
//   cruise, wait:       the given duration.
// A speed or heading change too small to reach its peak in 2 jerk_time is two ramps with a lower
// peak (duration 2 jerk_time), as in sim/truth_profile.cpp.
struct PlannedSegment {
  double t_start = 0.0, t_end = 0.0;            // [s] from the scenario start (t = 0 begins the alignment)
  double speed_start = 0.0, speed_end = 0.0;    // [m/s]
  Eigen::Vector3d end_enu = Eigen::Vector3d::Zero();  // position at t_end from the start [m] (E, N, U)
  double azimuth_end = 0.0;                     // heading at t_end [rad]
};

struct DrivePlan {
  double duration = 0.0;  // alignment + all segments [s]
  std::vector<PlannedSegment> segments;
  Eigen::Vector3d end_enu = Eigen::Vector3d::Zero();  // final position relative to the start [m]
  double distance = 0.0;                              // path length [m]
};

// Plans the drive by integrating the shaped commands at `dt`. Throws ScenarioError (naming the
// segment's line) for a segment the vehicle cannot drive: a turn, climb, cruise or brake at
// standstill, a wait while moving, an accelerate to the speed it already has, a climb shorter than
// its two grade ramps.
DrivePlan planDrive(const Scenario& scenario, double dt = 0.01);

}  // namespace sim
