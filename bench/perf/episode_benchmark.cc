// A whole servo episode side by side with the same number of bare mj_step calls on the same
// model (replaying the episode's own motion): where the time goes (physics and control,
// sensing, servo law) and the ratio, BM_EpisodeOverBare.
// Targets on one core: real-time factor >= 200x at 25 Hz servo / 500 Hz physics, and the whole
// episode <= 1.5x the bare physics time. BM_ModelSearch: the search on the model before a servo.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "bench/loop/episode.h"
#include "bench/loop/known_model.h"
#include "bench/loop/sensing.h"
#include "bench/scene/scene.h"

namespace {

using namespace usvs::bench;

const SceneModel& model(const std::string& mode) {
  static const SceneModel dynamic(load_scene("asymmetric", {"arm.mode=dynamic"}));
  static const SceneModel kinematic(load_scene("asymmetric", {"arm.mode=kinematic"}));
  return mode == "kinematic" ? kinematic : dynamic;
}

void BM_Episode(benchmark::State& state, const std::string& mode) {
  const SceneModel& m = model(mode);
  EpisodeResult last;
  for (auto _ : state) {
    last = run_episode(m, {.seed = 1, .record_trace = false});
    benchmark::DoNotOptimize(last.iterations);
  }
  state.counters["iterations"] = last.iterations;
  state.counters["sim_time_s"] = last.sim_time_s;
  state.counters["realtime_factor"] = last.realtime_factor;
  const double total = last.time_physics_s + last.time_sensing_s + last.time_servo_s;
  state.counters["share_physics"] = last.time_physics_s / total;
  state.counters["share_sensing"] = last.time_sensing_s / total;
  state.counters["share_servo"] = last.time_servo_s / total;
  state.counters["physics_steps"] = last.sim_time_s / m.config.arm.physics_dt;
}

// ---- Bare physics baselines ---------------------------------------------------------------
// The episode's physics without its controller, sensing and servo law, two ways:
//   replay: the episode's own motion. One recorded episode gives the state its first physics
//     step started from and the joint controls of every step; replaying them with plain mj_step
//     on the same model retraces the same states (the replay_deviation counter checks it). This is
//     the baseline of the 1.5x target: the same steps on the same states.
//   rest: the arm resting at its keyframe, gravity off. A resting arm steps ~4 % cheaper than a
//     moving one; with gravity and no torques it would fall into its joint limits instead, whose
//     constraints would make every step dearer.

// What one episode did to the physics, recorded through MuJoCo's control callback, which
// mj_step1 calls at its end: before the controller sets that step's torques, so call k sees the
// controls of step k - 1 and the state step k starts from.
struct PhysicsRecording {
  std::vector<double> qpos, qvel;        // before each step, 6 per step
  std::vector<double> ctrl;              // of each step, nu per step (the last repeats)
};
PhysicsRecording* g_recording = nullptr;  // the benchmarks run on one thread

void record_step(const mjModel* m, mjData* d) {
  PhysicsRecording& r = *g_recording;
  if (!r.qpos.empty()) r.ctrl.insert(r.ctrl.end(), d->ctrl, d->ctrl + m->nu);
  r.qpos.insert(r.qpos.end(), d->qpos, d->qpos + m->nq);
  r.qvel.insert(r.qvel.end(), d->qvel, d->qvel + m->nv);
}

PhysicsRecording record_episode(const SceneModel& m) {
  PhysicsRecording recording;
  struct Recording {  // the callback is removed however run_episode ends
    explicit Recording(PhysicsRecording* r) { g_recording = r, mjcb_control = record_step; }
    ~Recording() { mjcb_control = nullptr, g_recording = nullptr; }
  };
  {
    const Recording on(&recording);
    run_episode(m, {.seed = 1, .record_trace = false});
  }
  const auto* mj = static_cast<const mjModel*>(m.arm.mujoco_dynamics_model());
  if (recording.qpos.size() < 2 * static_cast<size_t>(mj->nq)) {
    throw std::runtime_error("episode_benchmark: the recorded episode took fewer than 2 physics steps");
  }
  const std::vector<double> last(recording.ctrl.end() - mj->nu, recording.ctrl.end());
  recording.ctrl.insert(recording.ctrl.end(), last.begin(), last.end());
  return recording;
}

class BarePhysics {
 public:
  // at_rest: the resting baseline on a copy of the model with gravity off; else the replay.
  BarePhysics(const SceneModel& m, bool at_rest)
      : model_(mj_copyModel(nullptr, static_cast<const mjModel*>(m.arm.mujoco_dynamics_model()))),
        at_rest_(at_rest), recording_(record_episode(m)) {
    if (at_rest) mju_zero3(model_->opt.gravity);
    data_ = mj_makeData(model_);
  }
  ~BarePhysics() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  BarePhysics(const BarePhysics&) = delete;
  BarePhysics& operator=(const BarePhysics&) = delete;

  long steps() const { return static_cast<long>(recording_.qpos.size()) / model_->nq; }

  // Runs every step. With `check`, returns the largest deviation of a replayed joint position
  // from the recorded one (0 when the replay retraces the episode), outside the timed runs.
  double run(bool check = false) {
    const int nq = model_->nq, nv = model_->nv, nu = model_->nu;
    if (at_rest_) {
      mj_resetDataKeyframe(model_, data_, 0);
    } else {
      mj_resetData(model_, data_);
      mju_copy(data_->qpos, recording_.qpos.data(), nq);
      mju_copy(data_->qvel, recording_.qvel.data(), nv);
    }
    double deviation = 0;
    for (long k = 0; k < steps(); ++k) {
      if (!at_rest_) {
        for (int i = 0; check && i < nq; ++i)
          deviation = std::max(deviation, std::abs(data_->qpos[i] - recording_.qpos[k * nq + i]));
        mju_copy(data_->ctrl, recording_.ctrl.data() + k * nu, nu);
      }
      mj_step(model_, data_);
    }
    benchmark::DoNotOptimize(data_->qpos[0]);
    return deviation;
  }
  int active_constraints() const { return data_->nefc; }

 private:
  mjModel* model_;
  bool at_rest_;
  PhysicsRecording recording_;
  mjData* data_ = nullptr;
};

void BM_BarePhysics(benchmark::State& state, bool at_rest) {
  BarePhysics bare(model("dynamic"), at_rest);
  const double deviation = bare.run(/*check=*/true);
  for (auto _ : state) bare.run();
  state.counters["physics_steps"] = static_cast<double>(bare.steps());
  state.counters["active_constraints"] = bare.active_constraints();
  if (!at_rest) state.counters["replay_deviation"] = deviation;
}

// The ratio itself, robust to a host whose speed drifts between benchmarks: each iteration times
// one dynamic episode and then its replay, back to back; the counters are the median of the
// per-iteration ratios and the ratio of the total times.
void BM_EpisodeOverBare(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const SceneModel& m = model("dynamic");
  BarePhysics bare(m, /*at_rest=*/false);
  std::vector<double> ratios;
  double episode_total = 0, bare_total = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(run_episode(m, {.seed = 1, .record_trace = false}).iterations);
    const auto t1 = Clock::now();
    bare.run();
    const auto t2 = Clock::now();
    const double episode = std::chrono::duration<double>(t1 - t0).count();
    const double physics = std::chrono::duration<double>(t2 - t1).count();
    ratios.push_back(episode / physics);
    episode_total += episode, bare_total += physics;
  }
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  state.counters["ratio_median"] = ratios[ratios.size() / 2];
  state.counters["ratio_of_totals"] = episode_total / bare_total;
  state.counters["episode_ms"] = 1e3 * episode_total / ratios.size();
  state.counters["bare_ms"] = 1e3 * bare_total / ratios.size();
}

// servo.model_search alone (bench/loop/known_model.h): the anatomy-search scene's search from
// its 16 mm / 20 deg start on organ seed 0 with `range(0)` faces, 32 virtual runs of the biplane
// law on the model. What it adds to an episode before the servo.
void BM_ModelSearch(benchmark::State& state) {
  const std::vector<std::string> overrides = {"arm.mode=kinematic", "object.organ.faces=" + std::to_string(state.range(0))};
  SceneConfig config = load_scene("anatomy-search", overrides);
  config.model_search.active = false;  // the episode places the target and the start only
  const SceneModel model(config);
  Episode episode(model);
  episode.reset(1);
  if (!episode.result().target_captured) {
    state.SkipWithError(("no target: " + episode.reason()).c_str());
    return;
  }
  std::vector<SearchPlane> planes;
  std::vector<Eigen::Isometry3d> layout{Eigen::Isometry3d::Identity()};
  layout.insert(layout.end(), config.extra_planes.begin(), config.extra_planes.end());
  for (const Eigen::Isometry3d& X_SP : layout) {
    const usvs::servo::SectionMeasurement m = measure_exact_cut(
        model_section(model.slicer, ModelPlacement{}, episode.target() * X_SP, config.probe), config, false);
    planes.push_back({X_SP, m.features.s, m.L});
  }
  config.model_search.active = true;
  ModelSearchResult found;
  for (auto _ : state) {
    found = search_model(model.slicer, ModelPlacement{}, config, planes, episode.probe_pose(), 1);
    benchmark::DoNotOptimize(found.converged);
  }
  state.counters["runs"] = found.runs;
  state.counters["converged"] = found.converged;
  state.counters["found_mm"] =
      found.pose ? 1e3 * usvs::servo::pose_error(*found.pose, episode.target()).position_norm() : -1;
}

BENCHMARK(BM_ModelSearch)->Arg(20'000)->Arg(200'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Episode, dynamic, std::string("dynamic"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Episode, kinematic, std::string("kinematic"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BarePhysics, replay, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BarePhysics, rest, true)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeOverBare)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
