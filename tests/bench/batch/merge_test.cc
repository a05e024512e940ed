#include "bench/batch/merge.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/bench/batch/batch_fixture.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

using namespace batch_testing;
namespace fs = std::filesystem;

TEST(Merge, ShardsMergeIntoTheSingleRun) {
  const Suite suite = tiny_suite();
  std::vector<std::string> shards;
  for (int k = 0; k < 3; ++k) {
    BatchOptions o = quiet(scratch("shard" + std::to_string(k)), k == 1 ? 2 : 1);
    o.shard = {k, 3};
    run_batch(suite, o);
    shards.insert(shards.begin(), o.out);  // any order
  }
  const fs::path merged = scratch("merged");
  const MergeReport r = merge_outputs(shards, merged.string());
  EXPECT_EQ(r.rows, 24);
  EXPECT_EQ(r.jobs_total, 24);
  EXPECT_EQ(timeless_rows(suite, merged), timeless_rows(suite, reference_run()));
  EXPECT_EQ(timeless_summary(merged), timeless_summary(reference_run()));
  EXPECT_EQ(read_text(merged / "suite.json"), read_text(reference_run() / "suite.json"));
  // results.csv is canonical: identical to the single run's but for the wall-time column.
  const std::string a = read_text(merged / "results.csv"), b = read_text(reference_run() / "results.csv");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), std::count(b.begin(), b.end(), '\n'));

  // Merging a merged output with a shard again: identical duplicates are dropped.
  const fs::path again = scratch("again");
  const MergeReport r2 = merge_outputs({merged.string(), shards[0]}, again.string());
  EXPECT_EQ(r2.rows, 24);
  EXPECT_EQ(r2.duplicates, 8);
  EXPECT_EQ(timeless_rows(suite, again), timeless_rows(suite, reference_run()));
}

TEST(Merge, MissingShardsLeaveAResumableOutput) {
  const Suite suite = tiny_suite();
  BatchOptions o = quiet(scratch("half0"));
  o.shard = {0, 2};
  run_batch(suite, o);
  const fs::path merged = scratch("half_merged");
  const MergeReport r = merge_outputs({o.out}, merged.string());
  EXPECT_EQ(r.rows, 12);
  EXPECT_FALSE(r.summary["complete"].get<bool>());
  BatchOptions rest = quiet(merged, 2);
  rest.resume = true;
  const BatchReport done = run_batch(suite, rest);
  EXPECT_EQ(done.run_now, 12);
  EXPECT_EQ(timeless_rows(suite, merged), timeless_rows(suite, reference_run()));
  EXPECT_EQ(timeless_summary(merged), timeless_summary(reference_run()));
}

TEST(Merge, RejectsOtherSuitesAndConflictingResults) {
  const Suite suite = tiny_suite();
  const fs::path& reference = reference_run();
  // Another suite: a different trial count changes the fingerprint.
  const Suite fewer = load_suite(suite.source, 2);
  BatchOptions o = quiet(scratch("fewer"));
  o.limit = 2;
  run_batch(fewer, o);
  try {
    merge_outputs({reference.string(), o.out}, scratch("x").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fingerprint"), std::string::npos) << e.what();
  }
  // The same job with another result.
  const fs::path tampered = scratch("tampered");
  fs::copy(reference, tampered, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  std::vector<TrialRow> rows = read_results((tampered / "results.csv").string(), suite).rows;
  rows[0].iterations += 1;
  write_results((tampered / "results.csv").string(), suite, rows);
  EXPECT_THROW(merge_outputs({reference.string(), tampered.string()}, scratch("y").string()), InputError);
  EXPECT_THROW(merge_outputs({scratch("empty").string()}, scratch("z").string()), InputError);
}

}  // namespace
}  // namespace usvs::bench
