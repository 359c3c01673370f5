#include "app/progress.hpp"

#include <string>

namespace app {

Progress::Progress(int total, bool terminal, std::FILE* out, double plain_interval_s)
    : total_(total), terminal_(terminal), out_(out), interval_s_(plain_interval_s),
      t0_(std::chrono::steady_clock::now()), last_(t0_) {}

void Progress::update(int done, int total) {
  done_ = done;
  total_ = total;
  const auto now = std::chrono::steady_clock::now();
  const double el = std::chrono::duration<double>(now - t0_).count();
  const double rate = el > 0 ? done / el : 0.0;
  const double left = rate > 0 ? (total_ - done) / rate : 0.0;
  if (terminal_) {
    constexpr int kWidth = 30;
    const int fill = total_ > 0 ? done * kWidth / total_ : kWidth;
    std::string bar(static_cast<std::size_t>(fill), '#');
    bar.resize(kWidth, '.');
    std::fprintf(out_, "\r[%s] %d/%d trials  %.1f trials/s  %.0f s left   ", bar.c_str(), done, total_, rate, left);
    std::fflush(out_);
  } else if (std::chrono::duration<double>(now - last_).count() >= interval_s_ || done == total_) {
    std::fprintf(out_, "insmc: %d/%d trials, %.1f trials/s, %.0f s left\n", done, total_, rate, left);
    std::fflush(out_);
    last_ = now;
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (terminal_) std::fprintf(out_, "\n");
  std::fflush(out_);
}

}  // namespace app
