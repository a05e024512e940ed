#include "servo/motion/period_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace usvs::servo {
namespace {

// A Lujan-like disturbance (cos^4: the fundamental and its second harmonic) in two features, with
// white noise.
FeatureVector breathing(double t, double period, std::mt19937_64& rng, double noise) {
  std::normal_distribution<double> n(0.0, noise);
  const double c = std::cos(std::numbers::pi * t / period);
  FeatureVector d = FeatureVector::Zero();
  d[kYg] = std::pow(c, 4) + n(rng);
  d[kAlpha] = 0.3 * std::pow(c, 4) + n(rng);
  return d;
}

TEST(PeriodEstimator, FindsTheBreathingPeriodNotAHarmonicOrAMultiple) {
  for (double period : {2.0, 3.3, 4.0, 5.5}) {
    std::mt19937_64 rng(1);
    PeriodEstimator e({}, 0.04);
    for (int k = 0; k < 400; ++k) e.add(breathing(k * 0.04, period, rng, 0.05));
    const std::optional<double> found = e.period();
    ASSERT_TRUE(found.has_value()) << period;
    EXPECT_NEAR(*found, period, 0.02 * period) << period;
  }
}

TEST(PeriodEstimator, NoPeriodInNoiseOrBeforeEnoughSamples) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  PeriodEstimator noise({}, 0.04);
  for (int k = 0; k < 400; ++k) noise.add(FeatureVector::NullaryExpr([&](Eigen::Index) { return n(rng); }));
  EXPECT_FALSE(noise.period().has_value());
  PeriodEstimator early({}, 0.04);
  for (int k = 0; k < 60; ++k) early.add(breathing(k * 0.04, 4.0, rng, 0.0));  // 2.4 s: under two shortest periods
  EXPECT_FALSE(early.period().has_value());
  // The correlation of a pure sine at half its period is -1, at its period +1.
  PeriodEstimator sine({}, 0.04);
  for (int k = 0; k < 400; ++k) {
    FeatureVector d = FeatureVector::Zero();
    d[kXg] = std::sin(2 * std::numbers::pi * k * 0.04 / 4.0);
    sine.add(d);
  }
  EXPECT_NEAR(sine.correlation(100), 1.0, 0.02);
  EXPECT_NEAR(sine.correlation(50), -1.0, 0.02);
}

}  // namespace
}  // namespace usvs::servo
