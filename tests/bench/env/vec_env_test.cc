#include "bench/env/vec_env.h"

#include <gtest/gtest.h>

#include "bench/scene/scene.h"
#include "bench/scene/seeds.h"

namespace usvs::bench {
namespace {

const SceneModel& asymmetric() {
  static const SceneModel model(load_scene("asymmetric", {"arm.mode=kinematic"}));
  return model;
}

std::vector<double> expert(const VecServoEnv& v) {
  std::vector<double> a(6 * v.num_envs());
  v.expert_actions(a.data());
  return a;
}

// Each env of the vector is the ServoEnv of its seed, stepped alone, bit for bit, whatever the
// thread count.
TEST(VecServoEnv, EveryEnvIsItsEpisodeAloneAndTheThreadCountChangesNothing) {
  const std::vector<std::uint64_t> seeds = {3, 11, 5, 8, 2};
  VecServoEnv one(asymmetric(), 5, 1, {}, {}), three(asymmetric(), 5, 3, {}, {});
  one.reset(seeds);
  three.reset(seeds);
  std::vector<std::unique_ptr<ServoEnv>> alone;
  for (std::uint64_t s : seeds) {
    alone.push_back(std::make_unique<ServoEnv>(asymmetric()));
    ASSERT_TRUE(alone.back()->reset(s));
  }
  for (int k = 0; k < 30; ++k) {
    const std::vector<double> a = expert(one);
    ASSERT_EQ(a, expert(three)) << "step " << k;
    one.step(a.data());
    three.step(a.data());
    ASSERT_EQ(one.observations(), three.observations()) << "step " << k;
    ASSERT_EQ(one.rewards(), three.rewards());
    for (int i = 0; i < 5; ++i) {
      if (alone[i]->done()) continue;
      alone[i]->step(alone[i]->control_law_twist());
      for (int f = 0; f < servo::kFeatureCount; ++f)
        ASSERT_EQ(one.observations()[i * VecServoEnv::kObservationSize + f], alone[i]->features()[f]) << i;
    }
  }
}

TEST(VecServoEnv, AutoresetIsNextStepWithTheSeedSequence) {
  VecServoEnv v(asymmetric(), 2, 2, {.max_steps = 3}, {});
  v.reset({7, 9});
  const std::vector<double> zero(12, 0.0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(v.truncated()[0]);
    v.step(zero.data());
  }
  EXPECT_TRUE(v.truncated()[0]);   // the horizon: the last observation of the episode
  EXPECT_FALSE(v.terminated()[0]);
  EXPECT_EQ(v.episode_index(0), 1u);
  v.step(zero.data());             // ignored: the next episode starts
  EXPECT_FALSE(v.truncated()[0]);
  EXPECT_EQ(v.rewards()[0], 0.0);
  EXPECT_EQ(v.episode_index(0), 2u);
  ServoEnv next(asymmetric());
  ASSERT_TRUE(next.reset(splitmix64(7 + 1)));
  for (int f = 0; f < servo::kFeatureCount; ++f) EXPECT_EQ(v.observations()[f], next.features()[f]);
  EXPECT_EQ(v.env(0).seed(), splitmix64(7 + 1));
}

TEST(VecServoEnv, ABadActionMovesNoEnv) {
  VecServoEnv v(asymmetric(), 2, 2, {}, {});
  v.reset({1, 2});
  const std::vector<double> before = v.observations();
  std::vector<double> a(12, 0.0);
  a[9] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(v.step(a.data()), std::invalid_argument);
  EXPECT_EQ(v.observations(), before);
  EXPECT_EQ(v.env(0).steps(), 0);
  EXPECT_THROW(v.reset({1}), std::invalid_argument);
}

}  // namespace
}  // namespace usvs::bench
