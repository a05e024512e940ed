#include "bench/loop/servo_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace usvs::bench {
namespace {

servo::SectionMeasurement measured(const servo::FeatureVector& s, const servo::Matrix6d& L) {
  servo::SectionMeasurement m;
  m.features.s = s;
  m.L = L;
  return m;
}

servo::Matrix6d some_interaction(double scale) {
  servo::Matrix6d L = servo::Matrix6d::Identity() * scale;
  L(0, 4) = 0.3, L(1, 3) = -0.2, L(3, 2) = 0.5;
  return L;
}

TEST(SceneLaw, CurrentLawIsEq55OnTheFilteredInteraction) {
  SceneConfig config;
  config.interaction_filter_frames = 3;
  SceneLaw law(config);
  law.set_target(servo::FeatureVector::Zero(), servo::RedundantVector::Zero(), servo::Matrix6d::Zero(),
                 servo::RedundantInteraction::Zero());
  EXPECT_EQ(law.command().velocity, servo::Vector6d::Zero());  // no image yet
  const servo::FeatureVector e = (servo::FeatureVector() << 0.001, -0.002, 0.05, 0.0005, 0.1, -0.2).finished();
  const servo::Matrix6d L1 = some_interaction(1), L2 = some_interaction(2);
  law.observe(measured(e, L1), e, 0, Eigen::Isometry3d::Identity());
  EXPECT_EQ(law.L_hat(), L1);  // the first image is taken as it is
  law.observe(measured(e, L2), e, 0.04, Eigen::Isometry3d::Identity());
  const servo::Matrix6d expected = L1 + (L2 - L1) / 4.0;  // L_f + (L - L_f) / (1 + N)
  EXPECT_LT((law.L_hat() - expected).norm(), 1e-15);
  EXPECT_EQ(law.command().velocity, servo::velocity_command(law.L_hat(), e, config.law).velocity);
  // v = -lambda L^-1 e: L v = -lambda e.
  EXPECT_LT((law.L_hat() * law.command().velocity + config.law.gain * e).norm(), 1e-12);
}

TEST(SceneLaw, DesiredAndMeanChoicesUseTheTargetsInteraction) {
  SceneConfig config;
  config.interaction = servo::InteractionChoice::desired;
  SceneLaw law(config);
  const servo::Matrix6d L_star = some_interaction(3);
  law.set_target(servo::FeatureVector::Zero(), servo::RedundantVector::Zero(), L_star,
                 servo::RedundantInteraction::Zero());
  law.observe(measured(servo::FeatureVector::Zero(), some_interaction(1)), servo::FeatureVector::Zero(), 0,
              Eigen::Isometry3d::Identity());
  EXPECT_EQ(law.L_hat(), L_star);
  const servo::Matrix6d L_new = some_interaction(5);
  law.set_desired_interaction(L_new, servo::RedundantInteraction::Zero());
  law.observe(measured(servo::FeatureVector::Zero(), some_interaction(1)), servo::FeatureVector::Zero(), 0.04,
              Eigen::Isometry3d::Identity());
  EXPECT_EQ(law.L_hat(), L_new);
  config.interaction = servo::InteractionChoice::mean;
  SceneLaw mean(config);
  mean.set_target(servo::FeatureVector::Zero(), servo::RedundantVector::Zero(), L_star,
                  servo::RedundantInteraction::Zero());
  mean.observe(measured(servo::FeatureVector::Zero(), some_interaction(1)), servo::FeatureVector::Zero(), 0,
               Eigen::Isometry3d::Identity());
  EXPECT_LT((mean.L_hat() - 0.5 * (some_interaction(1) + L_star)).norm(), 1e-15);
}

TEST(SceneLaw, RedundantWeightsAreRelativeErrorsWithAFloor) {
  SceneConfig config;
  config.redundant.set();
  SceneLaw law(config);
  const servo::FeatureVector s_star = (servo::FeatureVector() << 0.01, 0, 0, 0.02, 0.5, 3).finished();
  const servo::RedundantVector r_star(0.2, -0.05, 1e-5);
  law.set_target(s_star, r_star, servo::Matrix6d::Identity(), servo::RedundantInteraction::Zero());
  const servo::RedundantRows& w = law.redundant_weights();
  EXPECT_DOUBLE_EQ(w.weights[0], 5);
  EXPECT_DOUBLE_EQ(w.weights[1], 20);
  EXPECT_DOUBLE_EQ(w.weights[2], 1e3);          // |s_r*| under the 1e-3 floor
  EXPECT_DOUBLE_EQ(w.feature_weights[0], 50);   // 1 / sqrt(a*)
  EXPECT_DOUBLE_EQ(w.feature_weights[5], 1.0 / 3);
}

// A feature that oscillates as A sin(w t) with the probe at rest is a pure disturbance; after a
// few periods the feed-forward predicts its discrete derivative half a period ahead.
TEST(SceneLaw, CompensationPredictsAPeriodicDisturbance) {
  SceneConfig config;
  config.compensation = true;
  config.compensation_period_s = 2;
  config.compensation_harmonics = 2;
  config.compensation_memory_s = 2;
  config.law.gain = 0.5;
  const double dt = 1.0 / config.servo_rate_hz, A = 0.004, w = 2 * std::numbers::pi / 2;
  SceneLaw law(config);
  law.set_target(servo::FeatureVector::Zero(), servo::RedundantVector::Zero(), servo::Matrix6d::Identity(),
                 servo::RedundantInteraction::Zero());
  double worst = 0;
  for (int k = 0; k <= 500; ++k) {
    const double t = k * dt;
    servo::FeatureVector s = servo::FeatureVector::Zero();
    s[servo::kXg] = A * std::sin(w * t);
    law.observe(measured(s, servo::Matrix6d::Identity()), s, t, Eigen::Isometry3d::Identity());
    // (s_k - s_k-1) / dt = A' cos(w (t_k - dt / 2)), A' = 2 A sin(w dt / 2) / dt: predicted at t + dt / 2.
    const double expected = 2 * A * std::sin(w * dt / 2) / dt * std::cos(w * (t + dt / 2)) / config.law.gain;
    const double fed_forward = law.driven_error()[servo::kXg] - s[servo::kXg];
    if (k >= 250) worst = std::max(worst, std::abs(fed_forward - expected));
  }
  // Within 0.1 % of its amplitude; a prediction one image late would be off by w dt = 12 %.
  EXPECT_LT(worst, 1e-3 * A * w / config.law.gain);
}

// Without a given period the law finds it in the disturbance (period_source estimated), and says
// where each came from.
TEST(SceneLaw, CompensationEstimatesThePeriodFromTheDisturbanceItself) {
  SceneConfig config;
  config.compensation = true;
  config.compensation_period_source = SceneConfig::PeriodSource::estimated;
  const double dt = 1.0 / config.servo_rate_hz, period = 3.3;
  SceneLaw law(config);
  const servo::FeatureVector s_star = (servo::FeatureVector() << 0, 0.05, 0, 0.02, 0, 0).finished();
  law.set_target(s_star, servo::RedundantVector::Zero(), servo::Matrix6d::Identity(), servo::RedundantInteraction::Zero());
  EXPECT_STREQ(law.compensation_period_source(), "estimated");
  for (int k = 0; k <= 400; ++k) {
    servo::FeatureVector s = s_star;
    s[servo::kYg] += 0.004 * std::pow(std::cos(std::numbers::pi * k * dt / period), 4);
    law.observe(measured(s, servo::Matrix6d::Identity()), s - s_star, k * dt, Eigen::Isometry3d::Identity());
    if (k == 50) {
      EXPECT_EQ(law.compensation_period(), 0) << "no period from 2 s of samples";
    }
  }
  EXPECT_NEAR(law.compensation_period(), period, 0.03 * period);
  config.compensation_period_s = 2.5;
  SceneLaw given(config);
  given.set_target(s_star, servo::RedundantVector::Zero(), servo::Matrix6d::Identity(), servo::RedundantInteraction::Zero());
  EXPECT_STREQ(given.compensation_period_source(), "given");
  EXPECT_EQ(given.compensation_period(), 2.5);
  config.compensation = false;
  SceneLaw none(config);
  EXPECT_STREQ(none.compensation_period_source(), "");
}

TEST(CommandDelay, DeliversEachTwistFramesLater) {
  CommandDelay delay(2);
  const servo::Vector6d a = servo::Vector6d::Constant(1), b = servo::Vector6d::Constant(2);
  EXPECT_EQ(delay.push(a), servo::Vector6d::Zero());
  EXPECT_EQ(delay.push(b), servo::Vector6d::Zero());
  EXPECT_EQ(delay.push(servo::Vector6d::Zero()), a);
  EXPECT_EQ(delay.push(servo::Vector6d::Zero()), b);
  CommandDelay none(0);
  EXPECT_EQ(none.push(a), a);
}

}  // namespace
}  // namespace usvs::bench
