// Running a suite: the jobs of one shard on worker threads, each finished trial appended and
// flushed to DIR/results.csv (so an interrupted run loses no finished trial), --resume skipping
// what is done, and DIR/summary.json at the end.
//
// Worlds: building a SceneModel (mesh welding, AABB tree, MuJoCo compile) costs more than a whole
// episode, and every trial has its own start (so its own SceneConfig). Each worker thread
// therefore keeps one SceneModel per distinct world — the resolved `object` and `arm` sections,
// everything SceneModel's constructor reads — and before each trial replaces that model's
// `config` with the trial's configuration (the world stays the same; nothing is shared between
// threads). A test checks this gives exactly what a fresh SceneModel of the trial's configuration
// gives; a run_episode(world, config, options) overload would let threads share one world.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/batch/batch_results.h"
#include "bench/loop/episode.h"
#include "bench/loop/scene.h"
#include "bench/batch/suite.h"

namespace usvs::bench {

// Builds the configuration of any job of a suite, and runs it. Construction reads the base
// scenes once and validates every configuration (scene x method x cell) with its first start
// level, so a bad override stops the suite before any trial runs (InputError naming it).
class TrialRunner {
 public:
  explicit TrialRunner(const Suite& suite);

  const Suite& suite() const { return suite_; }
  SceneConfig trial_config(long job) const;

  // One thread's worlds, keyed by the resolved object and arm sections.
  struct Worlds {
    std::map<std::string, std::unique_ptr<SceneModel>> models;
    int built = 0;
    double build_seconds = 0;
  };
  // Runs job `job`, reusing or building the thread's world. Never throws for what happens in the
  // trial: an exception becomes status "error" with its message as the reason.
  TrialRow run(long job, Worlds& worlds) const;

  // The row of a finished episode.
  TrialRow row(long job, const SceneConfig& config, const EpisodeResult& result) const;
  static std::string world_key(const SceneConfig& config);

 private:
  Suite suite_;
  std::vector<nlohmann::json> scene_roots_;   // the base scene files, as read
  std::vector<std::string> scene_paths_;
};

struct BatchOptions {
  int jobs = 1;                 // worker threads
  Shard shard;                  // which part of the jobs
  std::string out;              // the output directory
  bool resume = false;          // continue DIR/results.csv (required when it holds rows); with a
                                // larger trial count, extends an unsharded run
  bool force = false;           // discard a previous run in DIR (results, summary, manifest)
  long limit = -1;              // run at most this many trials now (>= 0), e.g. to test resuming
  bool progress = true;         // progress on stderr (a bar on a terminal, lines otherwise)
};

struct BatchReport {
  long jobs_in_shard = 0;       // what this shard is to do
  long done_before = 0;         // found in results.csv (resume)
  long run_now = 0;             // run in this call
  long done = 0;                // now in results.csv
  bool complete = false;
  bool truncated_tail = false;  // a partial last line was dropped
  double elapsed_s = 0;         // this call's wall time running trials
  int worlds_built = 0;         // SceneModels built (over all threads)
  double world_build_s = 0;     // their total build time
  nlohmann::json summary;
};

// Runs (or resumes) the shard's jobs of `suite` into options.out. Throws InputError for bad
// options, an output directory of another suite or shard (naming the first field that differs),
// or results.csv holding rows without --resume or --force.
BatchReport run_batch(const Suite& suite, const BatchOptions& options);

// Writes DIR/summary.json of `rows` (adds a "session" entry under "timing" when given).
nlohmann::json write_summary(const std::string& directory, const Suite& suite, const std::vector<TrialRow>& rows,
                             long jobs_expected, const nlohmann::json& session = nullptr);

// Makes glibc keep freed memory for reuse (trim and mmap thresholds raised) instead of returning
// it to the kernel after every episode: an episode allocates and frees ~6 MB (the MuJoCo arena,
// the slices), and re-faulting those pages cost ~40 % of a 6-DOF episode's time. Process-wide;
// `usvs bench` calls it. No effect without glibc.
void retain_freed_memory();

// One trial of a finished (or partial) batch run again, with its trace: the configuration and
// seed of job `job` from DIR/suite.json, and the row results.csv recorded for it, if any.
struct ReplayedTrial {
  std::unique_ptr<SceneModel> model;  // kept for rendering the trace
  EpisodeResult result;
  TrialRow row;                       // the replay's own row
  bool recorded = false;              // results.csv holds the job
  TrialRow recorded_row;
};
// Throws InputError naming DIR/suite.json when it cannot be read, or --job when out of range.
ReplayedTrial replay_trial(const std::string& directory, long job);

// A one-line-per-configuration text table of a summary, for the terminal.
std::string summary_table(const nlohmann::json& summary);

}  // namespace usvs::bench
