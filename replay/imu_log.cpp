#include "replay/imu_log.hpp"

#include <cstdio>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/imu_profiles.hpp"
#include "sim/scenario_io.hpp"

namespace replay {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

template <class E>
E fromName(std::string_view name, const std::vector<std::string>& names, const std::vector<E>& values,
           const char* what) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (name == names[i]) return values[i];
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw std::invalid_argument(std::string("unknown ") + what + " '" + std::string(name) + "' (one of: " + list + ")");
}

// PS-MPU-6000A-00 rev 3.4 (references.md): accelerometer 16384/8192/4096/2048 LSB/g for
// +-2/4/8/16 g; gyroscope 131/65.5/32.8/16.4 LSB/(deg/s) for +-250/500/1000/2000 deg/s.
double accelLsbPerG(int full_scale_g) {
  switch (full_scale_g) {
    case 2: return 16384.0;
    case 4: return 8192.0;
    case 8: return 4096.0;
    case 16: return 2048.0;
    default: return 0.0;
  }
}
double gyroLsbPerDps(int full_scale_dps) {
  switch (full_scale_dps) {
    case 250: return 131.0;
    case 500: return 65.5;
    case 1000: return 32.8;
    case 2000: return 16.4;
    default: return 0.0;
  }
}

}  // namespace

const std::vector<std::string>& imuLogTypeNames() {
  static const std::vector<std::string> v = {"csv", "i2nav"};
  return v;
}
const std::vector<std::string>& accelUnitNames() {
  static const std::vector<std::string> v = {"mps2", "g", "counts"};
  return v;
}
const std::vector<std::string>& gyroUnitNames() {
  static const std::vector<std::string> v = {"rad_s", "deg_s", "counts"};
  return v;
}
const std::vector<std::string>& timeUnitNames() {
  static const std::vector<std::string> v = {"s", "ms", "us", "ns"};
  return v;
}

ImuLogType imuLogTypeFromName(std::string_view n) {
  return fromName<ImuLogType>(n, imuLogTypeNames(), {ImuLogType::kCsv, ImuLogType::kI2nav}, "IMU log format");
}
AccelUnit accelUnitFromName(std::string_view n) {
  return fromName<AccelUnit>(n, accelUnitNames(), {AccelUnit::kMps2, AccelUnit::kG, AccelUnit::kCounts},
                             "accelerometer unit");
}
GyroUnit gyroUnitFromName(std::string_view n) {
  return fromName<GyroUnit>(n, gyroUnitNames(), {GyroUnit::kRadPerS, GyroUnit::kDegPerS, GyroUnit::kCounts},
                            "gyroscope unit");
}
double timeScaleFromName(std::string_view n) {
  return fromName<double>(n, timeUnitNames(), {1.0, 1e-3, 1e-6, 1e-9}, "time unit");
}

void validateImuLogFormat(const ImuLogFormat& f) {
  auto bad = [](const std::string& field, const std::string& msg) {
    throw std::invalid_argument("IMU log format: " + field + ": " + msg);
  };
  if (f.type == ImuLogType::kCsv) {
    if (f.delimiter != "whitespace" && f.delimiter.size() != 1)
      bad("delimiter", "must be one character or \"whitespace\", not \"" + f.delimiter + "\"");
    if (f.header_lines < 0) bad("header_lines", "must be >= 0");
    auto col = [&](const std::string& name, int c) {
      if (c < 0 || c >= static_cast<int>(kMaxFields)) bad(name, "column must be in [0, " + std::to_string(kMaxFields - 1) + "]");
    };
    col("columns.time", f.time_column);
    for (int i = 0; i < 3; ++i) {
      col("columns.accel", f.accel_columns[static_cast<std::size_t>(i)]);
      col("columns.gyro", f.gyro_columns[static_cast<std::size_t>(i)]);
    }
    if (!(f.time_scale > 0.0) || !std::isfinite(f.time_scale)) bad("time_unit", "time scale must be > 0");
    if (f.accel_unit == AccelUnit::kCounts && accelLsbPerG(f.accel_full_scale_g) == 0.0)
      bad("accel_full_scale_g", "must be 2, 4, 8 or 16 (MPU-6050 AFS_SEL), not " + std::to_string(f.accel_full_scale_g));
    if (f.gyro_unit == GyroUnit::kCounts && gyroLsbPerDps(f.gyro_full_scale_dps) == 0.0)
      bad("gyro_full_scale_dps",
          "must be 250, 500, 1000 or 2000 (MPU-6050 FS_SEL), not " + std::to_string(f.gyro_full_scale_dps));
  }
  if (!(f.gap_factor > 1.0)) bad("gap_factor", "must be > 1");
  if (!(f.clock_jump > 0.0) || !std::isfinite(f.clock_jump)) bad("clock_jump_s", "must be > 0");
  if (!(f.max_rate >= 0.0) || !std::isfinite(f.max_rate)) bad("max_rate_dps", "must be >= 0");
  if (!(f.max_specific_force >= 0.0) || !std::isfinite(f.max_specific_force)) bad("max_accel_g", "must be >= 0");
  if (!(f.nominal_interval >= 0.0) || !std::isfinite(f.nominal_interval)) bad("nominal_interval_s", "must be >= 0");
}

ImuLogFormat readImuLogFormat(sim::yamlio::MapReader& m) {
  using sim::yamlio::Range;
  ImuLogFormat f;
  if (auto t = m.choice("format", imuLogTypeNames(), "IMU log format")) f.type = imuLogTypeFromName(*t);
  if (f.type == ImuLogType::kI2nav)
    for (const char* k : {"delimiter", "header_lines", "columns", "time_unit", "accel_unit", "gyro_unit", "accel_full_scale_g",
                          "gyro_full_scale_dps"})
      if (m.has(k))
        m.fail(k, "is a csv key: an i2nav log has fixed columns and units (sow, then increments in rad and m/s, "
                  "forward-right-down)");
  if (auto d = m.string("delimiter")) {
    if (*d != "whitespace" && d->size() != 1) m.fail("delimiter", "must be one character or \"whitespace\"");
    f.delimiter = *d;
  }
  if (auto n = m.integer("header_lines", 0, 1000000)) f.header_lines = static_cast<int>(*n);
  if (auto c = m.map("columns")) {
    const double hi = static_cast<double>(kMaxFields - 1);
    if (auto t = c->integer("time", 0, static_cast<std::int64_t>(kMaxFields - 1))) f.time_column = static_cast<int>(*t);
    auto triple = [&](const char* key, std::array<int, 3>& out) {
      if (auto v = c->vector3(key, Range::closed(0.0, hi), 1.0, false)) {
        for (int i = 0; i < 3; ++i) {
          const double x = (*v)(i);
          if (x != std::floor(x)) c->fail(key, "column indices must be integers");
          out[static_cast<std::size_t>(i)] = static_cast<int>(x);
        }
      }
    };
    triple("accel", f.accel_columns);
    triple("gyro", f.gyro_columns);
    c->finish();
  }
  if (auto u = m.choice("time_unit", timeUnitNames(), "time unit")) f.time_scale = timeScaleFromName(*u);
  if (auto u = m.choice("accel_unit", accelUnitNames(), "accelerometer unit")) f.accel_unit = accelUnitFromName(*u);
  if (auto u = m.choice("gyro_unit", gyroUnitNames(), "gyroscope unit")) f.gyro_unit = gyroUnitFromName(*u);
  if (auto a = m.integer("accel_full_scale_g", 1, 64)) {
    if (accelLsbPerG(static_cast<int>(*a)) == 0.0) m.fail("accel_full_scale_g", "must be 2, 4, 8 or 16 (MPU-6050 AFS_SEL)");
    f.accel_full_scale_g = static_cast<int>(*a);
  }
  if (auto g = m.integer("gyro_full_scale_dps", 1, 10000)) {
    if (gyroLsbPerDps(static_cast<int>(*g)) == 0.0)
      m.fail("gyro_full_scale_dps", "must be 250, 500, 1000 or 2000 (MPU-6050 FS_SEL)");
    f.gyro_full_scale_dps = static_cast<int>(*g);
  }
  if (auto g = m.number("gap_factor", Range{1.0, 1e6, true, false})) f.gap_factor = *g;
  if (auto n = m.number("nominal_interval_s", Range::positive())) f.nominal_interval = *n;
  if (auto n = m.number("clock_jump_s", Range::positive())) f.clock_jump = *n;
  if (auto n = m.number("max_rate_dps", Range::positive(), kDeg)) f.max_rate = *n;
  if (auto n = m.number("max_accel_g", Range::positive(), sim::kStandardGravity)) f.max_specific_force = *n;
  return f;
}

double accelToSi(const ImuLogFormat& f) {
  switch (f.accel_unit) {
    case AccelUnit::kMps2: return 1.0;
    case AccelUnit::kG: return sim::kStandardGravity;
    case AccelUnit::kCounts: return sim::kStandardGravity / accelLsbPerG(f.accel_full_scale_g);
  }
  return 1.0;
}

double gyroToSi(const ImuLogFormat& f) {
  switch (f.gyro_unit) {
    case GyroUnit::kRadPerS: return 1.0;
    case GyroUnit::kDegPerS: return kDeg;
    case GyroUnit::kCounts: return kDeg / gyroLsbPerDps(f.gyro_full_scale_dps);
  }
  return 1.0;
}

nav::ImuIncrement toIncrement(const ImuRecord& r, const Eigen::Matrix3d& R_bs) {
  nav::ImuIncrement inc;
  inc.t = r.t;
  inc.dt = r.dt;
  if (r.increments) {
    const double scale = r.own_dt > 0.0 ? r.dt / r.own_dt : 1.0;  // 1 unless a dropped record is bridged
    inc.dtheta_b = R_bs * (r.gyro * scale);
    inc.dvel_b = R_bs * (r.accel * scale);
  } else {
    inc.dtheta_b = R_bs * (r.gyro * r.dt);
    inc.dvel_b = R_bs * (r.accel * r.dt);
  }
  return inc;
}

ImuLogReader::ImuLogReader(const std::string& path, const ImuLogFormat& format, LogIssues& issues)
    : ImuLogReader(LineReader(path), format, issues) {}

ImuLogReader::ImuLogReader(LineReader lines, const ImuLogFormat& format, LogIssues& issues)
    : lines_(std::move(lines)), fmt_(format), issues_(&issues) {
  validateImuLogFormat(fmt_);
  if (fmt_.type == ImuLogType::kI2nav) {
    whitespace_ = true;
    needed_fields_ = 7;
  } else {
    whitespace_ = fmt_.delimiter == "whitespace";
    delim_ = whitespace_ ? ' ' : fmt_.delimiter[0];
    int mx = fmt_.time_column;
    for (int c : fmt_.accel_columns) mx = std::max(mx, c);
    for (int c : fmt_.gyro_columns) mx = std::max(mx, c);
    needed_fields_ = mx + 1;
    accel_si_ = accelToSi(fmt_);
    gyro_si_ = gyroToSi(fmt_);
  }
  if (fmt_.nominal_interval > 0.0) {
    nominal_dt_ = fmt_.nominal_interval;
    learn_nominal_ = false;
  }
  max_rate_ = fmt_.max_rate > 0.0 ? fmt_.max_rate : 2000.0 * kDeg;
  max_force_ = fmt_.max_specific_force > 0.0 ? fmt_.max_specific_force : 16.0 * sim::kStandardGravity;
}

bool ImuLogReader::parse(std::string_view line, double& t, Eigen::Vector3d& gyro, Eigen::Vector3d& accel) {
  const std::size_t n = splitFields(line, delim_, whitespace_, fields_);
  auto malformed = [&](const std::string& msg) {
    issues_->add(name(), lines_.lineNumber(), "malformed", msg);
    return false;
  };
  if (n < static_cast<std::size_t>(needed_fields_))
    return malformed("expected at least " + std::to_string(needed_fields_) + " fields, found " + std::to_string(n));
  auto num = [&](int col, double& v) {
    if (parseDouble(fields_[static_cast<std::size_t>(col)], v)) return true;
    malformed("field " + std::to_string(col) + " '" + std::string(fields_[static_cast<std::size_t>(col)].substr(0, 32)) +
              "' is not a finite number");
    return false;
  };
  if (fmt_.type == ImuLogType::kI2nav) {
    if (!num(0, t)) return false;
    for (int i = 0; i < 3; ++i)
      if (!num(1 + i, gyro(i)) || !num(4 + i, accel(i))) return false;
    return true;
  }
  if (!num(fmt_.time_column, t)) return false;
  t *= fmt_.time_scale;
  for (int i = 0; i < 3; ++i) {
    if (!num(fmt_.gyro_columns[static_cast<std::size_t>(i)], gyro(i))) return false;
    if (!num(fmt_.accel_columns[static_cast<std::size_t>(i)], accel(i))) return false;
  }
  gyro *= gyro_si_;
  accel *= accel_si_;
  return true;
}

bool ImuLogReader::readParsed(Parsed& p) {
  if (have_peek_) {
    have_peek_ = false;
    p = peek_;
    return true;
  }
  std::string_view line;
  const bool incr = fmt_.type == ImuLogType::kI2nav;
  while (lines_.next(line)) {
    const std::size_t ln = lines_.lineNumber();
    if (fmt_.type == ImuLogType::kCsv && ln <= static_cast<std::size_t>(fmt_.header_lines)) continue;
    if (isBlankOrComment(line, "#%")) continue;
    if (!parse(line, p.t, p.gyro, p.accel)) continue;
    p.line = ln;
    // The interval the values cover: since the line before, when that step is regular.
    const double step = have_last_raw_ ? p.t - t_last_raw_ : 0.0;
    const double regular = nominal_dt_ > 0.0 ? nominal_dt_ : step;
    p.own_dt = step > 0.0 && step <= fmt_.clock_jump ? step : regular;
    have_last_raw_ = true;
    t_last_raw_ = p.t;
    // What the sensor can report: beyond it the value is corrupt, at it the sensor saturated.
    const double rate = incr ? (p.own_dt > 0.0 ? p.gyro.cwiseAbs().maxCoeff() / p.own_dt : 0.0) : p.gyro.cwiseAbs().maxCoeff();
    const double force = incr ? (p.own_dt > 0.0 ? p.accel.cwiseAbs().maxCoeff() / p.own_dt : 0.0) : p.accel.cwiseAbs().maxCoeff();
    if (rate > 1.02 * max_rate_ || force > 1.02 * max_force_) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "%s %.6g %s beyond what the sensor reports (%.6g %s; imu_log.max_rate_dps / max_accel_g); dropped",
                    rate > 1.02 * max_rate_ ? "angular rate" : "specific force",
                    rate > 1.02 * max_rate_ ? rate / kDeg : force / sim::kStandardGravity,
                    rate > 1.02 * max_rate_ ? "deg/s" : "g",
                    rate > 1.02 * max_rate_ ? max_rate_ / kDeg : max_force_ / sim::kStandardGravity,
                    rate > 1.02 * max_rate_ ? "deg/s" : "g");
      issues_->add(name(), ln, "out_of_range", msg);
      continue;
    }
    if (fmt_.limits_are_full_scale && (rate >= 0.98 * max_rate_ || force >= 0.98 * max_force_))
      issues_->add(name(), ln, "saturated", "at the sensor's full scale: the true value may be larger; kept");
    return true;
  }
  return false;
}

bool ImuLogReader::next(ImuRecord& r) {
  const bool incr = fmt_.type == ImuLogType::kI2nav;
  Parsed p;
  while (readParsed(p)) {
    const std::size_t ln = p.line;
    double t = p.t + offset_;
    if (!have_prev_) {
      have_prev_ = true;
      t_prev_ = t;
      if (incr) continue;  // the interval of the first increment is unknown
      r = ImuRecord{t, 0.0, 0.0, ln, false, p.gyro, p.accel};
      ++records_;
      return true;
    }
    double dt = t - t_prev_;
    if (dt == 0.0) {
      issues_->add(name(), ln, "duplicate_time", "time " + std::to_string(t) + " s repeats the previous record; dropped");
      continue;
    }
    if (dt < 0.0 || dt > fmt_.clock_jump) {
      // An outlier or a jump of the clock: the next record decides.
      Parsed q;
      const bool have_q = readParsed(q);
      if (have_q) {
        peek_ = q;
        have_peek_ = true;
      }
      const double tq = have_q ? q.t + offset_ : 0.0;
      const double after_prev = tq - t_prev_, after_this = tq - t;
      char msg[256];
      if (have_q && after_prev > 0.0 && after_prev <= fmt_.clock_jump) {
        std::snprintf(msg, sizeof msg, "time %.6f s is %+.6g s off its neighbours' (a time-stamp outlier); dropped", t, dt);
        issues_->add(name(), ln, dt < 0.0 ? "backwards_time" : "time_outlier", msg);
        continue;
      }
      if (have_q && after_this > 0.0 && after_this <= fmt_.clock_jump) {
        const double nominal = nominal_dt_ > 0.0 ? nominal_dt_ : after_this;
        const double shift = dt - nominal;
        offset_ -= shift;
        t -= shift;
        dt = nominal;
        p.own_dt = nominal;
        std::snprintf(msg, sizeof msg,
                      "the clock jumped by %+.6g s before this record and runs on from there: this and every later "
                      "time shifted by %+.6g s (re-synchronised)",
                      shift + nominal, -shift);
        issues_->add(name(), ln, "clock_jump", msg);
      } else {
        std::snprintf(msg, sizeof msg, "time %.6f s is %+.6g s from the previous record and no later one follows on; dropped",
                      t, dt);
        issues_->add(name(), ln, dt < 0.0 ? "backwards_time" : "time_outlier", msg);
        continue;
      }
    } else if (nominal_dt_ > 0.0 && dt > fmt_.gap_factor * nominal_dt_) {
      issues_->add(name(), ln, "gap",
                   "gap of " + std::to_string(dt) + " s (" + std::to_string(dt / nominal_dt_) +
                       " nominal intervals) before this record; bridged");
    } else if (learn_nominal_) {
      // A slow running mean of the regular intervals: robust to jitter, blind to the gaps.
      nominal_dt_ = nominal_dt_ > 0.0 ? 0.99 * nominal_dt_ + 0.01 * dt : dt;
    }
    t_prev_ = t;
    r = ImuRecord{t, dt, incr ? p.own_dt : dt, ln, incr, p.gyro, p.accel};
    ++records_;
    return true;
  }
  return false;
}

}  // namespace replay
