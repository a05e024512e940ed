#include "servo/se3.h"

#include <gtest/gtest.h>

#include <random>

namespace usvs::servo {
namespace {

Vector6d random_twist(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Vector6d v;
  for (int k = 0; k < 6; ++k) v[k] = u(rng);
  return v;
}

TEST(Se3, PoseVectorRoundTrip) {
  std::mt19937 rng(1);
  for (int k = 0; k < 20; ++k) {
    Vector6d tr = random_twist(rng, 1.0);
    const Vector6d back = pose_to_vector(pose_from_vector(tr));
    EXPECT_LT((back - tr).norm(), 1e-12);
  }
}

TEST(Se3, ExpLogRoundTripIncludingSmallAngles) {
  std::mt19937 rng(2);
  for (double scale : {1e-7, 1e-3, 0.5, 1.5}) {
    const Vector6d v = random_twist(rng, scale);
    EXPECT_LT((twist_log(twist_exp(v, 1.0)) - v).norm(), 1e-12 * std::max(1.0, scale));
  }
}

TEST(Se3, ExpIsTheFlowOfTheBodyTwist) {
  // d/dt X(t) = X(t) [v]: integrate with many small steps and compare with the closed form.
  std::mt19937 rng(3);
  const Vector6d v = random_twist(rng, 0.8);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const int steps = 20000;
  for (int k = 0; k < steps; ++k) {
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = rotation_from_vector(v.tail<3>() / steps);
    step.translation() = v.head<3>() / steps;
    X = X * step;
  }
  const Eigen::Isometry3d exact = twist_exp(v, 1.0);
  EXPECT_LT((X.translation() - exact.translation()).norm(), 1e-4);
  EXPECT_LT((X.linear() - exact.linear()).norm(), 1e-9);
}

TEST(Se3, PoseErrorIsThetaU) {
  const Eigen::Isometry3d target = pose_from_vector((Vector6d() << 0.1, 0.2, 0.3, 0.1, -0.2, 0.3).finished());
  const Eigen::Isometry3d reached = target * pose_from_vector((Vector6d() << 0, 0, 0, 0, 0, 0.01).finished());
  const PoseError e = pose_error(reached, target);
  EXPECT_NEAR(e.rotation_norm(), 0.01, 1e-12);
  EXPECT_NEAR(e.rotation.z(), 0.01, 1e-12);
  EXPECT_LT(e.position_norm(), 1e-15);
}

}  // namespace
}  // namespace usvs::servo
