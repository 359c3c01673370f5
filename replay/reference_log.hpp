// Reading a reference (truth) trajectory for `insmc replay`'s error statistics.
//
// Formats:
//   i2nav_nav   i2Nav / KF-GINS `.nav`: `week sow lat lon h [deg, m] vN vE vD [m/s] roll pitch yaw
//               [deg]` (references.md), attitude of the forward-right-down body in north-east-down.
//               The time is sow + time_offset_s (the i2nav IMU and GNSS logs count sow too).
//   rtklib_pos  an RTKLIB solution (gnss_log.hpp: same time scale, position and velocity, no
//               attitude); max_quality keeps only the better solutions (1: RTK fixed only).
// Output: ReferenceRecord, SI, l = ENU. The i2nav roll/pitch/yaw become the EulerAngles of
// nav/attitude.hpp unchanged: both sequences are heading about the vertical, then pitch about the
// lateral axis (nose up positive), then roll about the forward axis (right side down positive), so
// pitch = pitch, roll = roll, azimuth = yaw exactly.
#pragma once

#include <limits>
#include <memory>
#include <string>

#include "nav/attitude.hpp"
#include "replay/gnss_log.hpp"
#include "replay/log_text.hpp"

namespace sim::yamlio {
class MapReader;
}

namespace replay {

enum class ReferenceLogType { kI2navNav, kRtklibPos };

struct ReferenceLogFormat {
  ReferenceLogType type = ReferenceLogType::kRtklibPos;
  double time_offset_s = 0.0;  // added to every time [s]
  int max_quality = 0;         // rtklib_pos: keep Q <= max_quality (0: all)
  bool at_antenna = true;      // the positions are of the GNSS antenna (rtklib_pos), not the IMU (i2nav_nav)
  double interval_s = 0.0;     // compare on this grid only [s]; 0: every record (the file's own interval)
};

// Keys: format (i2nav_nav | rtklib_pos), time_offset_s, max_quality, interval_s.
ReferenceLogFormat readReferenceLogFormat(sim::yamlio::MapReader& m);

struct ReferenceRecord {
  double t = 0.0;  // [s]
  std::size_t line = 0;
  double lat = 0.0, lon = 0.0, h = 0.0;  // [rad, rad, m]
  bool has_velocity = false;
  Eigen::Vector3d v_l = Eigen::Vector3d::Zero();  // E, N, U [m/s]
  bool has_attitude = false;
  nav::EulerAngles attitude{0.0, 0.0, 0.0};
  Eigen::Vector3d pos_std_enu = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // its own sigma, if known
  int quality = 0;
};

class ReferenceLogReader {
 public:
  ReferenceLogReader(const std::string& path, const ReferenceLogFormat& format, LogIssues& issues);
  ReferenceLogReader(LineReader lines, const ReferenceLogFormat& format, LogIssues& issues);
  bool next(ReferenceRecord& r);
  const std::string& name() const { return name_; }

 private:
  ReferenceLogFormat fmt_;
  LogIssues* issues_;
  std::string name_;
  std::unique_ptr<LineReader> lines_;      // i2nav_nav
  std::unique_ptr<GnssLogReader> rtklib_;  // rtklib_pos
  Fields fields_;
  bool have_prev_ = false;
  double t_prev_ = 0.0;
};

}  // namespace replay
