#include "replay/odometer_log.hpp"

#include <algorithm>

#include "sim/scenario_io.hpp"

namespace replay {

OdometerLogFormat readOdometerLogFormat(sim::yamlio::MapReader& m) {
  OdometerLogFormat f;
  if (auto d = m.string("delimiter")) {
    if (*d == "whitespace") f.whitespace = true;
    else if (d->size() == 1) f.delimiter = (*d)[0];
    else m.fail("delimiter", "must be one character or \"whitespace\"");
  }
  if (auto c = m.map("columns")) {
    if (auto t = c->integer("time", 0, static_cast<std::int64_t>(kMaxFields) - 1)) f.time_column = static_cast<int>(*t);
    const bool has_d = c->has("distance"), has_s = c->has("speed");
    if (has_d == has_s) c->fail(has_d ? "speed" : "distance", "give exactly one of distance (cumulative, m) and speed (m/s)");
    if (auto d = c->integer("distance", 0, static_cast<std::int64_t>(kMaxFields) - 1)) f.value_column = static_cast<int>(*d);
    if (auto s = c->integer("speed", 0, static_cast<std::int64_t>(kMaxFields) - 1)) {
      f.value_column = static_cast<int>(*s);
      f.cumulative = false;
    }
    c->finish();
  }
  if (auto o = m.number("time_offset_s", sim::yamlio::Range::closed(-1e10, 1e10))) f.time_offset_s = *o;
  return f;
}

OdometerLogReader::OdometerLogReader(LineReader lines, const OdometerLogFormat& format, LogIssues& issues)
    : lines_(std::move(lines)), fmt_(format), issues_(&issues), name_(lines_.name()) {}

bool OdometerLogReader::next(nav::OdometerMeasurement& m) {
  std::string_view line;
  const std::size_t need = static_cast<std::size_t>(std::max(fmt_.time_column, fmt_.value_column)) + 1;
  while (lines_.next(line)) {
    const std::size_t ln = lines_.lineNumber();
    if (isBlankOrComment(line, "#%")) continue;
    const std::size_t n = splitFields(line, fmt_.delimiter, fmt_.whitespace, fields_);
    double t = 0.0, v = 0.0;
    if (n < need || !parseDouble(fields_[static_cast<std::size_t>(fmt_.time_column)], t) ||
        !parseDouble(fields_[static_cast<std::size_t>(fmt_.value_column)], v)) {
      // A header line is the common first line of a CSV: it is a problem like any other, counted.
      issues_->add(name_, ln, "malformed", "expected a time and a " + std::string(fmt_.cumulative ? "distance" : "speed") +
                                               " in columns " + std::to_string(fmt_.time_column) + " and " +
                                               std::to_string(fmt_.value_column));
      continue;
    }
    t += fmt_.time_offset_s;
    if (have_prev_ && !(t > t_prev_)) {
      issues_->add(name_, ln, t == t_prev_ ? "duplicate_time" : "backwards_time", "odometer time does not increase; dropped");
      continue;
    }
    if (!have_prev_) {
      have_prev_ = true;
      t_prev_ = t;
      d_prev_ = v;
      continue;
    }
    m.t0 = t_prev_;
    m.t1 = t;
    m.distance = fmt_.cumulative ? v - d_prev_ : v * (t - t_prev_);
    t_prev_ = t;
    d_prev_ = v;
    return true;
  }
  return false;
}

}  // namespace replay
