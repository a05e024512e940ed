#include "servo/motion/motion_compensation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace usvs::servo {
namespace {

TEST(PeriodicDisturbanceEstimator, LearnsAPeriodicSignalAndPredictsAhead) {
  PeriodicDisturbanceEstimator e({.period = 4, .harmonics = 2, .forgetting = 0.995, .prior = 1});
  auto d = [](double t) {
    FeatureVector v = FeatureVector::Zero();
    v[0] = 0.003 * std::sin(2 * std::numbers::pi * t / 4) + 0.001 * std::cos(4 * std::numbers::pi * t / 4);
    v[3] = 0.0005;
    return v;
  };
  EXPECT_EQ(e.predict(0), FeatureVector::Zero());
  for (int k = 0; k < 400; ++k) e.update(k * 0.04, d(k * 0.04));
  for (double t : {16.02, 17.5, 19.9}) EXPECT_LT((e.predict(t) - d(t)).norm(), 2e-5) << t;  // the prior and forgetting bias it slightly
}

TEST(FeatureDisturbance, SubtractsTheProbesOwnMotion) {
  Matrix6d L = Matrix6d::Identity();
  L(0, 1) = 2;
  FeatureVector before = FeatureVector::Zero(), now = FeatureVector::Zero();
  Vector6d u = Vector6d::Zero();
  u[1] = 0.01;
  now[0] = 0.04 * (2 * 0.01) + 0.04 * 0.5;  // the probe's effect plus a disturbance of 0.5 /s
  FeatureMask mask;
  mask.set(0);
  const FeatureVector d = feature_disturbance(now, before, L, u, 0.04, mask);
  EXPECT_NEAR(d[0], 0.5, 1e-12);
  EXPECT_EQ(d[1], 0);  // not driving
}

}  // namespace
}  // namespace usvs::servo
