// Many episodes of one scene stepped together in worker threads: the engine under usvs.VecEnv.
// Every env is a ServoEnv over the one shared SceneModel (one mesh, face tree and arm model for
// all), with its own seeds; a step runs them in contiguous blocks on `threads` threads, so the
// results do not depend on the thread count.
//
// Seeds: env i's k-th episode has seed seeds[i] for k = 0 and splitmix64(seeds[i] + k) after
// (usvs.Env's sequence). An episode that ends before its first servo image (no target drawn, an
// unreachable start) is skipped for the next seed of the sequence, at most kResetAttempts times.
//
// Autoreset, Gymnasium 1.x's next-step mode: the step that ends an env's episode returns its last
// observation with terminated or truncated set; the env's next step ignores its action, starts
// the next episode and returns its first observation with reward 0 and both flags false.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "bench/scene/scene.h"
#include "bench/env/servo_env.h"
#include "bench/env/worker_pool.h"

namespace usvs::bench {

class VecServoEnv {
 public:
  static constexpr int kResetAttempts = 100;
  static constexpr int kObservationSize = 2 * servo::kFeatureCount;  // [s, s - s*], as usvs.Env

  // `model` must outlive the env.
  VecServoEnv(const SceneModel& model, int num_envs, int threads, const ServoEnvOptions& options,
              const AgentSpec& agent);

  // Starts every env's episode sequence (`seeds`: one per env). Throws std::runtime_error when
  // an env finds no startable episode in kResetAttempts seeds.
  void reset(const std::vector<std::uint64_t>& seeds);
  // Steps every env with its row of `actions` (num_envs x 6, row-major, the agent's units).
  void step(const double* actions);
  // The scene's law at every env's current image, as actions (num_envs x 6).
  void expert_actions(double* out) const;

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int threads() const { return pool_->threads(); }
  const ServoEnv& env(int i) const { return *envs_[i]; }
  // After reset or step: num_envs x kObservationSize, and one value per env.
  const std::vector<double>& observations() const { return observations_; }
  const std::vector<double>& rewards() const { return rewards_; }
  const std::vector<std::uint8_t>& terminated() const { return terminated_; }
  const std::vector<std::uint8_t>& truncated() const { return truncated_; }
  // Episodes started so far by env i (its index in the seed sequence, skips included).
  std::uint64_t episode_index(int i) const { return episode_index_[i]; }

 private:
  void start_episode(int i);
  void write_observation(int i);

  const AgentSpec agent_;
  std::vector<std::unique_ptr<ServoEnv>> envs_;
  std::unique_ptr<WorkerPool> pool_;
  std::vector<std::uint64_t> base_seed_, episode_index_;
  std::vector<std::uint8_t> autoreset_;
  std::vector<double> observations_, rewards_;
  std::vector<std::uint8_t> terminated_, truncated_;
};

}  // namespace usvs::bench
