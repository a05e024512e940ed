#include "servo/observability.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <numbers>
#include <random>

#include "servo/measurement.h"

namespace usvs::servo {
namespace {

constexpr double kRadius = 0.02;  // sphere of radius 2 cm centred at the object origin
constexpr double kRho = 0.02;     // rotation length

FeatureMask sphere_features() {
  FeatureMask m;
  m.set(kXg), m.set(kYg), m.set(kSqrtA);
  return m;
}

// The exact cut of the sphere by the image plane (probe z = 0) of the probe pose X_OS, as a
// finely sampled circle whose normals are the sphere's radial ones (probe frame).
Section sphere_section(const Eigen::Isometry3d& X_OS) {
  const Eigen::Vector3d c = X_OS.inverse() * Eigen::Vector3d::Zero();  // centre in the probe frame
  const double r = std::sqrt(kRadius * kRadius - c.z() * c.z());
  Contour contour;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const double g = 2 * std::numbers::pi * k / n;
    contour.points.emplace_back(c.x() + r * std::cos(g), c.y() + r * std::sin(g));
  }
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d mid = 0.5 * (contour.points[k] + contour.points[(k + 1) % n]);
    contour.normals.push_back(Eigen::Vector3d(mid.x(), mid.y(), 0) - c);
  }
  return section_of(contour);
}

// The scene of scenario D: the plane 8 mm from the centre, tilted.
Eigen::Isometry3d sphere_target() {
  return pose_from_vector((Vector6d() << 0.001, -0.002, 0.008, 0.2, -0.1, 0.05).finished());
}

Vector6d unit_twist(std::mt19937_64& rng, double translation, double rotation) {
  std::normal_distribution<double> n;
  Eigen::Vector3d v(n(rng), n(rng), n(rng)), w(n(rng), n(rng), n(rng));
  return (Vector6d() << translation * v.normalized(), rotation * w.normalized()).finished();
}

// A 6 x 6 matrix of standard normal entries (full rank with probability 1).
Matrix6d random_matrix(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  Matrix6d L;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) L(i, j) = n(rng);
  return L;
}

TEST(Observability, FullRankMatrixProjectsOntoEverything) {
  std::mt19937_64 rng(3);
  const Matrix6d L = random_matrix(rng);
  const Observability o = observability(L, FeatureMask(kAllFeatures), kRho);
  EXPECT_EQ(o.rank, 6);
  EXPECT_TRUE(o.pose_observable());
  const Vector6d xi = unit_twist(rng, 0.003, 0.05);
  const ObservableError e = observable_part(o, xi);
  EXPECT_NEAR((e.twist - xi).norm(), 0, 1e-12);
  EXPECT_NEAR(e.position, xi.head<3>().norm(), 1e-14);
}

TEST(Observability, RankDoesNotDependOnTheFeaturesUnits) {
  // Rows of very different lengths (phi1, phi2 of a near-circular section are hundreds): the rank
  // is that of the row directions. Scaling one row by 1e7 keeps rank 6.
  std::mt19937_64 rng(4);
  const Matrix6d L = random_matrix(rng);
  Matrix6d long_row = L;
  long_row.row(kPhi2) *= 1e7;
  EXPECT_EQ(observability(long_row, FeatureMask(kAllFeatures), kRho).rank, 6);
  // Two rows along one direction: rank 5 however long either is.
  Matrix6d dependent = L;
  dependent.row(kPhi1) = 300 * dependent.row(kXg);
  const Observability o = observability(dependent, FeatureMask(kAllFeatures), kRho);
  EXPECT_EQ(o.rank, 5);
  EXPECT_NEAR((o.projector * o.projector - o.projector).norm(), 0, 1e-12);  // a projector
}

TEST(Observability, RankCountsTheDrivingFeatures) {
  const SectionMeasurement m = measure_section(sphere_section(sphere_target()));
  EXPECT_EQ(observability(m.L, sphere_features(), kRho).rank, 3);
  FeatureMask two;
  two.set(kXg), two.set(kSqrtA);
  EXPECT_EQ(observability(m.L, two, kRho).rank, 2);
  EXPECT_FALSE(observability(m.L, sphere_features(), kRho).pose_observable());
}

TEST(Observability, RotationsAboutTheSphereCentreAreInvisible) {
  // Any rotation about the centre leaves the sphere, and so the image, as it was: its observable
  // error is zero, however large, while its full error is not.
  const Eigen::Isometry3d target = sphere_target();
  const Observability o = observability(measure_section(sphere_section(target)).L, sphere_features(), kRho);
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector6d w = unit_twist(rng, 0, 0.3);  // up to ~17 degrees
    const Eigen::Isometry3d about_centre(Eigen::AngleAxisd(w.tail<3>().norm(), w.tail<3>().normalized()));
    const Eigen::Isometry3d reached = about_centre * target;  // rotates the probe about the object origin
    const ObservableError e = observable_pose_error(o, reached, target);
    const Vector6d full = twist_log(target.inverse() * reached);
    EXPECT_GT(full.tail<3>().norm(), 0.01);
    EXPECT_LT(e.position, 1e-6 * kRadius) << trial;
    EXPECT_LT(e.rotation * kRho, 1e-6 * kRadius) << trial;
  }
}

TEST(Observability, ProjectionMatchesABruteForceJacobianOnTheSphere) {
  // The row space of L(s*) against that of the features' Jacobian by central differences of the
  // exact cut: the same projection of any twist.
  const Eigen::Isometry3d target = sphere_target();
  const FeatureMask mask = sphere_features();
  const Observability o = observability(measure_section(sphere_section(target)).L, mask, kRho);
  Eigen::Matrix<double, 3, 6> J;
  const int rows[3] = {kXg, kYg, kSqrtA};
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    Vector6d xi = Vector6d::Zero();
    xi[j] = h;
    const FeatureVector plus = measure_section(sphere_section(target * twist_exp(xi, 1))).features.s;
    const FeatureVector minus = measure_section(sphere_section(target * twist_exp(-xi, 1))).features.s;
    for (int i = 0; i < 3; ++i) J(i, j) = (plus[rows[i]] - minus[rows[i]]) / (2 * h);
  }
  J.rightCols<3>() /= kRho;
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 6>> svd(J, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 6, 3> V = svd.matrixV().leftCols<3>();
  const Matrix6d brute = V * V.transpose();
  EXPECT_LT((brute - o.projector).norm(), 1e-5);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector6d xi = unit_twist(rng, 0.002, 0.04);
    Vector6d scaled = xi;
    scaled.tail<3>() *= kRho;
    Vector6d expected = brute * scaled;
    expected.tail<3>() /= kRho;
    const ObservableError e = observable_part(o, xi);
    EXPECT_NEAR(e.position, expected.head<3>().norm(), 1e-8);
    EXPECT_NEAR(e.rotation, expected.tail<3>().norm(), 1e-6);
  }
}

TEST(Observability, SphereErrorIsTheComplementOfRotationsAboutTheCentre) {
  // Closed form: the sphere's image is blind exactly to the rotations about its centre c, the
  // twists (c x w, w); in scaled coordinates N = [[c]x; rho I]. The observable part of any twist
  // is its residual after least squares on N.
  const Eigen::Isometry3d target = sphere_target();
  const Observability o = observability(measure_section(sphere_section(target)).L, sphere_features(), kRho);
  const Eigen::Vector3d c = target.inverse() * Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 3> N;
  N.topRows<3>() << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
  N.bottomRows<3>() = kRho * Eigen::Matrix3d::Identity();
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector6d xi = unit_twist(rng, 0.003, 0.05);
    Vector6d scaled = xi;
    scaled.tail<3>() *= kRho;
    Vector6d residual = scaled - N * (N.transpose() * N).ldlt().solve(N.transpose() * scaled);
    residual.tail<3>() /= kRho;
    const ObservableError e = observable_part(o, xi);
    EXPECT_NEAR(e.position, residual.head<3>().norm(), 1e-8) << trial;
    EXPECT_NEAR(e.rotation, residual.tail<3>().norm(), 1e-6) << trial;
  }
}

}  // namespace
}  // namespace usvs::servo
