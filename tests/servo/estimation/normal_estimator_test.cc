#include "servo/estimation/normal_estimator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace usvs::servo {
namespace {

// An ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 seen by a probe whose image plane is z = h of
// the ellipsoid frame, tilted about x by `tilt`: returns the section (fine polygon) in the probe
// frame and the probe pose X_BS in the ellipsoid frame.
constexpr double a = 0.012, b = 0.02, c = 0.03;

struct View {
  Section section;
  Eigen::Isometry3d X_BS;
};

View view(double h, double tilt) {
  View v;
  v.X_BS = Eigen::Isometry3d::Identity();
  v.X_BS.linear() = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
  v.X_BS.translation() = Eigen::Vector3d(0, 0, h);
  // Intersect the plane with the ellipsoid by marching rays in the plane from the plane's
  // centre point (the ellipsoid is convex): p(t) = o + t (cos g ex + sin g ey).
  const Eigen::Vector3d o = v.X_BS.translation();
  const Eigen::Vector3d ex = v.X_BS.linear().col(0), ey = v.X_BS.linear().col(1);
  const Eigen::Vector3d scale(1 / (a * a), 1 / (b * b), 1 / (c * c));
  Contour contour;
  for (int k = 0; k < 1440; ++k) {
    const double g = 2 * std::numbers::pi * k / 1440;
    const Eigen::Vector3d d = std::cos(g) * ex + std::sin(g) * ey;
    // (o + t d)^T S (o + t d) = 1
    const double A = d.cwiseProduct(scale).dot(d), B = 2 * o.cwiseProduct(scale).dot(d),
                 C = o.cwiseProduct(scale).dot(o) - 1;
    const double t = (-B + std::sqrt(B * B - 4 * A * C)) / (2 * A);
    const Eigen::Vector3d p = o + t * d;
    contour.points.push_back((v.X_BS.inverse() * p).head<2>());
    contour.normals.push_back(v.X_BS.linear().transpose() * p.cwiseProduct(scale));
  }
  v.section = {contour};
  return v;
}

TEST(NormalEstimator, NormalsApproachTheTruthAsTheProbeSweepsOutOfPlane) {
  NormalEstimator estimator(180, NormalEstimatorSettings{});  // the paper's settings
  // Learning: 60 images moving out of plane (z from 4 to 10 mm) with a slow tilt.
  for (int k = 0; k < 60; ++k) {
    const View v = view(0.004 + 1e-4 * k, 0.002 * k);
    estimator.observe(sample_polar(v.section, 180), v.X_BS);
  }
  EXPECT_EQ(estimator.initialize(), 180);
  // Tracking: back toward the start.
  std::vector<double> errors;
  for (int k = 0; k < 40; ++k) {
    const View v = view(0.010 - 1e-4 * k, 0.12 - 0.002 * k);
    const PolarContour polar = sample_polar(v.section, 180);
    estimator.update(polar, v.X_BS);
    if (k < 39) continue;
    const std::vector<Eigen::Vector3d> n = estimator.normals(polar, v.X_BS);
    for (int i = 0; i < 180; ++i)
      errors.push_back(normal_angle(n[i], polar.samples[i].surface_normal) * 180 / std::numbers::pi);
  }
  std::sort(errors.begin(), errors.end());
  // The bound reached with exact contours and the paper's settings: median under 1.2 degrees,
  // worst under 2.5 degrees. The prior F[t0] = f0 I shrinks the curvature a 6 mm sweep cannot
  // pin down (CurveEstimator.PaperFloorRegularisesCurvature): the residual is that curvature.
  EXPECT_LT(errors[errors.size() / 2], 1.2);
  EXPECT_LT(errors.back(), 2.5);
}

TEST(NormalEstimator, TheBatchPriorIsASettingThatReachesTheInitialFit) {
  // estimator.batch_prior = false (the paper's batch fit) fits the curvature the prior shrinks:
  // the initial normals differ, both close to the truth on exact contours.
  NormalEstimatorSettings paper;
  paper.batch_prior = false;
  NormalEstimator with_prior(180, NormalEstimatorSettings{}), without(180, paper);
  View last;
  for (int k = 0; k < 60; ++k) {
    last = view(0.004 + 1e-4 * k, 0.002 * k);
    with_prior.observe(sample_polar(last.section, 180), last.X_BS);
    without.observe(sample_polar(last.section, 180), last.X_BS);
  }
  ASSERT_EQ(with_prior.initialize(), 180);
  ASSERT_EQ(without.initialize(), 180);
  const PolarContour polar = sample_polar(last.section, 180);
  const std::vector<Eigen::Vector3d> a = with_prior.normals(polar, last.X_BS), b = without.normals(polar, last.X_BS);
  double largest_difference = 0, worst_a = 0, worst_b = 0;
  for (int i = 0; i < 180; ++i) {
    largest_difference = std::max(largest_difference, normal_angle(a[i], b[i]));
    worst_a = std::max(worst_a, normal_angle(a[i], polar.samples[i].surface_normal));
    worst_b = std::max(worst_b, normal_angle(b[i], polar.samples[i].surface_normal));
  }
  // On exact contours the unshrunk fit is the closer one (the prior pays off under noise only).
  EXPECT_GT(largest_difference, 1e-6);
  EXPECT_LT(worst_b, worst_a);
  EXPECT_LT(worst_a * 180 / std::numbers::pi, 10);
}

TEST(NormalEstimator, AtTheFirstImageOfTheSweepOnlyTheUnshrunkFitKeepsTheCurvature) {
  // The model-free L(s*) evaluates the batch fit at the target, the sweep's first image. There
  // the prior's near-straight curve is a secant of the sweep and misses the tangent by the
  // surface's curvature times half the sweep; the paper's unshrunk quadratic keeps it.
  NormalEstimatorSettings paper;
  paper.batch_prior = false;
  paper.window = 60;
  NormalEstimator with_prior(180, NormalEstimatorSettings{}), without(180, paper);
  const View first = view(0.004, 0.0);
  for (int k = 0; k < 60; ++k) {
    const View v = view(0.004 + 1e-4 * k, 0.002 * k);
    with_prior.observe(sample_polar(v.section, 180), v.X_BS);
    without.observe(sample_polar(v.section, 180), v.X_BS);
  }
  ASSERT_EQ(with_prior.initialize(), 180);
  ASSERT_EQ(without.initialize(), 180);
  const PolarContour polar = sample_polar(first.section, 180);
  const std::vector<Eigen::Vector3d> a = with_prior.normals(polar, first.X_BS), b = without.normals(polar, first.X_BS);
  std::vector<double> ea, eb;
  for (int i = 0; i < 180; ++i) {
    ea.push_back(normal_angle(a[i], polar.samples[i].surface_normal) * 180 / std::numbers::pi);
    eb.push_back(normal_angle(b[i], polar.samples[i].surface_normal) * 180 / std::numbers::pi);
  }
  std::sort(ea.begin(), ea.end()), std::sort(eb.begin(), eb.end());
  EXPECT_LT(eb[90], 0.3);
  EXPECT_LT(eb.back(), 1.0);
  EXPECT_GT(ea[90], 3 * eb[90]);
}

TEST(NormalEstimator, ExcitationGateHoldsTheEstimateWhenTheProbeStops) {
  NormalEstimatorSettings settings;
  settings.rls.beta0 = 1e-24;
  settings.min_depth_step = 1e-4;
  NormalEstimator estimator(90, settings);
  for (int k = 0; k < 60; ++k) {
    const View v = view(0.004 + 1e-4 * k, 0.0);
    estimator.observe(sample_polar(v.section, 90), v.X_BS);
  }
  estimator.initialize();
  const View rest = view(0.0099, 0.0);
  PolarContour polar = sample_polar(rest.section, 90);
  const std::vector<Eigen::Vector3d> before = estimator.normals(polar, rest.X_BS);
  // The probe at rest sees points displaced by noise only: the gated fit does not move.
  for (int k = 0; k < 100; ++k) {
    PolarContour noisy = polar;
    for (auto& s : noisy.samples) s.point += 2e-4 * ((k * 7919 + 13) % 17 - 8) / 8.0 * s.outward;
    estimator.update(noisy, rest.X_BS);
  }
  const std::vector<Eigen::Vector3d> after = estimator.normals(polar, rest.X_BS);
  // Bit-identical normals (acos resolves angles only down to ~1e-8 rad near 1).
  for (int i = 0; i < 90; ++i) EXPECT_EQ(before[i], after[i]);
}

TEST(NormalEstimator, WithoutRecursionTheLearnedEstimateIsKeptWhileARecursiveOneMoves) {
  // The same learning sweep, then images from a displaced surface (what the odometry of a moving
  // organ shows): the recursive fit follows them, the frozen one keeps the learned normals.
  NormalEstimatorSettings recursive, frozen;
  frozen.recursive = false;
  NormalEstimator a(90, recursive), b(90, frozen);
  for (int k = 0; k < 60; ++k) {
    const View v = view(0.004 + 1e-4 * k, 0.0);
    a.observe(sample_polar(v.section, 90), v.X_BS);
    b.observe(sample_polar(v.section, 90), v.X_BS);
  }
  a.initialize(), b.initialize();
  const View rest = view(0.0099, 0.0);
  const PolarContour polar = sample_polar(rest.section, 90);
  const std::vector<Eigen::Vector3d> learned = b.normals(polar, rest.X_BS);
  for (int k = 0; k < 40; ++k) {
    // The organ 3 mm further along z than the odometry says, the probe moving out of plane.
    View v = view(0.0099 + 2e-4 * k, 0.0);
    v.X_BS.translation().z() -= 0.003;
    a.update(sample_polar(v.section, 90), v.X_BS);
    b.update(sample_polar(v.section, 90), v.X_BS);
  }
  const std::vector<Eigen::Vector3d> kept = b.normals(polar, rest.X_BS), moved = a.normals(polar, rest.X_BS);
  double largest_move = 0;
  for (int i = 0; i < 90; ++i) {
    EXPECT_EQ(learned[i], kept[i]);
    if (learned[i].squaredNorm() > 0) largest_move = std::max(largest_move, normal_angle(learned[i], moved[i]));
  }
  EXPECT_GT(largest_move, 1e-3);  // the recursive fit did take the displaced points
}

}  // namespace
}  // namespace usvs::servo
