#include "bench/batch/batch_progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace usvs::bench {

std::string clock_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  char buffer[32];
  if (s >= 3600) std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else std::snprintf(buffer, sizeof buffer, "%ld:%02ld", s / 60, s % 60);
  return buffer;
}

BatchProgress::BatchProgress(bool enabled, const std::string& name, long total)
    : enabled_(enabled && total > 0), tty_(isatty(STDERR_FILENO)), name_(name), total_(total), t0_(Clock::now()),
      last_(t0_) {}

void BatchProgress::tick(const TrialRow& row) {
  ++done_;
  succeeded_ += trial_succeeded(row);
  errors_ += row.status == "error";
  if (!enabled_) return;
  const auto now = Clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  if (tty_) {
    if (since_last >= 0.1 || done_ == total_) draw(now, true);
  } else if (done_ == total_ || since_last >= 30 || done_ * 10 / total_ > printed_tenths_) {
    printed_tenths_ = done_ * 10 / total_;
    draw(now, false);
  }
}

void BatchProgress::finish() {
  if (enabled_ && tty_) std::fputc('\n', stderr);
}

void BatchProgress::draw(Clock::time_point now, bool bar) {
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - t0_).count();
  const double rate = elapsed > 0 ? done_ / elapsed : 0;
  const double eta = rate > 0 ? (total_ - done_) / rate : NAN;
  const double fraction = static_cast<double>(done_) / total_;
  char stats[256];
  std::snprintf(stats, sizeof stats, "%ld/%ld %3.0f%% %.1f trials/s ETA %s | success %.1f%%%s", done_, total_,
                100 * fraction, rate, clock_text(eta).c_str(), 100.0 * succeeded_ / done_,
                errors_ ? (" | " + std::to_string(errors_) + " errors").c_str() : "");
  if (bar) {
    constexpr int width = 28;
    const int filled = static_cast<int>(fraction * width);
    std::string b(filled, '#');
    b.resize(width, '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %s", name_.c_str(), b.c_str(), stats);
  } else {
    std::fprintf(stderr, "%s: %s\n", name_.c_str(), stats);
  }
  std::fflush(stderr);
}

}  // namespace usvs::bench
