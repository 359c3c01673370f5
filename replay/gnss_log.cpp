#include "replay/gnss_log.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/scenario_io.hpp"

namespace replay {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kKnot = 1852.0 / 3600.0;          // [m/s] per knot
constexpr double kGpsEpochUnix = 315964800.0;      // 1980-01-06 in seconds since 1970 (no leap seconds)
constexpr double kWeek = 604800.0;

std::string_view sv(std::string_view s, std::size_t n = 32) { return s.substr(0, n); }

// "yyyy/mm/dd" and "hh:mm:ss.sss".
bool parseDate(std::string_view s, int& y, int& m, int& d) {
  long a = 0, b = 0, c = 0;
  const std::size_t p1 = s.find('/'), p2 = s.find('/', p1 == std::string_view::npos ? 0 : p1 + 1);
  if (p1 == std::string_view::npos || p2 == std::string_view::npos) return false;
  if (!parseInt(s.substr(0, p1), a) || !parseInt(s.substr(p1 + 1, p2 - p1 - 1), b) || !parseInt(s.substr(p2 + 1), c))
    return false;
  if (b < 1 || b > 12 || c < 1 || c > 31) return false;
  y = static_cast<int>(a);
  m = static_cast<int>(b);
  d = static_cast<int>(c);
  return true;
}

bool parseClock(std::string_view s, double& sod) {
  const std::size_t p1 = s.find(':'), p2 = s.find(':', p1 == std::string_view::npos ? 0 : p1 + 1);
  if (p1 == std::string_view::npos || p2 == std::string_view::npos) return false;
  long hh = 0, mm = 0;
  double ss = 0.0;
  if (!parseInt(s.substr(0, p1), hh) || !parseInt(s.substr(p1 + 1, p2 - p1 - 1), mm) || !parseDouble(s.substr(p2 + 1), ss))
    return false;
  if (hh < 0 || hh > 23 || mm < 0 || mm > 59 || ss < 0.0 || ss >= 61.0) return false;
  sod = static_cast<double>(hh * 3600 + mm * 60) + ss;
  return true;
}

// NMEA "hhmmss.ss" time of day [s].
bool parseNmeaTime(std::string_view s, double& tod) {
  if (s.size() < 6) return false;
  long hh = 0, mm = 0;
  double ss = 0.0;
  if (!parseInt(s.substr(0, 2), hh) || !parseInt(s.substr(2, 2), mm) || !parseDouble(s.substr(4), ss)) return false;
  if (hh > 23 || mm > 59 || ss < 0.0 || ss >= 61.0) return false;
  tod = static_cast<double>(hh * 3600 + mm * 60) + ss;
  return true;
}

// NMEA "ddmm.mmmm" / "dddmm.mmmm" with hemisphere to radians.
bool parseNmeaAngle(std::string_view v, std::string_view hemi, int deg_digits, double& rad) {
  if (v.size() < static_cast<std::size_t>(deg_digits) + 2 || hemi.size() != 1) return false;
  long d = 0;
  double m = 0.0;
  if (!parseInt(v.substr(0, static_cast<std::size_t>(deg_digits)), d) ||
      !parseDouble(v.substr(static_cast<std::size_t>(deg_digits)), m) || m < 0.0 || m >= 60.0)
    return false;
  double deg = static_cast<double>(d) + m / 60.0;
  const char h = hemi[0];
  if (h == 'S' || h == 'W') deg = -deg;
  else if (h != 'N' && h != 'E') return false;
  rad = deg * kDeg;
  return true;
}

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

const std::vector<std::string>& gnssLogTypeNames() {
  static const std::vector<std::string> v = {"rtklib_pos", "nmea", "i2nav", "csv"};
  return v;
}

GnssLogType gnssLogTypeFromName(std::string_view n) {
  const auto& names = gnssLogTypeNames();
  const GnssLogType values[] = {GnssLogType::kRtklibPos, GnssLogType::kNmea, GnssLogType::kI2nav, GnssLogType::kCsv};
  for (std::size_t i = 0; i < names.size(); ++i)
    if (n == names[i]) return values[i];
  throw std::invalid_argument("unknown GNSS log format '" + std::string(n) + "' (one of: rtklib_pos, nmea, i2nav, csv)");
}

double daysFromCivilSeconds(int y, int m, int d) {
  // H. Hinnant's days_from_civil.
  y -= m <= 2 ? 1 : 0;
  const int era = (y >= 0 ? y : y - 399) / 400;
  const int yoe = y - era * 400;
  const int doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return 86400.0 * (static_cast<double>(era) * 146097.0 + static_cast<double>(doe) - 719468.0);
}

GnssLogFormat readGnssLogFormat(sim::yamlio::MapReader& m) {
  using sim::yamlio::Range;
  GnssLogFormat f;
  if (auto t = m.choice("format", gnssLogTypeNames(), "GNSS log format")) f.type = gnssLogTypeFromName(*t);
  if (auto o = m.number("time_offset_s", Range::closed(-1e10, 1e10))) f.time_offset_s = *o;
  if (auto l = m.integer("leap_seconds", 0, 100)) f.leap_seconds = static_cast<int>(*l);
  if (auto h = m.integer("header_lines", 0, 1000000)) f.header_lines = static_cast<int>(*h);
  if (auto g = m.number("gap_factor", Range{1.0, 1e6, true, false})) f.gap_factor = *g;
  if (auto l = m.number("latency_s", Range::closed(0.0, 5.0))) f.latency_s = *l;  // gps.latency_s's range
  return f;
}

GnssNoise readGnssNoise(sim::yamlio::MapReader& m) {
  using sim::yamlio::Range;
  GnssNoise n;
  if (auto q = m.map("quality_scale")) {
    for (int k = 0; k <= 9; ++k)
      if (auto v = q->number(std::to_string(k), Range::positive())) n.quality_scale[k] = *v;
    q->finish();
  }
  if (auto v = m.number("min_pos_sigma_m", Range::nonNegative())) n.min_pos_sigma_m = *v;
  if (auto v = m.number("min_vel_sigma_mps", Range::nonNegative())) n.min_vel_sigma_mps = *v;
  if (auto v = m.number("pos_sigma_h_m", Range::positive())) n.pos_sigma_h_m = *v;
  if (auto v = m.number("pos_sigma_v_m", Range::positive())) n.pos_sigma_v_m = *v;
  if (auto v = m.number("vel_sigma_h_mps", Range::positive())) n.vel_sigma_h_mps = *v;
  if (auto v = m.number("vel_sigma_v_mps", Range::positive())) n.vel_sigma_v_mps = *v;
  if (auto v = m.integer("max_quality", 0, 9)) n.max_quality = static_cast<int>(*v);
  if (auto u = m.take("use_velocity"); u.IsDefined()) {
    try {
      n.use_velocity = u.as<bool>();
    } catch (const YAML::Exception&) {
      m.fail("use_velocity", "must be true or false");
    }
  }
  return n;
}

bool GnssNoise::apply(GnssRecord& r) const {
  if (r.rtklib && max_quality > 0 && r.quality > max_quality) return false;
  nav::GpsFix& f = r.fix;
  if (r.has_pos_sigma && r.rtklib) {
    const auto it = quality_scale.find(r.quality);
    f.pos_std_enu *= it == quality_scale.end() ? 1.0 : it->second;
  } else if (r.has_pos_sigma) {
    // i2nav / csv sigmas are taken as given.
  } else if (r.hdop > 0.0) {
    f.pos_std_enu = Eigen::Vector3d(r.hdop * pos_sigma_h_m, r.hdop * pos_sigma_h_m, r.hdop * pos_sigma_v_m);
  } else {
    f.pos_std_enu = Eigen::Vector3d(pos_sigma_h_m, pos_sigma_h_m, pos_sigma_v_m);
  }
  // Doppler velocity does not depend on the carrier ambiguities, so it is not scaled by Q.
  if (!r.has_vel_sigma) f.vel_std_enu = Eigen::Vector3d(vel_sigma_h_mps, vel_sigma_h_mps, vel_sigma_v_mps);
  f.pos_std_enu = f.pos_std_enu.cwiseMax(min_pos_sigma_m);
  f.vel_std_enu = f.vel_std_enu.cwiseMax(min_vel_sigma_mps);
  if (!use_velocity) f.has_velocity = false;
  return true;
}

GnssLogReader::GnssLogReader(const std::string& path, const GnssLogFormat& format, LogIssues& issues)
    : GnssLogReader(LineReader(path), format, issues) {}

GnssLogReader::GnssLogReader(LineReader lines, const GnssLogFormat& format, LogIssues& issues)
    : lines_(std::move(lines)), fmt_(format), issues_(&issues) {
  if (!(fmt_.gap_factor > 1.0)) throw std::invalid_argument("GNSS log format: gap_factor must be > 1");
}

void GnssLogReader::malformed(const std::string& msg) { issues_->add(name(), lines_.lineNumber(), "malformed", msg); }

bool GnssLogReader::parseRtklib(std::string_view line, GnssRecord& r) {
  const std::size_t n = splitFields(line, ' ', true, fields_);
  if (n < 15) {
    malformed("expected at least 15 fields (time, lat, lon, h, Q, ns, 6 sigmas, age, ratio), found " + std::to_string(n));
    return false;
  }
  double t = 0.0;
  int y, mo, d;
  if (parseDate(fields_[0], y, mo, d)) {
    double sod = 0.0;
    if (!parseClock(fields_[1], sod)) {
      malformed("bad time '" + std::string(sv(fields_[1])) + "'");
      return false;
    }
    t = daysFromCivilSeconds(y, mo, d) + sod;
  } else {
    long week = 0;
    double tow = 0.0;
    if (!parseInt(fields_[0], week) || !parseDouble(fields_[1], tow) || week < 0 || tow < 0.0 || tow >= kWeek) {
      malformed("bad time '" + std::string(sv(fields_[0])) + " " + std::string(sv(fields_[1])) + "'");
      return false;
    }
    t = kGpsEpochUnix + kWeek * static_cast<double>(week) + tow;
  }
  double v[19];
  const std::size_t want = n >= 21 ? 19 : 13;
  if (!parseNumbers(2, want, v)) return false;
  if (std::abs(v[0]) > 90.0 || std::abs(v[1]) > 360.0) {
    malformed("latitude/longitude out of range (only lat/lon in degrees is read)");
    return false;
  }
  r = GnssRecord{};
  r.rtklib = true;
  r.fix.t = t + fmt_.time_offset_s;
  r.fix.lat = v[0] * kDeg;
  r.fix.lon = v[1] * kDeg;
  r.fix.h = v[2];
  r.quality = static_cast<int>(v[3]);
  const Eigen::Vector3d sd_enu(v[6], v[5], v[7]);  // sdn sde sdu -> E, N, U
  r.has_pos_sigma = (sd_enu.array() > 0.0).all();
  if (r.has_pos_sigma) r.fix.pos_std_enu = sd_enu;
  r.fix.has_velocity = want == 19;
  if (r.fix.has_velocity) {
    r.fix.v_l = Eigen::Vector3d(v[14], v[13], v[15]);  // vn ve vu -> E, N, U
    const Eigen::Vector3d sdv(v[17], v[16], v[18]);
    r.has_vel_sigma = (sdv.array() > 0.0).all();
    if (r.has_vel_sigma) r.fix.vel_std_enu = sdv;
  }
  return true;
}

bool GnssLogReader::parseNumbers(std::size_t first, std::size_t count, double* v) {
  for (std::size_t i = 0; i < count; ++i)
    if (!parseDouble(fields_[first + i], v[i])) {
      malformed("field " + std::to_string(first + i) + " '" + std::string(sv(fields_[first + i])) + "' is not a number");
      return false;
    }
  return true;
}

bool GnssLogReader::parseI2nav(std::string_view line, GnssRecord& r) {
  const std::size_t n = splitFields(line, ' ', true, fields_);
  if (n != 7 && n != 13) {
    malformed("expected 7 or 13 fields, found " + std::to_string(n));
    return false;
  }
  double v[13];
  if (!parseNumbers(0, n, v)) return false;
  r = GnssRecord{};
  r.fix.t = v[0] + fmt_.time_offset_s;
  r.fix.lat = v[1] * kDeg;
  r.fix.lon = v[2] * kDeg;
  r.fix.h = v[3];
  r.fix.pos_std_enu = Eigen::Vector3d(v[5], v[4], v[6]);  // std N E D -> E, N, U
  r.has_pos_sigma = (r.fix.pos_std_enu.array() > 0.0).all();
  r.fix.has_velocity = n == 13;
  if (r.fix.has_velocity) {
    r.fix.v_l = Eigen::Vector3d(v[8], v[7], -v[9]);  // vN vE vD -> E, N, U
    r.fix.vel_std_enu = Eigen::Vector3d(v[11], v[10], v[12]);
    r.has_vel_sigma = (r.fix.vel_std_enu.array() > 0.0).all();
  }
  return true;
}

bool GnssLogReader::parseCsv(std::string_view line, GnssRecord& r) {
  const std::size_t n = splitFields(line, ',', false, fields_);
  if (n != 4 && n != 7 && n != 10 && n != 13) {
    malformed("expected 4, 7, 10 or 13 fields (t, lat, lon, h[, sd_enu[, v_enu[, sd_v_enu]]]), found " + std::to_string(n));
    return false;
  }
  double v[13];
  if (!parseNumbers(0, n, v)) return false;
  r = GnssRecord{};
  r.fix.t = v[0] + fmt_.time_offset_s;
  r.fix.lat = v[1] * kDeg;
  r.fix.lon = v[2] * kDeg;
  r.fix.h = v[3];
  if (n >= 7) {
    r.fix.pos_std_enu = Eigen::Vector3d(v[4], v[5], v[6]);
    r.has_pos_sigma = (r.fix.pos_std_enu.array() > 0.0).all();
  }
  r.fix.has_velocity = n >= 10;
  if (n >= 10) r.fix.v_l = Eigen::Vector3d(v[7], v[8], v[9]);
  if (n == 13) {
    r.fix.vel_std_enu = Eigen::Vector3d(v[10], v[11], v[12]);
    r.has_vel_sigma = (r.fix.vel_std_enu.array() > 0.0).all();
  }
  return true;
}

bool GnssLogReader::flushNmea(GnssRecord& out) {
  NmeaEpoch& e = nmea_;
  const bool ok = e.active && e.has_gga;
  if (ok) {
    out = e.rec;
    // Without an RMC date the time is the time of day, rolled over at midnight.
    double tod = e.tod;
    if (nmea_date_s_ == 0.0) {
      if (nmea_last_tod_ >= 0.0 && tod < nmea_last_tod_ - 43200.0) nmea_day_roll_s_ += 86400.0;
      tod += nmea_day_roll_s_;
    }
    nmea_last_tod_ = e.tod;
    out.fix.t = nmea_date_s_ + tod + fmt_.leap_seconds + fmt_.time_offset_s;
    out.fix.has_velocity = e.has_vel;
  }
  e = NmeaEpoch{};
  return ok;
}

bool GnssLogReader::nmeaSentence(std::string_view line, GnssRecord& out) {
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  const std::size_t dollar = line.find('$');
  if (dollar == std::string_view::npos) {
    malformed("not an NMEA sentence (no '$')");
    return false;
  }
  line.remove_prefix(dollar + 1);
  const std::size_t star = line.find('*');
  if (star != std::string_view::npos) {
    if (star + 3 != line.size() || hexDigit(line[star + 1]) < 0 || hexDigit(line[star + 2]) < 0) {
      malformed("bad checksum field");
      return false;
    }
    unsigned x = 0;
    for (std::size_t i = 0; i < star; ++i) x ^= static_cast<unsigned char>(line[i]);
    const unsigned want = static_cast<unsigned>(hexDigit(line[star + 1]) * 16 + hexDigit(line[star + 2]));
    if (x != want) {
      malformed("checksum mismatch");
      return false;
    }
    line = line.substr(0, star);
  }
  const std::size_t n = splitFields(line, ',', false, fields_);
  if (n == 0 || fields_[0].size() != 5) {
    malformed("bad sentence address");
    return false;
  }
  const std::string_view type = fields_[0].substr(2);
  auto startEpoch = [&](double tod) {
    bool completed = false;
    if (nmea_.active && std::abs(nmea_.tod - tod) > 1e-3) completed = flushNmea(out);
    if (!nmea_.active) {
      nmea_.active = true;
      nmea_.tod = tod;
      nmea_.rec = GnssRecord{};
      nmea_.rec.fix.has_velocity = false;
    }
    return completed;
  };
  auto velocity = [&](std::string_view speed_kn, std::string_view course_deg) {
    double s = 0.0, c = 0.0;
    if (!parseDouble(speed_kn, s)) return;
    if (!parseDouble(course_deg, c)) {
      if (s > 0.1) return;  // a course is needed once moving; at rest it may be empty
      c = 0.0;
    }
    const double v = s * kKnot;
    nmea_.rec.fix.v_l = Eigen::Vector3d(v * std::sin(c * kDeg), v * std::cos(c * kDeg), 0.0);
    nmea_.has_vel = true;
  };
  if (type == "GGA") {
    double tod = 0.0;
    if (n < 12 || !parseNmeaTime(fields_[1], tod)) {
      malformed("GGA: expected 14 fields with a time");
      return false;
    }
    long q = 0;
    if (!parseInt(fields_[6], q)) {
      malformed("GGA: bad fix quality");
      return false;
    }
    const bool completed = startEpoch(tod);
    if (q == 0) {
      issues_->add(name(), lines_.lineNumber(), "no_fix", "GGA without a fix (quality 0)");
      return completed;
    }
    double lat = 0.0, lon = 0.0, alt = 0.0, sep = 0.0, hdop = 0.0;
    if (!parseNmeaAngle(fields_[2], fields_[3], 2, lat) || !parseNmeaAngle(fields_[4], fields_[5], 3, lon) ||
        !parseDouble(fields_[9], alt)) {
      malformed("GGA: bad position");
      return completed;
    }
    if (!parseDouble(fields_[11], sep)) sep = 0.0;  // no separation: the height is taken as ellipsoidal
    if (!parseDouble(fields_[8], hdop)) hdop = 0.0;
    GnssRecord& r = nmea_.rec;
    r.fix.lat = lat;
    r.fix.lon = lon;
    r.fix.h = alt + sep;  // height above the ellipsoid = above the geoid + geoid separation
    r.quality = static_cast<int>(q);
    r.hdop = hdop;
    r.line = lines_.lineNumber();
    nmea_.has_gga = true;
    return completed;
  }
  if (type == "RMC") {
    double tod = 0.0;
    long date = 0;
    if (n < 10 || !parseNmeaTime(fields_[1], tod) || fields_[9].size() != 6 || !parseInt(fields_[9], date)) {
      malformed("RMC: expected a time and a ddmmyy date");
      return false;
    }
    const int dd = static_cast<int>(date / 10000), mm = static_cast<int>((date / 100) % 100), yy = static_cast<int>(date % 100);
    if (dd < 1 || dd > 31 || mm < 1 || mm > 12) {
      malformed("RMC: bad date");
      return false;
    }
    const bool completed = startEpoch(tod);
    nmea_date_s_ = daysFromCivilSeconds(2000 + yy, mm, dd);
    if (fields_[2] == "A") velocity(fields_[7], fields_[8]);
    return completed;
  }
  if (type == "VTG") {
    if (n < 8) {
      malformed("VTG: expected 9 fields");
      return false;
    }
    if (nmea_.active) velocity(fields_[5], fields_[1]);
    return false;
  }
  return false;  // other sentences (GSA, GSV, ...) are not used
}

bool GnssLogReader::readOne(GnssRecord& r) {
  std::string_view line;
  while (lines_.next(line)) {
    const std::size_t ln = lines_.lineNumber();
    switch (fmt_.type) {
      case GnssLogType::kRtklibPos:
        if (isBlankOrComment(line, "%#")) continue;
        if (parseRtklib(line, r)) {
          r.line = ln;
          return true;
        }
        break;
      case GnssLogType::kI2nav:
        if (isBlankOrComment(line, "#%")) continue;
        if (parseI2nav(line, r)) {
          r.line = ln;
          return true;
        }
        break;
      case GnssLogType::kCsv:
        if (ln <= static_cast<std::size_t>(fmt_.header_lines) || isBlankOrComment(line, "#")) continue;
        if (parseCsv(line, r)) {
          r.line = ln;
          return true;
        }
        break;
      case GnssLogType::kNmea:
        if (isBlankOrComment(line, "#")) continue;
        if (nmeaSentence(line, r)) return true;
        break;
    }
  }
  if (fmt_.type == GnssLogType::kNmea && flushNmea(r)) return true;
  return false;
}

bool GnssLogReader::next(GnssRecord& r) {
  while (readOne(r)) {
    const double t = r.fix.t;
    if (have_prev_) {
      const double dt = t - t_prev_;
      if (dt == 0.0) {
        issues_->add(name(), r.line, "duplicate_time", "fix time repeats the previous fix; dropped");
        continue;
      }
      if (dt < 0.0) {
        issues_->add(name(), r.line, "backwards_time", "fix is " + std::to_string(-dt) + " s before the previous fix; dropped");
        continue;
      }
      if (nominal_dt_ > 0.0 && dt > fmt_.gap_factor * nominal_dt_)
        issues_->add(name(), r.line, "gap", "gap of " + std::to_string(dt) + " s before this fix");
      else
        nominal_dt_ = nominal_dt_ > 0.0 ? 0.95 * nominal_dt_ + 0.05 * dt : dt;
    }
    have_prev_ = true;
    t_prev_ = t;
    return true;
  }
  return false;
}

}  // namespace replay
