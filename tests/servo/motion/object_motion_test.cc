#include "servo/motion/object_motion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace usvs::servo {
namespace {

TEST(Lujan, PeakToPeakIsBAndPeriodIsT) {
  const LujanParameters p{.z0 = 0.01, .amplitude = 0.012, .period = 4, .n = 2, .phase = 0.3};
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k <= 40000; ++k) {
    const double t = 8.0 * k / 40000;
    lo = std::min(lo, lujan_position(t, p)), hi = std::max(hi, lujan_position(t, p));
    EXPECT_NEAR(lujan_position(t + p.period, p), lujan_position(t, p), 1e-15);
  }
  EXPECT_NEAR(hi - lo, p.amplitude, 1e-9);
  EXPECT_NEAR(hi, p.z0, 1e-12);  // exhale
  // Not periodic with half the period: T is the smallest period.
  EXPECT_GT(std::abs(lujan_position(0.5, p) - lujan_position(0.5 + p.period / 3, p)), 1e-4);
}

TEST(Lujan, MeanIsZ0MinusBBinomialOver4PowerN) {
  for (int n : {1, 2, 3}) {
    const LujanParameters p{.z0 = 0.0, .amplitude = 0.01, .period = 3, .n = n, .phase = 0.1};
    double sum = 0;
    const int m = 100000;
    for (int k = 0; k < m; ++k) sum += lujan_position(p.period * k / m, p);
    EXPECT_NEAR(sum / m, lujan_mean(p), 1e-12);
  }
  EXPECT_NEAR(lujan_mean({.z0 = 0, .amplitude = 1, .period = 1, .n = 2, .phase = 0}), -6.0 / 16, 1e-15);
}

TEST(Breathing, WithoutJitterIsTheLujanModelAlongTheDirection) {
  BreathingMotion b;
  b.lujan = {.z0 = 0, .amplitude = 0.012, .period = 4, .n = 2, .phase = std::numbers::pi / 2};
  b.direction = Eigen::Vector3d(0, 0.6, 0.8);
  b.rotation_amplitude = 0.05;
  for (double t : {0.0, 0.7, 1.9, 2.0, 5.3, 13.1}) {
    const Eigen::Isometry3d M = b.displacement(t);
    EXPECT_NEAR((M.translation() - lujan_position(t, b.lujan) * b.direction).norm(), 0, 1e-12) << t;
    const double w = -lujan_position(t, b.lujan) / b.lujan.amplitude;
    EXPECT_NEAR(rotation_to_vector(M.linear()).x(), 0.05 * w, 1e-12);
  }
  EXPECT_TRUE(b.displacement(0).isApprox(Eigen::Isometry3d::Identity(), 1e-12));  // t = 0 at exhale
}

TEST(Breathing, JitteredCyclesChangePeriodAndAmplitudeAndStayContinuous) {
  BreathingMotion b;
  b.lujan = {.z0 = 0, .amplitude = 0.01, .period = 4, .n = 2, .phase = std::numbers::pi / 2};
  b.cycles = {{1.0, 1.0}, {1.25, 0.5}, {0.8, 1.5}};
  // Cycle 1 spans [4, 9] s with half the amplitude: its inhale peak at 6.5 s.
  EXPECT_NEAR(b.displacement(6.5).translation().z(), -0.005, 1e-12);
  // Cycle 2 spans [9, 12.2] s, amplitude 1.5: peak at 10.6 s.
  EXPECT_NEAR(b.displacement(10.6).translation().z(), -0.015, 1e-12);
  // Continuity across the cycle boundaries (exhale: zero displacement whatever the amplitude).
  for (double boundary : {4.0, 9.0, 12.2}) {
    const double a = b.displacement(boundary - 1e-7).translation().z(), c = b.displacement(boundary + 1e-7).translation().z();
    EXPECT_NEAR(a, c, 1e-12) << boundary;
  }
  // Past the drawn cycles: nominal again.
  EXPECT_NEAR(b.displacement(12.2 + 2).translation().z(), -0.01, 1e-12);
}

TEST(Trajectory, ExactAtKnotsContinuousBetween) {
  TrajectoryMotion m;
  m.times = {0, 1, 2.5};
  m.poses = {pose_from_vector((Vector6d() << 0, 0, 0, 0, 0, 0).finished()),
             pose_from_vector((Vector6d() << 0.01, -0.02, 0.005, 0.1, 0.2, -0.3).finished()),
             pose_from_vector((Vector6d() << -0.01, 0.0, 0.02, -0.4, 0.1, 0.5).finished())};
  for (size_t i = 0; i < m.times.size(); ++i) EXPECT_TRUE(m.displacement(m.times[i]).isApprox(m.poses[i], 1e-12));
  EXPECT_TRUE(m.displacement(-1).isApprox(m.poses.front(), 1e-15));
  EXPECT_TRUE(m.displacement(9).isApprox(m.poses.back(), 1e-15));
  // Continuity: small steps give small pose changes, also across the knot at 1 s.
  for (double t = 0; t < 2.5; t += 0.01) {
    const Vector6d jump = twist_log(m.displacement(t).inverse() * m.displacement(t + 1e-6));
    EXPECT_LT(jump.norm(), 1e-5) << t;
  }
  // The geodesic: constant body twist within a segment.
  const Vector6d a = twist_log(m.displacement(1.2).inverse() * m.displacement(1.3));
  const Vector6d b = twist_log(m.displacement(2.0).inverse() * m.displacement(2.1));
  EXPECT_LT((a - b).norm(), 1e-10);
}

TEST(Drift, IsTheExponentialOfTheTwist) {
  DriftMotion d;
  d.twist << 0.001, 0, -0.002, 0, 0.01, 0;
  EXPECT_TRUE(d.displacement(3).isApprox(twist_exp(d.twist, 3), 1e-15));
  EXPECT_TRUE(d.displacement(0).isApprox(Eigen::Isometry3d::Identity(), 1e-15));
}

}  // namespace
}  // namespace usvs::servo
