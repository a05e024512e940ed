// A benchmark suite: base scenes, methods (named lists of scene overrides), parameter sweeps and a
// distribution of start poses around the target, read from bench/suites/NAME.json (JSON with
// comments, every field validated: unknown keys are errors naming the field).
//
// The suite expands into jobs. A configuration is (scene, method, cell); a cell is one start level
// (a magnitude of the start distribution) times one point of the cartesian product of the sweeps.
// A job is (trial, configuration); jobs are numbered trial-major:
//     job = trial * configuration_count + configuration
//     configuration = (scene * method_count + method) * cell_count + cell
//     cell = level * sweep_cell_count + sweep_cell   (sweep_cell: mixed radix, first sweep slowest)
// Trial `i` has the seed trial_seed(suite.seed, i) = splitmix64(splitmix64(suite.seed) ^ i); its
// start offset is drawn from that seed alone (six uniforms, then scaled by the level), so every
// method, sweep cell and start level of trial i starts from the same direction (a paired
// comparison), and any split of the jobs over threads, shards or resumed runs gives the same trials.
// A sweep over a population (organ seeds, meshes: "own_trials": true) gives each of its values
// trials of their own instead (Suite::job_seed): N values x T trials are then N x T start
// directions, not T, while every method and start level still shares them.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/scene/seeds.h"
#include "servo/se3.h"

namespace usvs::bench {

// How start poses are drawn around the target (offsets in the target probe frame).
enum class StartDistribution {
  scene,     // the scene's own start (only the seed changes from trial to trial)
  sphere,    // translation uniform on the sphere of radius translation_mm; rotation of exactly
             // rotation_deg about a uniform random axis
  ball,      // translation uniform in the ball of radius translation_mm; rotation vector uniform in
             // the ball of radius rotation_deg
  box,       // per axis: t_i uniform in [-translation_mm_i, +translation_mm_i], theta*u_i uniform in
             // [-rotation_deg_i, +rotation_deg_i]
  velocity,  // start.mode = velocity: a linear speed in a uniform random direction and an angular
             // speed about a uniform random axis, for `iterations` servo periods (paper C-E)
  around_scene,  // the scene's own start (offset or velocity, whichever mode it uses) with its
                 // translation and rotation parts turned to uniform random directions, their
                 // magnitudes times `scale`: suites over scenes of different protocols (paper)
};
const char* distribution_name(StartDistribution d);

// One magnitude of the start distribution.
struct StartLevel {
  double translation_mm = 0, rotation_deg = 0;                 // sphere, ball
  Eigen::Vector3d box_translation_mm = Eigen::Vector3d::Zero();  // box half-widths
  Eigen::Vector3d box_rotation_deg = Eigen::Vector3d::Zero();
  double speed_mm_s = 0, angular_speed_deg_s = 0;              // velocity
  int iterations = -1;                                         // velocity: -1 = the scene's
  double scale = 1;                                            // around_scene
  nlohmann::json to_json(StartDistribution d) const;
  std::string label(StartDistribution d) const;                // e.g. "3 mm, 5 deg"
};

struct SuiteMethod {
  std::string name;
  std::vector<std::string> overrides;  // key=value, as `usvs run --set`
};

struct SuiteSweep {
  std::string key;                     // a scene field's dotted path, e.g. servo.gain
  std::vector<nlohmann::json> values;
  // Each value gets its own trials (seeds and start directions): a population whose members are
  // samples, not settings to compare on the same starts. Shared (false) by default.
  bool own_trials = false;
};

// The six uniform draws of one trial, in [0, 1).
using StartDraw = std::array<double, 6>;

// What a job is, decomposed.
struct JobKey {
  int trial = 0, scene = 0, method = 0, cell = 0;
  int level = 0, sweep_cell = 0;       // cell = level * sweep_cell_count + sweep_cell
};

struct Suite {
  std::string name, description;
  std::string source;                  // the suite file
  std::string base_directory;          // relative scene paths are relative to this
  std::vector<std::string> scenes;     // names or paths, as written
  std::vector<std::string> overrides;  // applied to every configuration, before the method's
  std::uint64_t seed = 1;
  int trials = 10;                     // per configuration
  StartDistribution distribution = StartDistribution::scene;
  std::vector<StartLevel> levels;      // at least one
  std::vector<SuiteMethod> methods;    // at least one
  std::vector<SuiteSweep> sweeps;
  // "tracking": true: results.csv gets the moving-target columns (after the others) and the
  // summary their quantiles per configuration (bench/loop/episode.h TrackingMetrics).
  bool tracking = false;
  nlohmann::json raw;                  // the suite as read (comments stripped), trials resolved

  int sweep_cell_count() const;
  int cell_count() const { return static_cast<int>(levels.size()) * sweep_cell_count(); }
  int configuration_count() const;
  long job_count() const { return static_cast<long>(trials) * configuration_count(); }
  JobKey job_key(long job) const;
  long job_index(const JobKey& key) const;  // uses trial, scene, method, level, sweep_cell
  // The sweep values of a sweep cell, one per sweep, in sweep order.
  std::vector<nlohmann::json> sweep_values(int sweep_cell) const;
  // Every override of a configuration except the start: suite, method, sweep (in this order).
  std::vector<std::string> configuration_overrides(const JobKey& key) const;
  // The seed of a job's episode and start draw: trial_seed(seed, trial), mixed with the values of
  // the own_trials sweeps (splitmix64 of it xor the FNV-1a 64 of each value's compact dump, in
  // sweep order), so a value keeps its trials when others are added to its sweep.
  std::uint64_t job_seed(const JobKey& key) const;
  // A stable fingerprint of `raw` (FNV-1a 64 of its compact dump), hex.
  std::string fingerprint() const;
};

// Resolves NAME (bench/suites/NAME.json in the source tree) or a file path and validates it.
// trials_override > 0 replaces the suite's trial count.
Suite load_suite(const std::string& name_or_file, int trials_override = 0);
Suite suite_from_json(const nlohmann::json& root, const std::string& source, const std::string& base_directory);
std::vector<std::string> bundled_suite_names();

// The seed of trial `index`: splitmix64(splitmix64(suite_seed) ^ index).
std::uint64_t trial_seed(std::uint64_t suite_seed, std::uint64_t index);
// The six uniforms of a trial: u_k = (splitmix64(seed + (k + 1) * 0x9e3779b97f4a7c15) >> 11) * 2^-53.
StartDraw start_draw(std::uint64_t seed);

// The scene's own start, for around_scene.
struct SceneStart {
  bool velocity = false;                                // start.mode
  servo::Vector6d offset = servo::Vector6d::Zero();     // (t, theta u) or the twist (v, w)
};

// The start of one trial, as members of the scene's "start" object to set. For `scene` nothing
// is set. For sphere, ball, box: mode = "offset" and offset; for velocity: mode = "velocity",
// velocity and (when the level gives it) iterations; for around_scene: the scene's mode with its
// offset or velocity turned and scaled.
nlohmann::json start_fields(StartDistribution d, const StartLevel& level, const StartDraw& u,
                            const SceneStart& scene = {});

}  // namespace usvs::bench
