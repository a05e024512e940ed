#include "bench/batch/batch.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>

#include <filesystem>
#include <fstream>

#include "tests/bench/batch/batch_fixture.h"
#include "tests/test_support.h"
#include "bench/loop/episode.h"
#include "bench/batch/merge.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

using namespace batch_testing;
namespace fs = std::filesystem;

// Removes this process's scratch directories at the end.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(fs::temp_directory_path() / ("usvs_batch_tests_" + std::to_string(getpid())), ignored);
  }
};
[[maybe_unused]] ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

std::string timeless(TrialRow r) {
  r.wall_time_s = 0;
  return format_row(r);
}

std::string row_of(const fs::path& dir, const Suite& suite, long job) {
  for (const TrialRow& r : read_results((dir / "results.csv").string(), suite).rows)
    if (r.job == job) return timeless(r);
  return "missing";
}

TEST(Batch, OneTrialIsTheSameAloneUnderTwoJobsAndInAShard) {
  const Suite suite = tiny_suite();
  const fs::path& reference = reference_run();
  const long job = 13;  // trial 1, current, level 0 (1 mm), gain 2
  ASSERT_EQ(suite.job_key(job).level, 0);

  TrialRunner runner(suite);
  TrialRunner::Worlds worlds;
  const std::string alone = timeless(runner.run(job, worlds));
  EXPECT_NE(alone.find(",converged,"), std::string::npos) << alone;
  EXPECT_EQ(row_of(reference, suite, job), alone);

  const fs::path two = scratch("two_jobs");
  const BatchReport r2 = run_batch(suite, quiet(two, 2));
  EXPECT_TRUE(r2.complete);
  EXPECT_EQ(r2.worlds_built, 1);  // the two worker threads share the one world
  // The report hands back the rows on disk, in results.csv's order, without a second read.
  ASSERT_EQ(r2.rows.size(), static_cast<size_t>(suite.job_count()));
  EXPECT_EQ(r2.rows[job].job, job);
  EXPECT_EQ(timeless(r2.rows[job]), alone);
  EXPECT_EQ(row_of(two, suite, job), alone);
  EXPECT_EQ(timeless_rows(suite, two), timeless_rows(suite, reference));
  EXPECT_EQ(timeless_summary(two), timeless_summary(reference));

  BatchOptions shard = quiet(scratch("shard"));
  shard.shard = {1, 3};  // jobs 8..15
  const BatchReport r3 = run_batch(suite, shard);
  EXPECT_EQ(r3.jobs_in_shard, 8);
  EXPECT_EQ(r3.done, 8);
  EXPECT_EQ(row_of(shard.out, suite, job), alone);
}

TEST(Batch, ReusedWorldGivesWhatAFreshSceneModelGives) {
  const Suite suite = tiny_suite();
  TrialRunner runner(suite);
  TrialRunner::Worlds worlds;
  for (long job : {0L, 5L, 9L, 12L, 23L}) {
    const TrialRow reused = runner.run(job, worlds);
    const SceneConfig config = runner.trial_config(job);
    const SceneModel fresh(config);
    EpisodeOptions options;
    options.seed = reused.seed;
    options.record_trace = false;
    EXPECT_EQ(timeless(runner.row(job, config, run_episode(fresh, options))), timeless(reused)) << job;
  }
  EXPECT_EQ(worlds.built(), 1);  // every configuration of the tiny suite shares one world
}

TEST(Batch, InterruptedRunResumesToTheSameResults) {
  const Suite suite = tiny_suite();
  const fs::path dir = scratch("resume");
  BatchOptions options = quiet(dir, 2);
  options.limit = 7;
  const BatchReport first = run_batch(suite, options);
  EXPECT_EQ(first.run_now, 7);
  EXPECT_FALSE(first.complete);
  EXPECT_FALSE(nlohmann::json::parse(read_text(dir / "summary.json"))["complete"].get<bool>());

  // A write cut mid-line by the kill.
  const std::string some_row = format_row(read_results((dir / "results.csv").string(), suite).rows.back());
  std::ofstream(dir / "results.csv", std::ios::app) << some_row.substr(0, some_row.size() / 2);

  options.limit = -1;
  options.resume = false;
  try {
    run_batch(suite, options);
    FAIL() << "a directory with results needs --resume";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos);
  }
  options.resume = true;
  options.limit = 5;
  const BatchReport second = run_batch(suite, options);
  EXPECT_TRUE(second.truncated_tail);
  EXPECT_EQ(second.done_before, 7);
  EXPECT_EQ(second.done, 12);
  options.limit = -1;
  const BatchReport third = run_batch(suite, options);
  EXPECT_EQ(third.done_before, 12);
  EXPECT_EQ(third.run_now, 12);
  EXPECT_TRUE(third.complete);
  EXPECT_EQ(timeless_rows(suite, dir), timeless_rows(suite, reference_run()));
  EXPECT_EQ(timeless_summary(dir), timeless_summary(reference_run()));
  // The completed file is canonical, byte for byte apart from the wall time.
  EXPECT_EQ(read_text(dir / "results.csv").size() > 0, true);
  std::vector<TrialRow> on_disk = read_results((dir / "results.csv").string(), suite).rows;
  std::vector<TrialRow> sorted = on_disk;
  sort_rows(suite, sorted);
  for (size_t k = 0; k < on_disk.size(); ++k) EXPECT_EQ(on_disk[k].job, sorted[k].job);
  // Resuming a finished run runs nothing.
  EXPECT_EQ(run_batch(suite, options).run_now, 0);
  // Rows of a complete run are in job order, as documented (trial-major).
  for (size_t k = 0; k < on_disk.size(); ++k) EXPECT_EQ(on_disk[k].job, static_cast<long>(k));
}

TEST(Batch, ASweepThatCannotActIsRefused) {
  // An odometry bias only reaches the model-free estimator: on the model-based tiny suite every
  // cell would be the same episode under another name.
  std::string text = kTinySuite;
  text.replace(text.find("{ \"key\": \"servo.gain\""), 0,
               "{ \"key\": \"odometry.translation_bias\", \"values\": [[0,0,0], [0.001,0,0]] }, ");
  const Suite suite = tiny_suite(text);
  const std::string message = test::input_error_of([&] { TrialRunner runner(suite); });
  EXPECT_NE(message.find(": sweeps[0].key = \"odometry.translation_bias\": expected a setting that acts on scene "
                         "asymmetric (servo.normals is \"mesh\""),
            std::string::npos)
      << message;
}

// An own_trials sweep (here the gain, standing in for a population such as organ seeds): its
// values start from different directions with different seeds, the methods of one value from the
// same ones, and a value run alone gives the rows it gives among the others.
TEST(Batch, OwnTrialsSweepValuesRunTheirOwnTrials) {
  std::string text = kTinySuite;
  text.replace(text.find(", { \"translation_mm\": 60"), std::string(", { \"translation_mm\": 60, \"rotation_deg\": 0 }").size(), "");
  text.replace(text.find("\"values\": [1.0, 2.0] }"), std::string("\"values\": [1.0, 2.0] }").size(),
               "\"values\": [1.0, 2.0], \"own_trials\": true }");
  const Suite suite = tiny_suite(text);
  ASSERT_EQ(suite.job_count(), 3 * 2 * 2);
  const fs::path dir = scratch("own_trials");
  const BatchReport report = run_batch(suite, quiet(dir, 2));
  ASSERT_TRUE(report.complete);
  const std::vector<TrialRow> rows = read_results((dir / "results.csv").string(), suite).rows;
  ASSERT_EQ(rows.size(), 12u);
  for (const TrialRow& r : rows) {
    const JobKey k = suite.job_key(r.job);
    EXPECT_EQ(r.seed, suite.job_seed(k));
    JobKey other_gain = k, other_method = k;
    other_gain.sweep_cell = 1 - k.sweep_cell;
    other_method.method = 1 - k.method;
    const TrialRow& g = rows[suite.job_index(other_gain)];
    const TrialRow& m = rows[suite.job_index(other_method)];
    EXPECT_NE(g.seed, r.seed);
    EXPECT_GT((g.start - r.start).norm(), 1e-6) << r.job;
    EXPECT_EQ(m.seed, r.seed);
    EXPECT_EQ(m.start, r.start);
  }
  std::string alone_text = text;
  alone_text.replace(alone_text.find("[1.0, 2.0]"), 10, "[2.0]");
  const Suite alone = tiny_suite(alone_text);
  const fs::path alone_dir = scratch("own_trials_alone");
  ASSERT_TRUE(run_batch(alone, quiet(alone_dir, 2)).complete);
  for (const TrialRow& r : read_results((alone_dir / "results.csv").string(), alone).rows) {
    JobKey k = alone.job_key(r.job);
    k.sweep_cell = 1;  // gain 2.0 in the two-value suite
    const TrialRow& among = rows[suite.job_index(k)];
    EXPECT_EQ(r.seed, among.seed);
    EXPECT_EQ(r.start, among.start);
    EXPECT_EQ(r.iterations, among.iterations);
    EXPECT_EQ(r.position_error_mm, among.position_error_mm);
  }
  // summary.json says which sweep ran its own trials.
  const nlohmann::json summary = nlohmann::json::parse(read_text(dir / "summary.json"));
  EXPECT_TRUE(summary["sweeps"][0].value("own_trials", false));
}

TEST(Batch, ResumeExtendsTheTrialsAndAnOtherSuiteIsNamedByItsField) {
  // 2 trials, then --resume with 3: the first run's jobs are kept, the third trial's are added,
  // and the result is the 3-trial reference run.
  std::string two = kTinySuite;
  two.replace(two.find("\"trials\": 3"), 11, "\"trials\": 2");
  const Suite small = tiny_suite(two);
  const fs::path dir = scratch("extend");
  BatchOptions options = quiet(dir, 2);
  EXPECT_EQ(run_batch(small, options).run_now, 16);
  const Suite suite = tiny_suite();
  options.resume = true;
  const BatchReport extended = run_batch(suite, options);
  EXPECT_EQ(extended.done_before, 16);
  EXPECT_EQ(extended.run_now, 8);
  EXPECT_EQ(timeless_rows(suite, dir), timeless_rows(suite, reference_run()));
  // Another change: refused, naming the field and its old value.
  std::string other = kTinySuite;
  other.replace(other.find("\"seed\": 7"), 9, "\"seed\": 8");
  const std::string message = test::input_error_of([&] { run_batch(tiny_suite(other), options); });
  EXPECT_NE(message.find("suite.json: suite seed = 7: expected the same as this run's suite"), std::string::npos)
      << message;
  EXPECT_NE(message.find("--force"), std::string::npos) << message;
  // --force starts over in the same folder.
  options.resume = false;
  options.force = true;
  EXPECT_EQ(run_batch(small, options).run_now, 16);
  EXPECT_EQ(read_results((dir / "results.csv").string(), small).rows.size(), 16u);
}

TEST(Batch, FailingTrialsAreRecordedWithTheirReasonAndTheSuiteGoesOn) {
  const Suite suite = tiny_suite();
  const std::vector<TrialRow> rows = read_results((reference_run() / "results.csv").string(), suite).rows;
  ASSERT_EQ(rows.size(), 24u);
  int failed = 0, recovered = 0;
  for (const TrialRow& r : rows) {
    if (r.level == 1) {  // 60 mm away: the section is out of view (or the arm cannot get there)
      EXPECT_FALSE(r.converged);
      EXPECT_NE(r.status, "converged");
      EXPECT_FALSE(r.reason.empty());
      EXPECT_NEAR(r.start_translation_mm, 60, 1e-9);
      ++failed;
    } else {
      EXPECT_TRUE(r.pose_recovered) << format_row(r);
      ++recovered;
    }
  }
  EXPECT_EQ(failed, 12);
  EXPECT_EQ(recovered, 12);
  const nlohmann::json s = nlohmann::json::parse(read_text(reference_run() / "summary.json"));
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_EQ(s["configurations"][2]["failed"], 3);
  EXPECT_EQ(s["configurations"][2]["level_label"], "60 mm, 0 deg");

  // An exception inside a trial (here: a mesh file that exists but cannot be loaded) is a status
  // too. (A mesh that does not exist is refused before any trial runs, with the scene's field.)
  const std::string garbage = write_file(scratch("garbage") / "no-such-mesh.stl", "solid x\nthis is not an STL\n");
  std::string text = kTinySuite;
  text.replace(text.find("{ \"name\": \"desired\""), 0,
               "{ \"name\": \"broken\", \"overrides\": [\"object.mesh=\\\"" + garbage + "\\\"\"] }, ");
  const Suite broken = tiny_suite(text);
  const fs::path dir = scratch("broken");
  BatchOptions options = quiet(dir);
  options.limit = 12;
  run_batch(broken, options);
  int errors = 0;
  for (const TrialRow& r : read_results((dir / "results.csv").string(), broken).rows)
    if (r.method == "broken") {
      EXPECT_EQ(r.status, "error");
      EXPECT_NE(r.reason.find("no-such-mesh.stl"), std::string::npos) << r.reason;
      ++errors;
    }
  EXPECT_EQ(errors, 4);
}

// One method per fault of issue 7, each built to trigger it (as in episode_test's failure cases),
// and a noisy model-free method whose outcome depends on the trial's seed.
constexpr const char* kFaultSuite = R"({
  "name": "faults", "scene": "asymmetric", "seed": 11, "trials": 2,
  "start": { "distribution": "scene" },
  "methods": [
    { "name": "target_lost", "overrides": ["start.mode=\"velocity\"", "start.velocity=[0,0,0.02,0,0,0]", "start.iterations=200"] },
    { "name": "out_of_view", "overrides": ["probe.width=0.04", "start.offset=[0.008,0,0,0,0,0]"] },
    { "name": "undefined_feature", "overrides": ["object.mesh=\"../meshes/sphere.stl\""] },
    { "name": "singular_interaction", "overrides": ["servo.singular_threshold=1.0"] },
    { "name": "diverged", "overrides": ["servo.gain=10", "servo.rate_hz=2.5", "arm.mode=\"kinematic\"",
                                        "stop.divergence_factor=3", "start.offset=[0.0005,0,0,0,0,0]"] },
    { "name": "joint_limit", "overrides": ["start.mode=\"velocity\"", "start.velocity=[0,0,0,0,1.5,0]",
                                           "start.iterations=400", "stop.allow_split=true"] },
    { "name": "unreachable", "overrides": ["target_pose=[1.5,0,0,0,0,0]"] },
    { "name": "noisy", "overrides": ["sensing.contour=\"polar\"", "sensing.noise_sigma=0.0003", "sensing.dropout=0.02",
                                     "stop.max_iterations=60"] } ]
})";

TEST(Batch, FaultsAreTheSameAcrossRunsJobCountsAndShards) {
  const Suite suite = tiny_suite(kFaultSuite);
  const fs::path one = scratch("faults_one"), again = scratch("faults_again"), two = scratch("faults_two");
  run_batch(suite, quiet(one));
  run_batch(suite, quiet(again));
  run_batch(suite, quiet(two, 2));
  std::vector<std::string> shards;
  for (int k = 0; k < 2; ++k) {
    BatchOptions o = quiet(scratch("faults_shard" + std::to_string(k)), 2);
    o.shard = {k, 2};
    run_batch(suite, o);
    shards.push_back(o.out);
  }
  const fs::path merged = scratch("faults_merged");
  merge_outputs(shards, merged.string());

  // Every fault is produced, with its reason, in every trial.
  const std::vector<TrialRow> rows = read_results((one / "results.csv").string(), suite).rows;
  ASSERT_EQ(rows.size(), 16u);
  for (const TrialRow& r : rows) {
    if (r.method == "noisy") {
      EXPECT_EQ(r.status, "max_iterations") << format_row(r);
      continue;
    }
    EXPECT_EQ(r.status, r.method) << format_row(r);
    EXPECT_FALSE(r.reason.empty());
  }
  // Byte for byte (but the wall time) the same in a second run, under 2 jobs and merged shards.
  const std::string reference = timeless_rows(suite, one);
  EXPECT_EQ(timeless_rows(suite, again), reference);
  EXPECT_EQ(timeless_rows(suite, two), reference);
  EXPECT_EQ(timeless_rows(suite, merged), reference);
  EXPECT_EQ(timeless_summary(two), timeless_summary(one));
  EXPECT_EQ(timeless_summary(merged), timeless_summary(one));
  // The noisy method's two trials saw different noise (their seeds differ).
  std::vector<std::string> noisy;
  for (const TrialRow& r : rows)
    if (r.method == "noisy") noisy.push_back(std::to_string(r.final_feature_error));
  ASSERT_EQ(noisy.size(), 2u);
  EXPECT_NE(noisy[0], noisy[1]);
}

TEST(Batch, BadInputStopsBeforeAnyTrial) {
  std::string text = kTinySuite;
  text.replace(text.find("[1.0, 2.0]"), 10, "[1.0, -2.0]");
  const Suite suite = tiny_suite(text);
  const fs::path dir = scratch("bad");
  try {
    run_batch(suite, quiet(dir));
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("servo.gain = -2"), std::string::npos) << m;
    EXPECT_NE(m.find("servo.gain=-2.0"), std::string::npos) << m;  // which configuration
  }
  EXPECT_FALSE(fs::exists(dir / "results.csv"));

  // Another suite (or shard) in the same directory.
  const fs::path& reference = reference_run();
  const fs::path copy = scratch("other_suite");
  fs::copy(reference, copy, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  BatchOptions options = quiet(copy);
  options.resume = true;
  options.shard = {0, 2};
  try {
    run_batch(tiny_suite(), options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("suite.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_batch(load_suite("domain", 1), options), InputError);

  // A directory another process is writing to.
  const fs::path busy = scratch("busy");
  const int fd = ::open((busy / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  try {
    run_batch(tiny_suite(), quiet(busy));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("locked"), std::string::npos) << e.what();
  }
  ::close(fd);
  BatchOptions one = quiet(busy);
  one.limit = 1;
  EXPECT_EQ(run_batch(tiny_suite(), one).run_now, 1);
}

}  // namespace
}  // namespace usvs::bench
