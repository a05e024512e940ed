#include "servo/observability.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "servo/control_law.h"
#include "servo/measurement.h"
#include "servo/moments.h"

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

// Any stack of rows: the six-row form's rank and projector from its selected rows alone, and a
// second plane's rows that see what the first does not make the pose observable.
TEST(Observability, StackedRowsAgreeWithTheSixRowFormAndAddWhatTheyObserve) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0, 1);
  Matrix6d L;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) L(r, c) = normal(rng);
  FeatureMask mask;
  mask.set();
  mask[kPhi1] = false;  // five rows: rank 5
  const Observability six = observability(L, mask, 0.02);
  Eigen::MatrixXd rows(5, 6);
  for (int k = 0, r = 0; k < 6; ++k)
    if (mask[k]) rows.row(r++) = L.row(k);
  const Observability stacked = observability_of_rows(rows, 0.02);
  EXPECT_EQ(six.rank, 5);
  EXPECT_EQ(stacked.rank, 5);
  EXPECT_LT((six.projector - stacked.projector).norm(), 1e-12);
  EXPECT_FALSE(stacked.pose_observable());
  // A second plane's five rows: its L is another section's, moved into the probe's twist.
  Matrix6d L2;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) L2(r, c) = normal(rng);
  Eigen::MatrixXd both(10, 6);
  both.topRows(5) = rows;
  for (int k = 0, r = 5; k < 6; ++k)
    if (mask[k]) both.row(r++) = L2.row(k);
  const Observability two = observability_of_rows(both, 0.02);
  EXPECT_EQ(two.rank, 6);
  EXPECT_TRUE(two.pose_observable());
  EXPECT_LT((two.projector - Matrix6d::Identity()).norm(), 1e-9);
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

// A closed polygon of n vertices r(g) = R (1 + sum of the harmonics) around c (normals unused).
Section polar_shape(const Eigen::Vector2d& c, double R, double a2, double a3, double b1, int n) {
  Contour contour;
  for (int k = 0; k < n; ++k) {
    const double g = 2 * std::numbers::pi * k / n;
    const double r = R * (1 + a2 * std::cos(2 * g) + a3 * std::cos(3 * g) + b1 * std::sin(g));
    contour.points.push_back(c + r * Eigen::Vector2d(std::cos(g), std::sin(g)));
    contour.normals.emplace_back(0, 0, 1);
  }
  return section_of(contour);
}

// The measurement of `section` with its L replaced (the polygons carry no surface normals; any L
// tests the propagation) and, with redundant rows, their L too.
SectionMeasurement measured_with(const Section& section, ShapeInvariants invariants, const Matrix6d& L,
                                 const RedundantInteraction* L_redundant = nullptr) {
  SectionMeasurement m = measure_section(section, invariants, L_redundant != nullptr);
  m.L = L;
  if (L_redundant) m.L_redundant = *L_redundant;
  return m;
}

TEST(ContourErrorEffect, CircleHasTheClosedFormFeatureVariances) {
  // A circle of radius R: dm00 = closed integral of delta dl, so Var(m00) = sigma^2 l 2 pi R and
  // Var(sqrt_a) = Var(m00) / (4 m00) = sigma^2 l / (2 R); dxg = dm10 / m00 about the centre, so
  // Var(xg) = sigma^2 l (pi R^3) / (pi R^2)^2 = sigma^2 l / (pi R), the same for yg, and
  // Cov(xg, yg) = 0. With L = I the twist is the features in order: xg, yg as vx, vy and sqrt_a
  // as wx (the unselected alpha, phi1, phi2 give vz, wy, wz nothing).
  const double R = 0.015, sigma = 1e-4, l = 1e-3;
  const Section circle = polar_shape({0.003, 0.05}, R, 0, 0, 0, 4000);
  const SectionMeasurement truth = measured_with(circle, ShapeInvariants::paper, Matrix6d::Identity());
  const ContourErrorEffect e = contour_error_effect(circle, truth, sphere_features(), sigma, l);
  ASSERT_TRUE(e.defined);
  EXPECT_NEAR(e.feature_covariance(kSqrtA, kSqrtA), sigma * sigma * l / (2 * R), 1e-4 * sigma * sigma * l / R);
  EXPECT_NEAR(e.feature_covariance(kXg, kXg), sigma * sigma * l / (std::numbers::pi * R), 1e-4 * sigma * sigma * l / R);
  EXPECT_NEAR(e.feature_covariance(kYg, kYg), sigma * sigma * l / (std::numbers::pi * R), 1e-4 * sigma * sigma * l / R);
  EXPECT_NEAR(e.feature_covariance(kXg, kYg), 0, 1e-6 * sigma * sigma * l / R);
  EXPECT_NEAR(e.spread.position, sigma * std::sqrt(2 * l / (std::numbers::pi * R)), 1e-4 * sigma);
  EXPECT_NEAR(e.spread.rotation, sigma * std::sqrt(l / (2 * R)), 1e-4 * sigma);
  // The circle's paper phi1 is undefined (I2 = 0): no effect is claimed.
  EXPECT_FALSE(contour_error_effect(circle, truth, FeatureMask(kAllFeatures), sigma, l).defined);
}

TEST(ContourErrorEffect, MatchesMonteCarloOfAPerturbedContour) {
  // Every vertex of a lopsided shape moved along its normal by a displacement drawn per piece of
  // `l` of arc (independent N(0, sigma^2) between pieces): the sample covariance of the exact
  // features of the moved polygons, of the twists L^-1 ds, and of the redundant law's
  // equilibrium -(W [L; L_r])^+ W [ds; ds_r], against the prediction. 4000 draws: a sample
  // variance's standard error is sqrt(2 / 4000) = 2.2 % (of an RMS, half that); the tolerances
  // are 3.6 and 4.5 of them, and a factor sqrt(2) anywhere fails.
  const double sigma = 2e-5, l = 1e-3;
  const Section shape = polar_shape({0.004, 0.055}, 0.014, 0.25, 0.08, 0.05, 3000);
  const std::vector<Eigen::Vector2d>& p = shape[0].points;
  const int n = static_cast<int>(p.size());
  std::vector<Eigen::Vector2d> normal(n);
  std::vector<int> piece(n);
  double arc = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d t = p[(k + 1) % n] - p[(k + n - 1) % n];
    normal[k] = Eigen::Vector2d(t.y(), -t.x()).normalized();  // outward for a counter-clockwise contour
    piece[k] = static_cast<int>(arc / l);
    arc += (p[(k + 1) % n] - p[k]).norm();
  }
  const int pieces = piece[n - 1] + 1;
  std::mt19937_64 rng(17);
  Matrix6d L = Matrix6d::Identity();  // any invertible L: the pose part is L^-1 ds
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) L(r, c) += 0.3 * gauss(rng);
  const FeatureMask all(kAllFeatures);
  const ContourErrorEffect e =
      contour_error_effect(shape, measured_with(shape, ShapeInvariants::bounded, L), all, sigma, l);
  ASSERT_TRUE(e.defined);
  // The redundant law: two of the three invariants, random rows, uneven weights.
  RedundantRows redundant;
  redundant.mask.set(0), redundant.mask.set(2);
  for (int r = 0; r < kRedundantCount; ++r)
    for (int c = 0; c < 6; ++c) redundant.L(r, c) = 0.5 * gauss(rng);
  redundant.feature_weights << 2, 1, 0.5, 3, 1, 1.5;
  redundant.weights << 40, 7, 25;
  const ContourErrorEffect er = contour_error_effect(
      shape, measured_with(shape, ShapeInvariants::bounded, L, &redundant.L), all, sigma, l, &redundant);
  ASSERT_TRUE(er.defined);
  Eigen::Matrix<double, 9, 6> stacked = Eigen::Matrix<double, 9, 6>::Zero();
  Eigen::Matrix<double, 9, 1> w = Eigen::Matrix<double, 9, 1>::Zero();
  stacked.topRows<6>() = L, w.head<6>() = redundant.feature_weights;
  for (int k = 0; k < kRedundantCount; ++k)
    if (redundant.mask[k]) stacked.row(6 + k) = redundant.L.row(k), w[6 + k] = redundant.weights[k];
  const Eigen::Matrix<double, 9, 6> A = w.asDiagonal() * stacked;
  const Moments m0 = compute_moments(shape);
  const FeatureVector s0 = compute_features(m0, ShapeInvariants::bounded).s;
  const RedundantVector r0 = compute_redundant_features(m0).s;
  Matrix6d redundant_cov = Matrix6d::Zero();
  const int draws = 4000;
  Matrix6d feature_cov = Matrix6d::Zero(), pose_cov = Matrix6d::Zero();
  std::vector<double> delta(pieces);
  for (int d = 0; d < draws; ++d) {
    for (double& x : delta) x = sigma * gauss(rng);
    Section moved = shape;
    for (int k = 0; k < n; ++k) moved[0].points[k] += delta[piece[k]] * normal[k];
    const Moments m = compute_moments(moved);
    const FeatureVector ds = feature_error(compute_features(m, ShapeInvariants::bounded).s, s0);
    const Vector6d xi = L.lu().solve(ds);
    feature_cov += ds * ds.transpose() / draws;
    pose_cov += xi * xi.transpose() / draws;
    Eigen::Matrix<double, 9, 1> b;
    b << ds, compute_redundant_features(m).s - r0;
    const Vector6d xi_r = (A.transpose() * A).ldlt().solve(A.transpose() * w.asDiagonal() * b);
    redundant_cov += xi_r * xi_r.transpose() / draws;
  }
  for (int k = 0; k < kFeatureCount; ++k)
    EXPECT_NEAR(feature_cov(k, k) / e.feature_covariance(k, k), 1.0, 0.08) << kFeatureNames[k];
  std::printf("Monte Carlo over predicted: position %.3f, rotation %.3f, redundant law %.3f, %.3f, variances",
              pose_spread(pose_cov).position / e.spread.position, pose_spread(pose_cov).rotation / e.spread.rotation,
              pose_spread(redundant_cov).position / er.spread.position,
              pose_spread(redundant_cov).rotation / er.spread.rotation);
  for (int k = 0; k < kFeatureCount; ++k)
    std::printf(" %s %.3f", kFeatureNames[k], feature_cov(k, k) / e.feature_covariance(k, k));
  std::printf("\n");
  EXPECT_NEAR(pose_spread(pose_cov).position / e.spread.position, 1.0, 0.05);
  EXPECT_NEAR(pose_spread(pose_cov).rotation / e.spread.rotation, 1.0, 0.05);
  EXPECT_NEAR(pose_spread(redundant_cov).position / er.spread.position, 1.0, 0.05);
  EXPECT_NEAR(pose_spread(redundant_cov).rotation / er.spread.rotation, 1.0, 0.05);
  // The redundant rows change the answer (else the comparison above would not test them).
  EXPECT_GT(std::abs(er.spread.position / e.spread.position - 1), 0.1);
  // Linear in sigma^2 l.
  const ContourErrorEffect doubled =
      contour_error_effect(shape, measured_with(shape, ShapeInvariants::bounded, L), all, 2 * sigma, 2 * l);
  EXPECT_NEAR(doubled.spread.position / e.spread.position, std::sqrt(8.0), 1e-9);
}

TEST(ContourErrorEffect, EquilibriumCovarianceIsTheLawsMinimumNormInverse) {
  // Three and five of the six features: L^+ C L^+T with the control law's own minimum-norm
  // inverse, column by column (minimum_norm_solution, control_law.h); the unselected features'
  // errors move nothing.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Matrix6d L, B;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) L(r, c) = gauss(rng), B(r, c) = gauss(rng);
  const Matrix6d C = B * B.transpose();
  for (const unsigned long bits : {0b001011ul, 0b011111ul}) {
    const FeatureMask mask(bits);
    Matrix6d L_pinv;
    for (int k = 0; k < kFeatureCount; ++k) L_pinv.col(k) = minimum_norm_solution(L, mask, FeatureVector::Unit(k));
    const Matrix6d expected = L_pinv * C * L_pinv.transpose();
    EXPECT_LT((equilibrium_pose_covariance(L, mask, C) - expected).norm(), 1e-9 * expected.norm()) << bits;
    Matrix6d only_unselected = Matrix6d::Zero();
    for (int k = 0; k < kFeatureCount; ++k)
      if (!mask[k]) only_unselected(k, k) = 1;
    EXPECT_LT(equilibrium_pose_covariance(L, mask, only_unselected).norm(), 1e-12) << bits;
  }
}

}  // namespace
}  // namespace usvs::servo
