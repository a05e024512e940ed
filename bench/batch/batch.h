// Running a suite: the jobs of one shard on worker threads, each finished trial appended and
// flushed to DIR/results.csv (so an interrupted run loses no finished trial), --resume skipping
// what is done, and DIR/summary.json at the end.
//
// Worlds: building a scene's world (mesh welding, face tree, MuJoCo compile) costs more than a
// whole episode, and every trial has its own start (so its own SceneConfig). A batch therefore
// builds one SceneWorld per distinct SceneWorld::key (the resolved object and arm sections) and
// shares it, read-only, between all its worker threads; each trial is a SceneModel of its own
// configuration over that world. A test checks this gives exactly what a fresh SceneModel of the
// trial's configuration gives.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/batch/batch_results.h"
#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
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

  // The worlds of a batch, shared by its worker threads: one per SceneWorld::key, built on first
  // use (one at a time: MuJoCo's XML loader is not documented as thread-safe).
  class Worlds {
   public:
    std::shared_ptr<const SceneWorld> get(const SceneConfig& config);
    int built() const;
    double build_seconds() const;

   private:
    mutable std::mutex mutex_;
    std::map<std::string, std::shared_ptr<const SceneWorld>> worlds_;
    int built_ = 0;
    double build_seconds_ = 0;
  };
  // Runs job `job` on its world (built if new). Never throws for what happens in the trial: an
  // exception becomes status "error" with its message as the reason.
  TrialRow run(long job, Worlds& worlds) const;

  // The row of a finished episode.
  TrialRow row(long job, const SceneConfig& config, const EpisodeResult& result) const;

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
  int worlds_built = 0;         // SceneWorlds built (shared by all threads)
  std::vector<TrialRow> rows;   // every row of the shard on disk, in canonical order (as results.csv)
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
