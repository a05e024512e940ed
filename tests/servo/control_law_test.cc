#include "servo/control_law.h"

#include <gtest/gtest.h>

#include <random>

namespace usvs::servo {
namespace {

Matrix6d random_matrix(int seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  Matrix6d L;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) L(r, c) = n(rng);
  return L;
}

TEST(ControlLaw, SixFeaturesInvertTheMatrix) {
  const Matrix6d L = random_matrix(1);
  FeatureVector e;
  e << 0.01, -0.02, 0.1, 0.003, -0.2, 0.05;
  ControlLawParameters p;
  p.gain = 0.7;
  const ControlCommand cmd = velocity_command(L, e, p);
  ASSERT_FALSE(cmd.singular);
  EXPECT_LT((L * cmd.velocity + 0.7 * e).norm(), 1e-12);
}

TEST(ControlLaw, FewerFeaturesUseTheMinimumNormPseudoInverse) {
  const Matrix6d L = random_matrix(2);
  FeatureVector e;
  e << 0.01, -0.02, 0.1, 0.003, -0.2, 0.05;
  ControlLawParameters p;
  p.gain = 0.5;
  std::string bad;
  ASSERT_TRUE(parse_feature_mask("xg,yg,sqrt_a", FeatureSet{}, p.features, bad));
  const ControlCommand cmd = velocity_command(L, e, p);
  Eigen::Matrix<double, 3, 6> Ls;
  Ls << L.row(0), L.row(1), L.row(3);
  const Eigen::Vector3d es(e[0], e[1], e[3]);
  EXPECT_LT((Ls * cmd.velocity + 0.5 * es).norm(), 1e-12);
  // Minimum norm: the velocity lies in the row space of the selected rows.
  const Eigen::Matrix<double, 6, 6> P = Ls.transpose() * (Ls * Ls.transpose()).inverse() * Ls;
  EXPECT_LT((P * cmd.velocity - cmd.velocity).norm(), 1e-12);
}

TEST(ControlLaw, RedundantRowsGiveTheWeightedLeastSquaresSolution) {
  const Matrix6d L = random_matrix(3);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  RedundantRows rows;
  for (int r = 0; r < kRedundantCount; ++r)
    for (int c = 0; c < 6; ++c) rows.L(r, c) = n(rng);
  rows.mask.set();
  rows.feature_weights << 50, 50, 1, 50, 1, 2;
  rows.weights << 10, 300, 1;
  ControlLawParameters p;
  p.gain = 0.7;
  // Consistent errors (all rows the image of one twist): the exact twist, whatever the weights.
  Vector6d v0;
  v0 << 0.001, -0.002, 0.0005, 0.01, -0.03, 0.02;
  const FeatureVector e = L * v0;
  rows.error = rows.L * v0;
  const ControlCommand exact = redundant_velocity_command(L, e, rows, p);
  ASSERT_FALSE(exact.singular);
  EXPECT_LT((exact.velocity + 0.7 * v0).norm(), 1e-12 * v0.norm());
  // Inconsistent errors: the normal equations of the weighted rows, (A^T A) v = -lambda A^T b.
  rows.error << 0.01, -0.003, 0.02;
  const ControlCommand ls = redundant_velocity_command(L, e, rows, p);
  Eigen::Matrix<double, 9, 6> A;
  Eigen::Matrix<double, 9, 1> b;
  A << rows.feature_weights.asDiagonal() * L, rows.weights.asDiagonal() * rows.L;
  b << rows.feature_weights.cwiseProduct(e), rows.weights.cwiseProduct(rows.error);
  const Vector6d v = -0.7 * A.colPivHouseholderQr().solve(b);
  EXPECT_LT((ls.velocity - v).norm(), 1e-9 * v.norm());
  // No redundant row selected: the paper's square law, bit for bit.
  rows.mask.reset();
  EXPECT_EQ(redundant_velocity_command(L, e, rows, p).velocity, velocity_command(L, e, p).velocity);
}

TEST(ControlLaw, SingularMatrixGivesZeroVelocity) {
  Matrix6d L = random_matrix(3);
  L.row(5) = 2 * L.row(4);
  const ControlCommand cmd = velocity_command(L, FeatureVector::Ones(), ControlLawParameters{});
  EXPECT_TRUE(cmd.singular);
  EXPECT_EQ(cmd.velocity.norm(), 0);
  EXPECT_LT(cmd.min_singular_value, 1e-7);
}

TEST(ControlLaw, ExponentialDecayOnALinearPlant) {
  // s_dot = L v with the exact L: the error decays as exp(-lambda t) (eq. 55).
  const Matrix6d L = random_matrix(4) + 3 * Matrix6d::Identity();
  FeatureVector e = FeatureVector::Constant(0.01);
  ControlLawParameters p;
  p.gain = 0.7;
  const double dt = 1e-3;
  for (int k = 0; k < 1000; ++k) e += dt * L * velocity_command(L, e, p).velocity;
  EXPECT_NEAR(e.norm() / FeatureVector::Constant(0.01).norm(), std::exp(-0.7), 1e-3);
}

TEST(ControlLaw, SingularValuesAreScaledByTheRotationLength) {
  Matrix6d L = Matrix6d::Identity();
  const Eigen::VectorXd sv = scaled_singular_values(L, FeatureMask(kAllFeatures), 0.02);
  EXPECT_NEAR(sv[0], 50.0, 1e-12);  // rotation columns / 0.02
  EXPECT_NEAR(sv[5], 1.0, 1e-12);
}

TEST(ControlLaw, ChoicesParse) {
  InteractionChoice c;
  EXPECT_TRUE(parse_interaction_choice("mean", c));
  EXPECT_EQ(c, InteractionChoice::mean);
  EXPECT_STREQ(interaction_choice_name(InteractionChoice::desired), "desired");
  EXPECT_FALSE(parse_interaction_choice("exact", c));
  const Matrix6d a = Matrix6d::Identity(), b = 3 * Matrix6d::Identity();
  EXPECT_EQ(choose_interaction(InteractionChoice::mean, a, b), 2 * Matrix6d::Identity());
}

TEST(ControlLaw, SpeedLimitsScaleTheWholeTwist) {
  Vector6d v;
  v << 0.03, -0.04, 0, 0.1, 0, 0;  // 50 mm/s, 0.1 rad/s
  // Within both limits: unchanged.
  EXPECT_EQ(limit_twist(v, 0.06, 0.2), v);
  // 20 mm/s allowed: scaled by 0.4, direction kept; the rotation scales with it.
  const Vector6d t = limit_twist(v, 0.02, 0.2);
  EXPECT_NEAR(t.head<3>().norm(), 0.02, 1e-15);
  EXPECT_NEAR(t[3], 0.04, 1e-15);
  EXPECT_NEAR((t - 0.4 * v).norm(), 0, 1e-15);
  // Both exceeded: the stricter one wins (0.05 rad/s: scale 0.5 over 0.4 for 20 mm/s -> 0.4).
  EXPECT_NEAR((limit_twist(v, 0.02, 0.05) - 0.4 * v).norm(), 0, 1e-15);
  EXPECT_NEAR((limit_twist(v, 0.04, 0.02) - 0.2 * v).norm(), 0, 1e-15);
  // Infinite limits (the default): the paper's law.
  const ControlLawParameters paper;
  EXPECT_EQ(limit_twist(v, paper.max_translation_speed, paper.max_rotation_speed), v);
}

}  // namespace
}  // namespace usvs::servo
