// Reading recorded GNSS solutions, streamed fix by fix, for `insmc replay`.
//
// Formats:
//   rtklib_pos  RTKLIB solution files (data/walk_0827/README.md): `%` header lines, time as
//               "yyyy/mm/dd hh:mm:ss.sss" or "week tow", lat lon [deg] h [m], Q, ns, sdn sde sdu
//               sdne sdeu sdun [m], age, ratio, and optionally vn ve vu [m/s] sdvn sdve sdvu ...
//   nmea        NMEA 0183 (NEO-6M-class receivers): GGA (position, fix quality, HDOP, height above
//               the geoid plus the geoid separation) with RMC or VTG (speed over ground, true course)
//               of the same epoch; checksums are verified when present.
//   i2nav       i2Nav / KF-GINS text: `sow lat lon h std_N std_E std_D` or the 13-column variant
//               with vN vE vD std_vN std_vE std_vD (references.md).
//   csv         a simple CSV: `t_s, lat_deg, lon_deg, h_m[, sd_e_m, sd_n_m, sd_u_m[, vE_mps, vN_mps,
//               vU_mps[, sd_vE_mps, sd_vN_mps, sd_vU_mps]]]`, optional header lines, `#` comments.
// Output: GnssRecord with a nav::GpsFix (SI: rad, m, ENU m/s) and the log's own sigmas; the sigmas
// the filter uses are set afterwards by GnssNoise::apply (log sigmas scaled by the quality flag,
// or the configured ones when the log has none).
//
// Time: seconds in the common time scale of the replay: RTKLIB calendar GPST and NMEA dates are
// counted as seconds since 1970-01-01 without leap seconds (as the walk_0827 IMU log); RTKLIB
// week/tow becomes 315964800 + 604800 week + tow (the GPS epoch 1980-01-06 in that count); NMEA
// is UTC, so leap_seconds is added to reach GPST; i2nav and csv times are taken as written. Then
// time_offset_s is added. Records come out in strictly increasing time: duplicate and backwards
// times are dropped, gaps reported; every problem goes to LogIssues with its line.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "nav/nav_state.hpp"
#include "replay/log_text.hpp"

namespace sim::yamlio {
class MapReader;
}

namespace replay {

enum class GnssLogType { kRtklibPos, kNmea, kI2nav, kCsv };
GnssLogType gnssLogTypeFromName(std::string_view name);  // "rtklib_pos", "nmea", "i2nav", "csv"
const std::vector<std::string>& gnssLogTypeNames();

struct GnssLogFormat {
  GnssLogType type = GnssLogType::kRtklibPos;
  double time_offset_s = 0.0;  // added to every time [s]
  int leap_seconds = 18;       // nmea: GPST - UTC [s] (18 since 2017-01-01)
  int header_lines = 0;        // csv: lines skipped at the top
  double gap_factor = 3.0;     // an interval > gap_factor x nominal is reported as a gap
  // The log stamps each fix when it reached the filter (a logger that stamps the receiver's output
  // on arrival; `insmc export` of a scenario with gps.latency_s), latency_s after its time of
  // validity [s]. The replay hands a fix to the filter at its stamp with its time of validity
  // latency_s earlier, which the filter's state history resolves (nav::Ekf::updateGps; the Monte
  // Carlo's rule, mc/trial.cpp; filter.gps_latency_s overrides it), and the alignment carries the
  // start fix over the latency with its velocity (nav::Aligner::tryStart). The reader ignores it.
  double latency_s = 0.0;
};

// Keys: format, time_offset_s, leap_seconds, header_lines, gap_factor, latency_s (finish() left to
// the caller).
GnssLogFormat readGnssLogFormat(sim::yamlio::MapReader& m);

struct GnssRecord {
  nav::GpsFix fix;            // sigmas: as set by GnssNoise::apply (the log's until then)
  std::size_t line = 0;       // 1-based line (nmea: of the sentence that completed the epoch)
  int quality = 0;            // rtklib Q (1 fix, 2 float, 3 sbas, 4 dgps, 5 single, 6 ppp); nmea GGA
                              // quality (1 gps, 2 dgps, 4 rtk fixed, 5 rtk float); 0 unknown
  bool has_pos_sigma = false;  // the log gave position standard deviations (nmea: HDOP only)
  bool has_vel_sigma = false;
  double hdop = 0.0;          // nmea only
  bool rtklib = false;        // quality is an RTKLIB Q flag
};

// How the filter's GNSS noise is formed. RTKLIB's own standard deviations are formal (they come
// from the measurement weights, not the error): a float solution reports about the same
// centimetres as a fixed one although its real error is decimetres, so the scale per quality flag
// inflates them (defaults below), and a floor covers what the log cannot know (antenna motion
// against the IMU in a handheld unit, multipath). Logs without sigmas use the configured values.
struct GnssNoise {
  // rtklib Q -> factor on the reported sigmas. Defaults: fixed 1; float 10 (RTK float is good to
  // decimetres while RTKLIB reports the fixed solution's centimetres); the code solutions 1.
  std::map<int, double> quality_scale = {{1, 1.0}, {2, 10.0}, {3, 1.0}, {4, 1.0}, {5, 1.0}, {6, 1.0}};
  double min_pos_sigma_m = 0.0;    // floor of each position sigma [m]
  double min_vel_sigma_mps = 0.0;  // floor of each velocity sigma [m/s]
  // For logs without sigmas (nmea: times HDOP). u-blox NEO-6: 2.5 m CEP = 2.12 m per horizontal
  // axis (CEP = 1.1774 sigma), vertical twice that, velocity 0.1 m/s (references.md).
  double pos_sigma_h_m = 2.12;
  double pos_sigma_v_m = 4.24;
  double vel_sigma_h_mps = 0.1;
  double vel_sigma_v_mps = 0.2;  // nmea has no vertical velocity: 0 with this sigma
  int max_quality = 0;           // rtklib_pos: drop fixes with Q > max_quality (0: keep all)
  bool use_velocity = true;      // false: position-only updates

  // Sets fix.pos_std_enu / vel_std_enu; false if the fix is to be dropped (quality).
  bool apply(GnssRecord& r) const;
};

// Keys: quality_scale: {1: 1, 2: 10, ...}, min_pos_sigma_m, min_vel_sigma_mps, pos_sigma_h_m,
// pos_sigma_v_m, vel_sigma_h_mps, vel_sigma_v_mps, max_quality, use_velocity.
GnssNoise readGnssNoise(sim::yamlio::MapReader& m);

// Seconds since 1970-01-01 of a civil date at 00:00 (proleptic Gregorian, no leap seconds).
double daysFromCivilSeconds(int year, int month, int day);

class GnssLogReader {
 public:
  GnssLogReader(const std::string& path, const GnssLogFormat& format, LogIssues& issues);
  GnssLogReader(LineReader lines, const GnssLogFormat& format, LogIssues& issues);

  bool next(GnssRecord& r);  // the next good fix; false at the end
  const std::string& name() const { return lines_.name(); }

 private:
  bool readOne(GnssRecord& r);  // one parsed fix before the time-order checks
  bool parseRtklib(std::string_view line, GnssRecord& r);
  bool parseI2nav(std::string_view line, GnssRecord& r);
  bool parseCsv(std::string_view line, GnssRecord& r);
  bool nmeaSentence(std::string_view line, GnssRecord& out);  // true when an epoch completed
  bool flushNmea(GnssRecord& out);
  void malformed(const std::string& msg);
  // Fields [first, first + count) as numbers into v; reports the first that is not one.
  bool parseNumbers(std::size_t first, std::size_t count, double* v);

  LineReader lines_;
  GnssLogFormat fmt_;
  LogIssues* issues_;
  Fields fields_;
  bool have_prev_ = false;
  double t_prev_ = 0.0, nominal_dt_ = 0.0;
  // NMEA epoch being assembled.
  struct NmeaEpoch {
    bool active = false;
    double tod = -1.0;  // UTC time of day [s]
    bool has_gga = false, has_vel = false;
    GnssRecord rec;
  } nmea_;
  double nmea_date_s_ = 0.0;  // the last RMC date [s since 1970], 0 before one
  double nmea_last_tod_ = -1.0;
  double nmea_day_roll_s_ = 0.0;
};

}  // namespace replay
