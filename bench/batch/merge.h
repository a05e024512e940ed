// `usvs merge`: shard outputs (DIR/suite.json + DIR/results.csv each) combined into one output
// identical to a single run of the whole suite: the rows of every shard, checked to belong to the
// same suite (fingerprint), de-duplicated (a job found twice must have the same result, wall time
// aside), in canonical order, with the summary recomputed. The merged DIR/suite.json names shard
// 0/1, so `usvs bench SUITE --out DIR --resume` on the merged output runs whatever is missing.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace usvs::bench {

struct MergeReport {
  long jobs_total = 0;    // of the suite
  long rows = 0;          // merged rows
  long duplicates = 0;    // identical rows found in more than one input
  std::vector<std::string> inputs;
  nlohmann::json summary;
};

// Throws InputError for an input that is not a batch output, inputs of different suites, or a
// job with two different results.
MergeReport merge_outputs(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace usvs::bench
