#include "bench/batch/merge.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "bench/batch/batch.h"
#include "bench/batch/batch_results.h"
#include "bench/batch/batch_stats.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

// The row without its wall time, for comparing duplicates.
std::string timeless(TrialRow r) {
  r.wall_time_s = 0;
  return format_row(r);
}

}  // namespace

MergeReport merge_outputs(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) throw InputError("command line", "merge", "", "at least one batch output directory");
  MergeReport report;
  report.inputs = inputs;
  std::optional<Manifest> first;
  std::string first_input;
  std::map<long, TrialRow> rows;
  for (const std::string& input : inputs) {
    const std::string manifest_path = (fs::path(input) / "suite.json").string();
    if (!fs::exists(manifest_path))
      throw InputError(input, "suite.json", "", "a directory written by usvs bench (DIR/suite.json and DIR/results.csv)");
    Manifest m = read_manifest(manifest_path);
    if (!first) {
      first = std::move(m);
      first_input = input;
    } else if (m.fingerprint != first->fingerprint) {
      throw InputError(manifest_path, "fingerprint", m.fingerprint,
                       "the suite of " + first_input + " (" + first->fingerprint + "): the same suite file and --trials");
    }
    const std::string results_path = (fs::path(input) / "results.csv").string();
    const ResultsFile file = read_results(results_path, first->suite);
    for (const TrialRow& r : file.rows) {
      const auto [it, inserted] = rows.emplace(r.job, r);
      if (inserted) continue;
      if (timeless(it->second) != timeless(r))
        throw InputError(results_path, "job " + std::to_string(r.job), "'" + timeless(r) + "'",
                         "the same result as the other input's '" + timeless(it->second) + "'");
      ++report.duplicates;
    }
  }
  const Suite& suite = first->suite;
  std::vector<TrialRow> merged;
  merged.reserve(rows.size());
  for (auto& [job, row] : rows) merged.push_back(std::move(row));
  sort_rows(suite, merged);
  fs::create_directories(out);
  write_results((fs::path(out) / "results.csv").string(), suite, merged);
  {
    std::ofstream manifest((fs::path(out) / "suite.json").string());
    manifest << manifest_json(suite, Shard{}).dump(2) << "\n";
    if (!manifest) throw InputError((fs::path(out) / "suite.json").string(), "output", "", "a writable file");
  }
  report.jobs_total = suite.job_count();
  report.rows = static_cast<long>(merged.size());
  report.summary = write_summary(out, suite, merged, suite.job_count());
  return report;
}

}  // namespace usvs::bench
