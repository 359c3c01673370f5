// Wheel-odometer logs for the replay: a text file of one record per line, a time and either the
// cumulative distance the counter has rolled (`distance`, metres: pulses times the nominal distance
// per pulse) or a speed (`speed`, m/s: the mean over the interval since the previous record, as a
// wheel-speed message computed from a pulse count is). Each record after the first gives one
// nav::OdometerMeasurement over (t_prev, t]. Times on the IMU log's clock (time_offset_s added).
// Malformed lines and times that do not increase are log problems (counted, never silent).
#pragma once

#include <string>

#include "nav/odometer.hpp"
#include "replay/log_text.hpp"

namespace sim::yamlio {
class MapReader;
}

namespace replay {

struct OdometerLogFormat {
  char delimiter = ',';
  bool whitespace = false;  // split on blanks and tabs instead of the delimiter
  int time_column = 0;
  int value_column = 1;
  bool cumulative = true;  // the value is a cumulative distance [m]; false: a speed [m/s]
  double time_offset_s = 0.0;
};

// The format keys of an odometer_log: block: delimiter (a character, or "whitespace"), columns
// {time, distance | speed} (0-based), time_offset_s.
OdometerLogFormat readOdometerLogFormat(sim::yamlio::MapReader& m);

class OdometerLogReader {
 public:
  OdometerLogReader(LineReader lines, const OdometerLogFormat& format, LogIssues& issues);
  // The next interval; false at the end of the log.
  bool next(nav::OdometerMeasurement& m);

 private:
  LineReader lines_;
  OdometerLogFormat fmt_;
  LogIssues* issues_;
  std::string name_;
  Fields fields_{};
  bool have_prev_ = false;
  double t_prev_ = 0.0, d_prev_ = 0.0;
};

}  // namespace replay
