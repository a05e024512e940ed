#include "servo/estimation/curve_estimator.h"

#include <gtest/gtest.h>

#include <random>

namespace usvs::servo {
namespace {

CurveParameters curve(double eta2, double tau2, double eta1, double tau1, double eta0, double tau0) {
  return (CurveParameters() << eta2, tau2, eta1, tau1, eta0, tau0).finished();
}

Eigen::Vector3d point_on(const CurveParameters& t, double iz) {
  return {t[0] * iz * iz + t[2] * iz + t[4], t[1] * iz * iz + t[3] * iz + t[5], iz};
}

TEST(CurveEstimator, BatchFitRecoversAnExactQuadratic) {
  const CurveParameters truth = curve(3.0, -2.0, 0.4, -0.3, 0.012, 0.055);
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < 60; ++k) points.push_back(point_on(truth, -0.004 + 1e-4 * k));
  CurveParameters theta;
  ASSERT_TRUE(fit_curve(points, theta));
  EXPECT_LT((theta - truth).norm(), 1e-8 * truth.norm());
  // Two depths cannot determine a quadratic.
  EXPECT_FALSE(fit_curve({point_on(truth, 0), point_on(truth, 0.001), point_on(truth, 0.001)}, theta));
}

TEST(CurveEstimator, RecursiveFitConvergesFromZero) {
  const CurveParameters truth = curve(3.0, -2.0, 0.4, -0.3, 0.012, 0.055);
  // beta 0.8 and f0 1e6 as in the paper; beta0 near zero, because in SI units the curvature's
  // information per image (iz^4 ~ 1e-10 for a 4 mm sweep) is far below the paper's floor
  // beta0 = 5e-8, which would regularise eta2 and tau2 away (see PaperFloorRegularisesCurvature).
  CurveRls rls({.beta = 0.8, .f0 = 1e6, .beta0 = 1e-24});
  for (int k = 0; k < 200; ++k) rls.update(point_on(truth, 0.004 * std::sin(0.1 * k)));
  // The tangent, what the interaction matrix needs, is recovered along the swept depths.
  for (double iz : {-0.003, 0.0, 0.003}) EXPECT_LT((rls.tangent(iz) - Eigen::Vector3d(2 * 3.0 * iz + 0.4, 2 * -2.0 * iz - 0.3, 1)).norm(), 1e-6);
  EXPECT_LT(std::abs(rls.theta()[4] - 0.012), 1e-9);
}

TEST(CurveEstimator, ForgettingTracksAChangedCurve) {
  const CurveParameters before = curve(1.0, 1.0, 0.2, 0.1, 0.01, 0.05);
  const CurveParameters after = curve(-2.0, 0.5, -0.3, 0.4, 0.013, 0.048);
  CurveRls forgetting({.beta = 0.8, .f0 = 1e6, .beta0 = 1e-24});
  CurveRls remembering({.beta = 1.0, .f0 = 1e6, .beta0 = 1e-24});
  int k = 0;
  for (; k < 150; ++k)
    for (CurveRls* r : {&forgetting, &remembering}) r->update(point_on(before, 0.004 * std::sin(0.2 * k)));
  for (; k < 230; ++k)
    for (CurveRls* r : {&forgetting, &remembering}) r->update(point_on(after, 0.004 * std::sin(0.2 * k)));
  const Eigen::Vector3d exact(2 * after[0] * 0.002 + after[2], 2 * after[1] * 0.002 + after[3], 1);
  EXPECT_LT((forgetting.tangent(0.002) - exact).norm(), 1e-6);
  EXPECT_GT((remembering.tangent(0.002) - exact).norm(), 1e-3);  // without forgetting it lags
}

TEST(CurveEstimator, PaperFloorRegularisesCurvature) {
  // With the paper's beta0 = 1/(20 f0) in SI units the slope is still found but the curvature is
  // shrunk toward its initial value: the tangent error grows with the depth, about 2 eta2 iz.
  const CurveParameters truth = curve(3.0, -2.0, 0.4, -0.3, 0.012, 0.055);
  CurveRls rls;
  for (int k = 0; k < 200; ++k) rls.update(point_on(truth, 0.004 * std::sin(0.1 * k)));
  EXPECT_LT(std::abs(rls.theta()[2] - 0.4), 0.05);
  EXPECT_GT(std::abs(rls.theta()[0] - 3.0), 1.0);
}

// The estimator keeps a 3 x 3 information matrix per coordinate; eq. 46-47 as printed use the
// full 6 x 6 F^-1 and Phi. Both must give the same estimates, batch start included.
TEST(CurveEstimator, MatchesTheSixBySixEquationsOfThePaper) {
  const RlsSettings settings{.beta = 0.8, .f0 = 1e6, .beta0 = 1.0 / (20 * 1e6)};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 2e-4);
  const CurveParameters truth = curve(3.0, -2.0, 0.4, -0.3, 0.012, 0.055);
  auto noisy = [&](double iz) {
    Eigen::Vector3d p = point_on(truth, iz);
    p.x() += noise(rng), p.y() += noise(rng);
    return p;
  };

  std::vector<Eigen::Vector3d> window;
  for (int k = 0; k < 60; ++k) window.push_back(noisy(-0.003 + 1e-4 * k));
  CurveParameters theta0;
  ASSERT_TRUE(fit_curve(window, theta0, 1.0 / settings.f0));
  Matrix6d normal = Matrix6d::Identity() / settings.f0;
  CurveParameters rhs = CurveParameters::Zero();
  for (const auto& p : window) {
    const auto phi = curve_regressor(p.z());
    normal += phi * phi.transpose();
    rhs += phi * p.head<2>();
  }
  const CurveParameters batch6 = normal.ldlt().solve(rhs);
  EXPECT_LT((theta0 - batch6).norm(), 1e-9 * batch6.norm());

  CurveRls rls(settings);
  rls.reset(theta0);
  CurveParameters theta6 = theta0;
  Matrix6d F_inverse = Matrix6d::Identity() / settings.f0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d p = noisy(0.004 * std::sin(0.13 * k));
    rls.update(p);
    const auto phi = curve_regressor(p.z());
    F_inverse = settings.beta * F_inverse + phi * phi.transpose() +
                (1 - settings.beta) * settings.beta0 * Matrix6d::Identity();
    theta6 += F_inverse.ldlt().solve(phi * (p.head<2>() - phi.transpose() * theta6));
    ASSERT_LT((rls.theta() - theta6).norm(), 1e-8 * theta6.norm()) << "update " << k;
  }
  // And the estimates are not trivially equal: the noisy fit moved away from its start.
  EXPECT_GT((rls.theta() - theta0).norm(), 1e-6);
}

TEST(CurveEstimator, NormalIsPerpendicularToBothTangents) {
  const Eigen::Vector3d di(0.3, -0.8, 0), dt(0.2, 0.1, 1);
  const Eigen::Vector3d n = normal_from_tangents(di, dt);
  EXPECT_NEAR(n.dot(di), 0, 1e-15);
  EXPECT_NEAR(n.dot(dt), 0, 1e-15);
  EXPECT_GT(n.norm(), 0.5);
}

}  // namespace
}  // namespace usvs::servo
