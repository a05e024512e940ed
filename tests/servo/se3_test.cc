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

// A frame P rigidly attached to S moves by X_SP^-1 exp([V_S] dt) X_SP: its body twist is the
// finite difference of that motion's log, against the adjoint.
TEST(Se3, AdjointGivesTheTwistOfAnAttachedFrame) {
  const Eigen::Isometry3d X_SP = pose_from_vector((Vector6d() << 0.03, -0.01, 0.02, 0.4, -1.1, 0.7).finished());
  const Vector6d V_S = (Vector6d() << 0.01, -0.02, 0.005, 0.3, 0.2, -0.4).finished();
  const double dt = 1e-6;
  const Vector6d finite = twist_log(X_SP.inverse() * twist_exp(V_S, dt) * X_SP) / dt;
  const Vector6d V_P = adjoint(X_SP.inverse()) * V_S;
  EXPECT_LT((V_P - finite).norm(), 1e-6 * V_S.norm());
  // The identity leaves a twist alone; Ad(X) Ad(X^-1) is the identity.
  EXPECT_LT((adjoint(Eigen::Isometry3d::Identity()) - Matrix6d::Identity()).norm(), 1e-15);
  EXPECT_LT((adjoint(X_SP) * adjoint(X_SP.inverse()) - Matrix6d::Identity()).norm(), 1e-12);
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
