#include "bench/batch/batch_command.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/bench/batch/batch_fixture.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

using namespace batch_testing;
namespace fs = std::filesystem;

TEST(BatchCommand, BenchThenMergeWithDefaultDirectories) {
  const Suite suite = tiny_suite();
  const fs::path work = scratch("command");
  const fs::path previous = fs::current_path();
  fs::current_path(work);
  BenchArguments a;
  a.suite = suite.source;
  a.jobs = 2;
  a.shard = "1/2";
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(bench_command(a), 0);
  const std::string table = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(table.find("success [Wilson 95%]"), std::string::npos) << table;
  EXPECT_TRUE(fs::exists(work / "out/bench/tiny-shard-1-of-2/results.csv"));
  // One shard of two: the merge says jobs are missing (exit 3) but writes what it has.
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(merge_command({"out/bench/tiny-shard-1-of-2"}, "merged"), 3);
  ::testing::internal::GetCapturedStdout();
  a.shard = "0/2";
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(bench_command(a), 0);
  EXPECT_EQ(merge_command({"out/bench/tiny-shard-0-of-2", "out/bench/tiny-shard-1-of-2"}, "merged"), 0);
  ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(timeless_rows(suite, work / "merged"), timeless_rows(suite, reference_run()));
  a.shard = "2/2";
  EXPECT_THROW(bench_command(a), InputError);
  fs::current_path(previous);
}

}  // namespace
}  // namespace usvs::bench
