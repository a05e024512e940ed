// A whole servo episode side by side with the same number of bare mj_step calls on the same
// model: where the time goes (physics and control, sensing, servo law) and the ratio.
// Targets on one core: real-time factor >= 200x at 25 Hz servo / 500 Hz physics, and the whole
// episode <= 1.5x the bare physics time.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include "bench/episode.h"
#include "bench/scene.h"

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

// The same number of mj_step calls as one dynamic episode, with no controller and no sensing,
// on a copy of the model the episode steps (without its visual geoms: ArmModel::
// mujoco_dynamics_model) with gravity off: the arm rests at its keyframe. (With gravity and no
// torques it would fall into its joint limits, and the limit constraints would make the bare
// steps dearer than the controlled ones: a flattering baseline.)
void BM_BareMjStep(benchmark::State& state) {
  const SceneModel& m = model("dynamic");
  const EpisodeResult reference = run_episode(m, {.seed = 1, .record_trace = false});
  const long steps = std::lround(reference.sim_time_s / m.config.arm.physics_dt);
  mjModel* mj = mj_copyModel(nullptr, static_cast<const mjModel*>(m.arm.mujoco_dynamics_model()));
  mju_zero3(mj->opt.gravity);
  mjData* d = mj_makeData(mj);
  for (auto _ : state) {
    mj_resetDataKeyframe(mj, d, 0);
    for (long k = 0; k < steps; ++k) mj_step(mj, d);
    benchmark::DoNotOptimize(d->qpos[0]);
  }
  state.counters["physics_steps"] = static_cast<double>(steps);
  state.counters["active_constraints"] = d->nefc;
  mj_deleteData(d);
  mj_deleteModel(mj);
}

BENCHMARK_CAPTURE(BM_Episode, dynamic, std::string("dynamic"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Episode, kinematic, std::string("kinematic"))->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BareMjStep)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
