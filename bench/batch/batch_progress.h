// A batch run's progress on stderr: a bar redrawn in place on a terminal, a plain line every 10 %
// (or 30 s) otherwise (a cluster job's log), with the rate, the ETA and the success so far.
#pragma once

#include <chrono>
#include <string>

#include "bench/batch/batch_results.h"

namespace usvs::bench {

// h:mm:ss, or m:ss under an hour; "--:--" when unknown.
std::string clock_text(double seconds);

class BatchProgress {
 public:
  BatchProgress(bool enabled, const std::string& name, long total);
  void tick(const TrialRow& row);
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  void draw(Clock::time_point now, bool bar);

  const bool enabled_, tty_;
  const std::string name_;
  const long total_;
  const Clock::time_point t0_;
  Clock::time_point last_;
  long done_ = 0, succeeded_ = 0, errors_ = 0, printed_tenths_ = 0;
};

}  // namespace usvs::bench
