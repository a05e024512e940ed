// Shared by the batch tests: a tiny, fast suite (kinematic arm, loose tolerance, 1 mm starts and
// an unreachable 60 mm level), scratch directories, and comparisons that ignore wall time.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bench/batch/batch.h"
#include "bench/batch/batch_results.h"
#include "bench/batch/batch_stats.h"
#include "bench/batch/suite.h"

namespace usvs::bench::batch_testing {

inline std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / ("usvs_batch_tests_" + std::to_string(getpid())) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// 3 trials x 2 methods x (2 levels x 2 gains) = 24 jobs, about half a second.
inline const char* kTinySuite = R"({
  // comments are allowed
  "name": "tiny", "scene": "asymmetric", "seed": 7, "trials": 3,
  "overrides": ["arm.mode=kinematic", "stop.feature_tolerance=1e-3"],
  "start": { "distribution": "sphere",
             "levels": [ { "translation_mm": 1, "rotation_deg": 1 }, { "translation_mm": 60, "rotation_deg": 0 } ] },
  "methods": [ { "name": "current", "overrides": ["servo.interaction=current"] },
               { "name": "desired", "overrides": ["servo.interaction=desired"] } ],
  "sweeps": [ { "key": "servo.gain", "values": [1.0, 2.0] } ]
})";

inline std::string write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << text;
  return path.string();
}

inline Suite tiny_suite(const std::string& text = kTinySuite) {
  return load_suite(write_file(scratch("suite_" + std::to_string(std::hash<std::string>{}(text))) / "tiny.json", text));
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// results.csv as canonical rows with the wall time zeroed, one per line.
inline std::string timeless_rows(const Suite& suite, const std::filesystem::path& directory) {
  std::vector<TrialRow> rows = read_results((directory / "results.csv").string(), suite).rows;
  sort_rows(suite, rows);
  std::string out;
  for (TrialRow& r : rows) {
    r.wall_time_s = 0;
    out += format_row(r) + "\n";
  }
  return out;
}

inline std::string timeless_summary(const std::filesystem::path& directory) {
  return without_timing(nlohmann::json::parse(read_text(directory / "summary.json"))).dump(1);
}

inline BatchOptions quiet(const std::filesystem::path& out, int jobs = 1) {
  BatchOptions o;
  o.out = out.string();
  o.jobs = jobs;
  o.progress = false;
  return o;
}

// The single, whole run of the tiny suite, made once.
inline const std::filesystem::path& reference_run() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = scratch("reference");
    run_batch(tiny_suite(), quiet(d));
    return d;
  }();
  return dir;
}

}  // namespace usvs::bench::batch_testing
