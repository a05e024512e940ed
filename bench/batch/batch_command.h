// The `usvs bench` and `usvs merge` commands, called by usvs_main.cc (kept here so the CLI file
// only wires options).
#pragma once

#include <string>
#include <vector>

namespace usvs::bench {

struct BenchArguments {
  std::string suite;        // name (bench/suites/NAME.json) or file
  int trials = 0;           // > 0: replaces the suite's trial count
  int jobs = 0;             // 0: all hardware threads
  std::string shard = "0/1";
  std::string out;          // default out/bench/NAME (or out/bench/NAME-shard-K-of-N)
  bool resume = false;
  bool force = false;
  long limit = -1;          // stop after this many trials (testing resume)
};
// Runs the suite; prints the summary table. Returns 0 (trial failures are results, not errors).
int bench_command(const BenchArguments& arguments);
// Merges shard outputs into `out`; prints the summary table. Returns 0, or 3 when jobs are missing.
int merge_command(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace usvs::bench
