#include "bench/batch/batch_progress.h"

#include <gtest/gtest.h>

#include <cmath>

namespace usvs::bench {
namespace {

TEST(BatchProgress, ClockTextIsMinutesOrHours) {
  EXPECT_EQ(clock_text(0), "0:00");
  EXPECT_EQ(clock_text(59.6), "1:00");
  EXPECT_EQ(clock_text(3599), "59:59");
  EXPECT_EQ(clock_text(3661), "1:01:01");
  EXPECT_EQ(clock_text(NAN), "--:--");
  EXPECT_EQ(clock_text(-1), "--:--");
}

// Off a terminal (a cluster job's log) it prints a line at every tenth of the trials and at the
// end, counting successes and errors.
TEST(BatchProgress, PrintsALineEveryTenthOffATerminal) {
  testing::internal::CaptureStderr();
  {
    BatchProgress progress(true, "bench x", 20);
    TrialRow ok, failed, error;
    ok.outcome = "recovered";
    failed.outcome = "target_lost";
    error.status = "error";
    for (int k = 0; k < 20; ++k) progress.tick(k == 3 ? error : k % 2 ? failed : ok);
    progress.finish();
  }
  const std::string text = testing::internal::GetCapturedStderr();
  int lines = 0;
  for (char c : text) lines += c == '\n';
  EXPECT_EQ(lines, 10) << text;  // 2, 4, ..., 20 of 20
  EXPECT_NE(text.find("bench x: 20/20 100%"), std::string::npos) << text;
  EXPECT_NE(text.find("success 50.0% | 1 errors"), std::string::npos) << text;  // the even trials recovered
  testing::internal::CaptureStderr();
  {
    BatchProgress quiet(false, "bench y", 5);
    for (int k = 0; k < 5; ++k) quiet.tick(TrialRow{});
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace usvs::bench
