// Progress line of `insmc run` on stderr: a bar with trials done, trials/s and the time left when
// stderr is a terminal, else a plain line at most every `plain_interval_s` seconds (logs stay short).
#pragma once

#include <chrono>
#include <cstdio>

namespace app {

class Progress {
 public:
  // The clock starts here; total may be 0 until the first update() tells it.
  Progress(int total, bool terminal, std::FILE* out = stderr, double plain_interval_s = 5.0);
  void update(int done, int total);  // trials done so far, of total
  void finish();          // final line (newline after the bar)

 private:
  int total_;
  bool terminal_;
  std::FILE* out_;
  double interval_s_;
  std::chrono::steady_clock::time_point t0_, last_;
  int done_ = 0;
  bool finished_ = false;
};

}  // namespace app
