#include "replay/reference_log.hpp"

#include <numbers>
#include <stdexcept>

#include "sim/scenario_io.hpp"

namespace replay {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

ReferenceLogFormat readReferenceLogFormat(sim::yamlio::MapReader& m) {
  using sim::yamlio::Range;
  ReferenceLogFormat f;
  if (auto t = m.choice("format", {"i2nav_nav", "rtklib_pos"}, "reference log format"))
    f.type = *t == "i2nav_nav" ? ReferenceLogType::kI2navNav : ReferenceLogType::kRtklibPos;
  if (auto o = m.number("time_offset_s", Range::closed(-1e10, 1e10))) f.time_offset_s = *o;
  if (auto q = m.integer("max_quality", 0, 9)) f.max_quality = static_cast<int>(*q);
  f.at_antenna = f.type == ReferenceLogType::kRtklibPos;
  if (auto i = m.number("interval_s", Range::nonNegative())) f.interval_s = *i;
  return f;
}

ReferenceLogReader::ReferenceLogReader(const std::string& path, const ReferenceLogFormat& format, LogIssues& issues)
    : ReferenceLogReader(LineReader(path), format, issues) {}

ReferenceLogReader::ReferenceLogReader(LineReader lines, const ReferenceLogFormat& format, LogIssues& issues)
    : fmt_(format), issues_(&issues), name_(lines.name()) {
  if (fmt_.type == ReferenceLogType::kRtklibPos) {
    GnssLogFormat g;
    g.type = GnssLogType::kRtklibPos;
    g.time_offset_s = fmt_.time_offset_s;
    rtklib_ = std::make_unique<GnssLogReader>(std::move(lines), g, issues);
  } else {
    lines_ = std::make_unique<LineReader>(std::move(lines));
  }
}

bool ReferenceLogReader::next(ReferenceRecord& r) {
  if (rtklib_) {
    GnssRecord g;
    while (rtklib_->next(g)) {
      if (fmt_.max_quality > 0 && g.quality > fmt_.max_quality) continue;
      r = ReferenceRecord{};
      r.t = g.fix.t;
      r.line = g.line;
      r.lat = g.fix.lat;
      r.lon = g.fix.lon;
      r.h = g.fix.h;
      r.has_velocity = g.fix.has_velocity;
      r.v_l = g.fix.v_l;
      if (g.has_pos_sigma) r.pos_std_enu = g.fix.pos_std_enu;
      r.quality = g.quality;
      return true;
    }
    return false;
  }
  std::string_view line;
  while (lines_->next(line)) {
    const std::size_t ln = lines_->lineNumber();
    if (isBlankOrComment(line, "#%")) continue;
    const std::size_t n = splitFields(line, ' ', true, fields_);
    if (n < 11) {
      issues_->add(name_, ln, "malformed", "expected 11 fields (week sow lat lon h vN vE vD roll pitch yaw), found " +
                                               std::to_string(n));
      continue;
    }
    double v[11];
    bool ok = true;
    for (std::size_t i = 0; i < 11 && ok; ++i) ok = parseDouble(fields_[i], v[i]);
    if (!ok) {
      issues_->add(name_, ln, "malformed", "a field is not a number");
      continue;
    }
    const double t = v[1] + fmt_.time_offset_s;
    if (have_prev_ && t <= t_prev_) {
      issues_->add(name_, ln, t == t_prev_ ? "duplicate_time" : "backwards_time",
                   "reference time does not increase; dropped");
      continue;
    }
    have_prev_ = true;
    t_prev_ = t;
    r = ReferenceRecord{};
    r.t = t;
    r.line = ln;
    r.lat = v[2] * kDeg;
    r.lon = v[3] * kDeg;
    r.h = v[4];
    r.has_velocity = true;
    r.v_l = Eigen::Vector3d(v[6], v[5], -v[7]);  // vN vE vD -> E, N, U
    r.has_attitude = true;
    r.attitude = nav::EulerAngles{v[9] * kDeg, v[8] * kDeg, nav::wrapTwoPi(v[10] * kDeg)};
    return true;
  }
  return false;
}

}  // namespace replay
