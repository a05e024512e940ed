#include "bench/batch/batch.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numbers>
#include <set>
#include <thread>

#include "bench/batch/batch_progress.h"
#include "bench/batch/batch_stats.h"
#include "bench/batch/run_folder.h"
#include "bench/scene/bundled_data.h"
#include "bench/scene/json_fields.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The scene file an entry names: a path (relative to the suite file, then to the working
// directory) or a bundled scene name (scenes/NAME.json), as `usvs run` resolves it.
std::string scene_path(const std::string& entry, const std::string& suite_directory) {
  const fs::path p(entry);
  const bool pathlike = entry.find('/') != std::string::npos || p.extension() == ".json";
  if (pathlike && p.is_relative() && !suite_directory.empty() && fs::is_regular_file(fs::path(suite_directory) / p))
    return (fs::path(suite_directory) / p).lexically_normal().string();
  if (pathlike && fs::is_regular_file(p)) return entry;
  if (!pathlike) {
    const fs::path bundled = bundled_scene_file(entry);
    if (fs::exists(bundled)) return bundled.string();
  }
  load_scene(entry);  // throws the scene loader's error, naming the known scenes
  return entry;
}

// The dotted path of the first field where two JSON values differ ("" when equal).
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path = "") {
  if (a == b) return "";
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.items()) keys.insert(k);
    for (const auto& [k, v] : b.items()) keys.insert(k);
    for (const std::string& k : keys) {
      const std::string child = path.empty() ? k : path + "." + k;
      if (!a.contains(k) || !b.contains(k)) return child;
      const std::string d = first_difference(a[k], b[k], child);
      if (!d.empty()) return d;
    }
  }
  return path.empty() ? std::string() : path;
}

nlohmann::json without_trials(nlohmann::json j) {
  if (j.is_object()) j.erase("trials");
  return j;
}

// The value at a dotted path of objects, or null.
const nlohmann::json* field_at(const nlohmann::json& root, const std::string& path) {
  const nlohmann::json* node = &root;
  std::size_t begin = 0;
  while (!path.empty() && begin <= path.size()) {
    const std::size_t dot = path.find('.', begin);
    const std::string key = path.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  return node;
}

}  // namespace

TrialRunner::TrialRunner(const Suite& suite) : suite_(suite) {
  for (const std::string& entry : suite_.scenes) {
    const std::string path = scene_path(entry, suite_.base_directory);
    scene_paths_.push_back(path);
    scene_roots_.push_back(read_scene_file(path));
  }
  // Every configuration, with trial 0's start: a bad override fails here, before any trial.
  for (long c = 0; c < suite_.configuration_count(); ++c) {
    const JobKey k = suite_.job_key(c);
    SceneConfig config;
    try {
      config = trial_config(c);
    } catch (const InputError& e) {
      std::string where = "scene " + suite_.scenes[k.scene] + ", method " + suite_.methods[k.method].name;
      const std::vector<nlohmann::json> values = suite_.sweep_values(k.sweep_cell);
      for (size_t s = 0; s < suite_.sweeps.size(); ++s) where += ", " + suite_.sweeps[s].key + "=" + values[s].dump();
      throw InputError(e.file(), e.field(), e.value(), e.expected() + " (suite " + suite_.source + ": " + where + ")");
    }
    // A setting that cannot act on a scene would make rows that differ only in name (an odometry
    // bias sweep on a model-based scene): refused, naming where the suite sets it.
    auto check = [&](const std::string& assignment, const std::string& field) {
      const std::string key = assignment.substr(0, assignment.find('='));
      const std::string why = inactive_setting(config, key);
      if (!why.empty())
        throw InputError(suite_.source, field, "\"" + key + "\"",
                         "a setting that acts on scene " + suite_.scenes[k.scene] + " (" + why + ")");
    };
    for (const std::string& o : suite_.overrides) check(o, "overrides");
    for (const std::string& o : suite_.methods[k.method].overrides) check(o, "methods." + suite_.methods[k.method].name);
    for (size_t w = 0; w < suite_.sweeps.size(); ++w) check(suite_.sweeps[w].key, "sweeps[" + std::to_string(w) + "].key");
  }
}

SceneConfig TrialRunner::trial_config(long job) const {
  const JobKey key = suite_.job_key(job);
  nlohmann::json root = scene_roots_[key.scene];
  const std::string& path = scene_paths_[key.scene];
  for (const std::string& o : suite_.configuration_overrides(key)) apply_override(root, o, path);
  SceneStart scene;
  if (suite_.distribution == StartDistribution::around_scene) {
    const SceneConfig c = scene_from_json(root, path, fs::path(path).parent_path().string());
    scene.velocity = c.start_mode == StartMode::velocity;
    scene.offset = scene.velocity ? c.start_velocity : servo::pose_to_vector(c.start_offset);
  }
  const nlohmann::json start = start_fields(suite_.distribution, suite_.levels[key.level],
                                            start_draw(suite_.job_seed(key)), scene);
  if (!start.empty()) {
    if (!root.is_object()) root = nlohmann::json::object();
    nlohmann::json& s = root["start"];
    if (!s.is_object()) s = nlohmann::json::object();
    for (const auto& [k, v] : start.items()) s[k] = v;
  }
  return scene_from_json(root, path, fs::path(path).parent_path().string());
}

std::shared_ptr<const SceneWorld> TrialRunner::Worlds::get(const SceneConfig& config) {
  const std::string key = SceneWorld::key(config);
  const std::lock_guard<std::mutex> lock(mutex_);
  std::shared_ptr<const SceneWorld>& world = worlds_[key];
  if (!world) {
    const auto t0 = Clock::now();
    world = std::make_shared<const SceneWorld>(config);
    ++built_;
    build_seconds_ += seconds_since(t0);
  }
  return world;
}

int TrialRunner::Worlds::built() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return built_;
}

double TrialRunner::Worlds::build_seconds() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return build_seconds_;
}

TrialRow TrialRunner::row(long job, const SceneConfig& config, const EpisodeResult& result) const {
  TrialRow r = job_row(suite_, job);
  const Eigen::Isometry3d offset =
      config.start_mode == StartMode::offset
          ? config.start_offset
          : servo::twist_exp(config.start_velocity, config.start_iterations / config.servo_rate_hz);
  r.start = servo::pose_to_vector(offset);
  r.start_translation_mm = 1e3 * r.start.head<3>().norm();
  r.start_rotation_deg = 180 / std::numbers::pi * r.start.tail<3>().norm();
  static_cast<EpisodeScores&>(r) = result;
  // A row holds what results.csv holds, so a row just run and the same row read back agree.
  for (const ScoreField& f : score_fields())
    if (!f.in_results) f.set(r, 0);
  r.outcome = outcome_label(result);
  r.status = status_name(result.status);
  r.reason = result.reason;
  return r;
}

TrialRow TrialRunner::run(long job, Worlds& worlds) const {
  const auto t0 = Clock::now();
  try {
    const SceneConfig config = trial_config(job);
    const SceneModel model(config, worlds.get(config));
    EpisodeOptions options;
    options.seed = suite_.job_seed(suite_.job_key(job));
    options.record_trace = false;
    return row(job, config, run_episode(model, options));
  } catch (const std::exception& e) {
    EpisodeResult failed;
    failed.reason = e.what();
    TrialRow r;
    try {
      r = row(job, trial_config(job), failed);
    } catch (const std::exception&) {
      r = row(job, SceneConfig{}, failed);
    }
    r.status = "error";
    r.outcome = "error";
    r.wall_time_s = seconds_since(t0);
    return r;
  }
}

nlohmann::json write_summary(const std::string& directory, const Suite& suite, const std::vector<TrialRow>& rows,
                             long jobs_expected, const nlohmann::json& session) {
  nlohmann::json s = summarize(suite, rows, jobs_expected);
  if (!session.is_null()) s["timing"]["session"] = session;
  write_text_atomically((fs::path(directory) / "summary.json").string(), s.dump(2) + "\n");
  return s;
}

BatchReport run_batch(const Suite& suite, const BatchOptions& options) {
  if (options.jobs < 1 || options.jobs > 4096)
    throw InputError("command line", "--jobs", std::to_string(options.jobs), "an integer in [1, 4096]");
  if (options.out.empty()) throw InputError("command line", "--out", "", "an output directory");
  const TrialRunner runner(suite);

  fs::create_directories(options.out);
  const DirectoryLock lock(options.out);
  const std::string manifest_path = (fs::path(options.out) / "suite.json").string();
  const std::string results_path = (fs::path(options.out) / "results.csv").string();
  if (options.force) {
    // Start over: the files of a previous run go (nothing else in the folder is touched).
    for (const char* name : {"results.csv", "results.csv.tmp", "summary.json", "suite.json"})
      fs::remove(fs::path(options.out) / name);
  }
  if (fs::exists(manifest_path)) {
    const Manifest m = read_manifest(manifest_path);
    const std::string shard_text = std::to_string(options.shard.index) + "/" + std::to_string(options.shard.count);
    if (!(m.shard == options.shard))
      throw InputError(manifest_path, "shard",
                       std::to_string(m.shard.index) + "/" + std::to_string(m.shard.count),
                       "--shard " + shard_text + " as this run, or another --out, or --force to start over");
    if (m.fingerprint != suite.fingerprint()) {
      // --resume may extend a run to more trials: the same jobs keep their numbers (trial-major),
      // so the finished ones stay valid. Anything else differing is named.
      const std::string field = first_difference(m.suite.raw, suite.raw);
      const bool more_trials = field == "trials" && options.resume && options.shard.count == 1 &&
                               suite.trials >= m.suite.trials && without_trials(m.suite.raw) == without_trials(suite.raw);
      if (!more_trials) {
        const nlohmann::json* before = field_at(m.suite.raw, field);
        throw InputError(manifest_path, "suite " + (field.empty() ? std::string("(content)") : field),
                         before ? before->dump() : "(absent)",
                         std::string("the same as this run's suite") +
                             (field == "trials" ? " (--resume with a larger --trials extends an unsharded run)" : "") +
                             ", or another --out, or --force to start over");
      }
    }
  }
  ResultsFile existing = read_results(results_path, suite);
  if ((!existing.rows.empty() || existing.partial_tail) && !options.resume)
    throw InputError(results_path, "--resume", "", "--resume to continue this run, --force to start over, or another --out");

  BatchReport report;
  const long first = options.shard.first_job(suite.job_count()), end = options.shard.end_job(suite.job_count());
  report.jobs_in_shard = end - first;
  if (existing.partial_tail) {
    fs::resize_file(results_path, existing.complete_bytes);
    report.truncated_tail = true;
  }
  write_text_atomically(manifest_path, manifest_json(suite, options.shard).dump(2) + "\n");

  std::set<long> done;
  for (const TrialRow& r : existing.rows) {
    if (r.job < first || r.job >= end)
      throw InputError(results_path, "job", std::to_string(r.job),
                       "a job of shard " + std::to_string(options.shard.index) + "/" + std::to_string(options.shard.count));
    done.insert(r.job);
  }
  report.done_before = static_cast<long>(done.size());
  std::vector<long> pending;
  for (long job = first; job < end; ++job)
    if (!done.count(job)) pending.push_back(job);
  if (options.limit >= 0 && static_cast<long>(pending.size()) > options.limit) pending.resize(options.limit);

  std::FILE* out = std::fopen(results_path.c_str(), "ab");
  if (!out) throw InputError(results_path, "results", "", "a writable file");
  if (existing.complete_bytes == 0) {
    std::fputs((results_header(suite) + "\n").c_str(), out);
    std::fflush(out);
  }

  BatchProgress progress(options.progress, "bench " + suite.name, static_cast<long>(pending.size()));
  std::mutex write_mutex;
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  TrialRunner::Worlds worlds;
  const auto t0 = Clock::now();
  auto worker = [&] {
    while (!stop) {
      const size_t i = next++;
      if (i >= pending.size()) break;
      const TrialRow row = runner.run(pending[i], worlds);
      const std::string line = format_row(row) + "\n";
      const std::lock_guard<std::mutex> lock(write_mutex);
      if (std::fputs(line.c_str(), out) < 0 || std::fflush(out) != 0) {
        if (!failure) failure = std::make_exception_ptr(InputError(results_path, "results", "", "a writable file (write failed)"));
        stop = true;
        break;
      }
      progress.tick(row);
    }
  };
  const int threads = std::max(1, std::min<int>(options.jobs, static_cast<int>(pending.size())));
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }
  progress.finish();
  std::fclose(out);
  if (failure) std::rethrow_exception(failure);
  report.elapsed_s = seconds_since(t0);
  report.run_now = static_cast<long>(std::min(next.load(), pending.size()));
  report.worlds_built = worlds.built();
  report.world_build_s = worlds.build_seconds();

  // Read back what is on disk: the summary and the canonical file come from the file alone.
  std::vector<TrialRow> rows = read_results(results_path, suite).rows;
  sort_rows(suite, rows);
  rows.erase(std::unique(rows.begin(), rows.end(), [](const TrialRow& a, const TrialRow& b) { return a.job == b.job; }),
             rows.end());
  report.done = static_cast<long>(rows.size());
  report.complete = report.done >= report.jobs_in_shard;
  if (report.complete) write_results(results_path, suite, rows);
  report.rows = rows;
  const nlohmann::json session = {
      {"jobs", threads},
      {"trials_run", report.run_now},
      {"elapsed_wall_s", report.elapsed_s},
      {"throughput_trials_per_s", report.elapsed_s > 0 ? report.run_now / report.elapsed_s : 0.0},
      {"worlds_built", report.worlds_built},
      {"world_build_wall_s", report.world_build_s}};
  report.summary = write_summary(options.out, suite, rows, report.jobs_in_shard, session);
  return report;
}

void retain_freed_memory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // blocks up to 32 MB from the heap (the maximum) ...
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // ... which is not shrunk below 512 MB of free top
#endif
}

namespace {
const char* measure_word(const std::string& measure) {
  return measure == "image_converged" ? "image" : measure == "mixed" ? "mixed" : "pose";
}
}  // namespace

ReplayedTrial replay_trial(const std::string& directory, long job) {
  const std::string manifest_path = (fs::path(directory) / "suite.json").string();
  if (!fs::exists(manifest_path))
    throw InputError(manifest_path, "file", "", "the suite.json of a usvs bench output directory");
  const Manifest m = read_manifest(manifest_path);
  if (job < 0 || job >= m.suite.job_count())
    throw InputError("command line", "--job", std::to_string(job),
                     "a job of suite " + m.suite.name + " in [0, " + std::to_string(m.suite.job_count()) + ")");
  const TrialRunner runner(m.suite);
  ReplayedTrial out;
  const SceneConfig config = runner.trial_config(job);
  out.model = std::make_unique<SceneModel>(config);
  EpisodeOptions options;
  options.seed = m.suite.job_seed(m.suite.job_key(job));
  options.record_trace = true;
  out.result = run_episode(*out.model, options);
  out.row = runner.row(job, config, out.result);
  for (const TrialRow& r : read_results((fs::path(directory) / "results.csv").string(), m.suite).rows)
    if (r.job == job) out.recorded = true, out.recorded_row = r;
  return out;
}

std::string summary_table(const nlohmann::json& s) {
  struct Line {
    std::vector<std::string> cells;
  };
  // "success" is the pose recovered, or for a scene whose pose the features cannot fix (L(s*) of
  // rank < 6) the image converged, marked "image" in the "of" column.
  std::vector<Line> lines{{{"scene", "method", "start", "sweep", "trials", "success [Wilson 95%]", "of", "recov",
                            "unobs", "impr", "ambig", "failed", "med.iter"}}};
  for (const auto& c : s.at("configurations")) {
    std::string sweep;
    for (const auto& w : s.at("sweeps")) {  // in the suite's order
      const std::string key = w.at("key").get<std::string>();
      sweep += (sweep.empty() ? "" : " ") + key + "=" + sweep_text(c.at("sweep").at(key));
    }
    const long n = c.at("trials").get<long>();
    char rate[64] = "-";
    if (n > 0)
      std::snprintf(rate, sizeof rate, "%5.1f%% [%4.1f, %5.1f]", 100 * c.at("success_rate").get<double>(),
                    100 * c.at("success_wilson95")[0].get<double>(), 100 * c.at("success_wilson95")[1].get<double>());
    const auto& it = c.at("iterations").at("median");
    lines.push_back({{c.at("scene").get<std::string>(), c.at("method").get<std::string>(),
                      c.at("level_label").get<std::string>(), sweep.empty() ? "-" : sweep, std::to_string(n), rate,
                      measure_word(c.at("success_measure").get<std::string>()),
                      std::to_string(c.at("recovered").get<long>()), std::to_string(c.at("unobservable").get<long>()),
                      std::to_string(c.at("imprecise").get<long>()), std::to_string(c.at("ambiguous").get<long>()),
                      std::to_string(c.at("failed").get<long>()),
                      it.is_null() ? "-" : std::to_string(std::lround(it.get<double>()))}});
  }
  std::vector<size_t> width(lines[0].cells.size(), 0);
  for (const Line& l : lines)
    for (size_t k = 0; k < l.cells.size(); ++k) width[k] = std::max(width[k], l.cells[k].size());
  std::string out;
  for (const Line& l : lines) {
    for (size_t k = 0; k < l.cells.size(); ++k) {
      const std::string& cell = l.cells[k];
      const std::string pad(width[k] - cell.size(), ' ');
      out += k >= 4 && k != 6 ? pad + cell : cell + pad;  // text left, numbers right
      out += k + 1 < l.cells.size() ? "  " : "\n";
    }
  }
  return out;
}

}  // namespace usvs::bench
