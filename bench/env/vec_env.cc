#include "bench/env/vec_env.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "bench/scene/seeds.h"

namespace usvs::bench {

VecServoEnv::VecServoEnv(const SceneModel& model, int num_envs, int threads, const ServoEnvOptions& options,
                         const AgentSpec& agent)
    : agent_(agent) {
  if (num_envs < 1) throw std::invalid_argument("VecServoEnv: num_envs = " + std::to_string(num_envs) + ": expected >= 1");
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<ServoEnv>(model, options));
  pool_ = std::make_unique<WorkerPool>(std::clamp(threads, 1, num_envs));
  base_seed_.assign(num_envs, 0);
  episode_index_.assign(num_envs, 0);
  autoreset_.assign(num_envs, 0);
  observations_.assign(static_cast<size_t>(num_envs) * kObservationSize, 0.0);
  rewards_.assign(num_envs, 0.0);
  terminated_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
}

// The next startable episode of env i's seed sequence.
void VecServoEnv::start_episode(int i) {
  ServoEnv& env = *envs_[i];
  for (int attempt = 0; attempt < kResetAttempts; ++attempt) {
    const std::uint64_t k = episode_index_[i]++;
    // An episode over at its first image leaves the agent nothing to step: the next seed.
    if (env.reset(k == 0 ? base_seed_[i] : splitmix64(base_seed_[i] + k)) && !env.done()) return;
  }
  throw std::runtime_error("VecServoEnv: env " + std::to_string(i) + " started no episode in " +
                           std::to_string(kResetAttempts) + " seeds (the last: " + env.reason() + ")");
}

void VecServoEnv::write_observation(int i) {
  const ServoEnv& env = *envs_[i];
  double* out = observations_.data() + static_cast<size_t>(i) * kObservationSize;
  std::copy(env.features().data(), env.features().data() + servo::kFeatureCount, out);
  std::copy(env.error().data(), env.error().data() + servo::kFeatureCount, out + servo::kFeatureCount);
}

void VecServoEnv::reset(const std::vector<std::uint64_t>& seeds) {
  if (seeds.size() != envs_.size())
    throw std::invalid_argument("VecServoEnv::reset: " + std::to_string(seeds.size()) + " seeds for " +
                                std::to_string(envs_.size()) + " envs");
  pool_->run(num_envs(), [&](int i) {
    base_seed_[i] = seeds[i];
    episode_index_[i] = 0;
    autoreset_[i] = 0;
    start_episode(i);
    write_observation(i);
    rewards_[i] = 0, terminated_[i] = 0, truncated_[i] = 0;
  });
}

void VecServoEnv::step(const double* actions) {
  // Checked before any env moves, so that a bad row leaves every env as it was.
  for (int i = 0; i < num_envs(); ++i)
    if (!Eigen::Map<const servo::Vector6d>(actions + 6 * static_cast<size_t>(i)).allFinite())
      throw std::invalid_argument("VecServoEnv::step: the action of env " + std::to_string(i) + " is not finite");
  pool_->run(num_envs(), [&](int i) {
    ServoEnv& env = *envs_[i];
    if (autoreset_[i]) {
      autoreset_[i] = 0;
      start_episode(i);
      rewards_[i] = 0, terminated_[i] = 0, truncated_[i] = 0;
    } else {
      const servo::Vector6d action = Eigen::Map<const servo::Vector6d>(actions + 6 * static_cast<size_t>(i));
      env.step(agent_.twist(action));
      rewards_[i] = reward(env, agent_);
      terminated_[i] = env.converged() || env.failed();
      truncated_[i] = env.truncated();
      autoreset_[i] = env.done();
    }
    write_observation(i);
  });
}

void VecServoEnv::expert_actions(double* out) const {
  pool_->run(num_envs(), [&](int i) {
    servo::Vector6d v = envs_[i]->control_law_twist();
    if (agent_.normalized) v = v.cwiseQuotient(agent_.scale);
    Eigen::Map<servo::Vector6d>(out + 6 * static_cast<size_t>(i)) = v;
  });
}

}  // namespace usvs::bench
