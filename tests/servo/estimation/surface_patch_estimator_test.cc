#include "servo/estimation/surface_patch_estimator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "servo/estimation/normal_estimator.h"
#include "servo/se3.h"

namespace usvs::servo {
namespace {

constexpr double kDeg = 180.0 / M_PI;

// The ellipsoid sum (p_i / a_i)^2 = 1 in {B}, cut by the image plane of probe pose X_BS: an
// ellipse, sampled counter-clockwise on `n` rays from its centre, in the probe frame. Solving
// (o + E (c + t u))^T D (o + E (c + t u)) = 1 with c the centre (no term linear in t there).
Contour ellipsoid_section(const Eigen::Vector3d& axes, const Eigen::Isometry3d& X_BS, int n) {
  const Eigen::Matrix3d D = axes.cwiseInverse().cwiseAbs2().asDiagonal();
  const Eigen::Matrix<double, 3, 2> E = X_BS.linear().leftCols<2>();
  const Eigen::Vector3d o = X_BS.translation();
  const Eigen::Matrix2d M = E.transpose() * D * E;
  const Eigen::Vector2d c = -M.ldlt().solve(E.transpose() * D * o);
  const Eigen::Vector3d centre = o + E * c;
  const double q0 = centre.dot(D * centre);
  Contour contour;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d u(std::cos(2 * M_PI * k / n), std::sin(2 * M_PI * k / n));
    contour.points.push_back(c + std::sqrt((1 - q0) / u.dot(M * u)) * u);
  }
  contour.normals.assign(n, Eigen::Vector3d::Zero());
  return contour;
}

// The ellipsoid's normal at image point p of the plane X_BS, in the probe frame.
Eigen::Vector3d ellipsoid_normal(const Eigen::Vector3d& axes, const Eigen::Isometry3d& X_BS, const Eigen::Vector2d& p) {
  const Eigen::Vector3d P = X_BS * Eigen::Vector3d(p.x(), p.y(), 0);
  return X_BS.linear().transpose() * P.cwiseQuotient(axes.cwiseAbs2());
}

// Angles (degrees) between the estimated normal at each segment of the plane X_BS's section and
// the ellipsoid's there.
std::vector<double> segment_errors_deg(const SurfacePatchEstimator& estimator, const Eigen::Vector3d& axes,
                                       const Eigen::Isometry3d& X_BS) {
  const Section section = estimator.with_normals(section_of(ellipsoid_section(axes, X_BS, 360)), X_BS);
  std::vector<double> errors;
  const Contour& c = section[0];
  for (size_t k = 0; k < c.points.size(); ++k) {
    const Eigen::Vector2d mid = 0.5 * (c.points[k] + c.points[(k + 1) % c.points.size()]);
    errors.push_back(kDeg * normal_angle(c.normals[k], ellipsoid_normal(axes, X_BS, mid)));
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

// A move-away: the probe's poses X* exp(k dt V), k = 0 .. images - 1.
std::vector<Eigen::Isometry3d> sweep(const Eigen::Isometry3d& X_start, const Vector6d& V, int images) {
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < images; ++k) poses.push_back(X_start * twist_exp(V, 0.04 * k));
  return poses;
}

const Eigen::Vector3d kAxes(0.03, 0.02, 0.015);

Eigen::Isometry3d tilted_plane();

// Teaches `estimator` the ellipsoid's sections along a sweep from the tilted plane; its poses.
std::vector<Eigen::Isometry3d> learn_sweep(SurfacePatchEstimator& estimator, const Vector6d& V, int images) {
  const std::vector<Eigen::Isometry3d> poses = sweep(tilted_plane(), V, images);
  for (const Eigen::Isometry3d& X : poses) estimator.add(section_of(ellipsoid_section(kAxes, X, 360)), X);
  return poses;
}

Eigen::Isometry3d tilted_plane() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.002, -0.003, 0.004);
  return X;
}

// A sweep that turns and translates the plane (the move-away of the model-free scenes, 2.5 times
// faster): the normals at an image inside the swept band match the ellipsoid's, although no
// point is followed from image to image.
TEST(SurfacePatchEstimator, RecoversTheNormalsOfAnEllipsoidFromATurningSweep) {
  SurfacePatchEstimator estimator;
  Vector6d V;
  V << 0.00125, -0.00125, 0.0025, 0.025, -0.025, 0.0125;
  const std::vector<Eigen::Isometry3d> poses = learn_sweep(estimator, V, 100);
  const std::vector<double> errors = segment_errors_deg(estimator, kAxes, poses[50]);
  EXPECT_LT(errors[errors.size() / 2], 0.3);
  EXPECT_LT(errors[errors.size() * 95 / 100], 1.5);
}

// At the sweep's last image every stored point is on one side of the plane: the quadratic terms
// take the curvature, and the slope stays right.
TEST(SurfacePatchEstimator, KeepsTheNormalsAtTheEdgeOfTheSweptBand) {
  SurfacePatchEstimator estimator;
  Vector6d V;
  V << 0, 0, 0.0025, 0, 0, 0;  // 10 mm out of plane over 100 images
  const std::vector<Eigen::Isometry3d> poses = learn_sweep(estimator, V, 100);
  const std::vector<double> errors = segment_errors_deg(estimator, kAxes, poses.back());
  EXPECT_LT(errors[errors.size() / 2], 0.5);
  EXPECT_LT(errors[errors.size() * 95 / 100], 2.0);
}

// A fine contour (a CT mesh's section: 3600 segments of about 0.04 mm) takes its slope from fits a quarter
// radius apart, interpolated between them; each segment's normal stays orthogonal to the segment
// and as close to the ellipsoid's as the fits are.
TEST(SurfacePatchEstimator, InterpolatesTheSlopeAlongAFineContour) {
  SurfacePatchEstimator estimator;
  Vector6d V;
  V << 0.00125, -0.00125, 0.0025, 0.025, -0.025, 0.0125;
  const std::vector<Eigen::Isometry3d> poses = learn_sweep(estimator, V, 100);
  const Contour fine = ellipsoid_section(kAxes, poses[50], 3600);
  const Section section = estimator.with_normals(section_of(fine), poses[50]);
  std::vector<double> errors;
  for (size_t k = 0; k < fine.points.size(); ++k) {
    const Eigen::Vector2d a = fine.points[k], b = fine.points[(k + 1) % fine.points.size()];
    const Eigen::Vector3d& n = section[0].normals[k];
    EXPECT_NEAR(n.head<2>().dot((b - a).normalized()), 0, 1e-9);
    errors.push_back(kDeg * normal_angle(n, ellipsoid_normal(kAxes, poses[50], 0.5 * (a + b))));
  }
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.3);
  EXPECT_LT(errors[errors.size() * 95 / 100], 1.5);
}

// One image shows nothing out of its plane: the slope is unknown and the normal is the in-plane
// one, orthogonal to the contour and to the plane's normal.
TEST(SurfacePatchEstimator, GivesTheInPlaneNormalWithoutPointsOffThePlane) {
  SurfacePatchEstimator estimator;
  const Eigen::Isometry3d X = tilted_plane();
  const Contour contour = ellipsoid_section(kAxes, X, 360);
  estimator.add(section_of(contour), X);
  const Section section = estimator.with_normals(section_of(contour), X);
  for (size_t k = 0; k < contour.points.size(); ++k) {
    const Eigen::Vector2d d = contour.points[(k + 1) % contour.points.size()] - contour.points[k];
    const Eigen::Vector3d& n = section[0].normals[k];
    EXPECT_NEAR(n.z(), 0, 1e-12);
    EXPECT_NEAR(n.head<2>().dot(d.normalized()), 0, 1e-12);
    EXPECT_NEAR(n.norm(), 1, 1e-12);
  }
}

// A section clipped to the view: its border segments keep the normals they came with (zero), every
// other segment gets one orthogonal to it, a zero-length segment (a vertex on the plane, repeated)
// included, whose direction is its neighbour's.
TEST(SurfacePatchEstimator, GivesEverySurfaceSegmentANormalAndKeepsTheBorders) {
  SurfacePatchEstimator estimator;
  Vector6d V;
  V << 0, 0, 0.0025, 0, 0, 0;
  const std::vector<Eigen::Isometry3d> poses = learn_sweep(estimator, V, 40);
  Contour clipped = ellipsoid_section(kAxes, poses[20], 360);
  clipped.points.insert(clipped.points.begin() + 100, clipped.points[100]);  // segment 100 has no length
  const size_t n = clipped.points.size();
  clipped.normals.assign(n, Eigen::Vector3d::Zero());
  clipped.on_border.assign(n, 0);
  for (size_t k = 200; k < 230; ++k) clipped.on_border[k] = 1;
  const Section section = estimator.with_normals(section_of(clipped), poses[20]);
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d& normal = section[0].normals[k];
    if (clipped.on_border[k]) {
      EXPECT_EQ(normal.squaredNorm(), 0) << k;
      continue;
    }
    EXPECT_NEAR(normal.norm(), 1, 1e-12) << k;
    EXPECT_GT(normal.head<2>().norm(), 0.5) << k;  // not tangent to the image
    if (k == 100) continue;
    const Eigen::Vector2d d = (clipped.points[(k + 1) % n] - clipped.points[k]).normalized();
    EXPECT_NEAR(normal.head<2>().dot(d), 0, 1e-12) << k;
  }
  EXPECT_LT((section[0].normals[100] - section[0].normals[99]).norm(), 0.05);
}

// One point per voxel of the spacing: the same image twice adds nothing and leaves the revision;
// a new image does.
TEST(SurfacePatchEstimator, StoresEachPointOnceAndCountsItsRevisions) {
  SurfacePatchEstimator estimator;
  const Eigen::Isometry3d X = tilted_plane();
  const Section section = section_of(ellipsoid_section(kAxes, X, 360));
  const int first = estimator.add(section, X);
  EXPECT_GT(first, 100);
  EXPECT_LE(first, 360);
  const std::uint64_t revision = estimator.revision();
  EXPECT_EQ(estimator.add(section, X), 0);
  EXPECT_EQ(estimator.revision(), revision);
  const Eigen::Isometry3d moved = X * twist_exp((Vector6d() << 0, 0, 0.001, 0, 0, 0).finished(), 1.0);
  const int second = estimator.add(section_of(ellipsoid_section(kAxes, moved, 360)), moved);
  EXPECT_GT(second, 100);
  EXPECT_GT(estimator.revision(), revision);
  EXPECT_EQ(estimator.size(), static_cast<std::size_t>(first + second));
}

// A clipped section's border is the view's, not the object's: a vertex between two border
// segments is not a surface point.
TEST(SurfacePatchEstimator, StoresNoPointOfTheViewsBorder) {
  Contour square;
  square.points = {{0, 0}, {0.01, 0}, {0.01, 0.01}, {0, 0.01}};
  square.normals.assign(4, Eigen::Vector3d::Zero());
  square.on_border = {1, 1, 0, 1};  // segments 0, 1 and 3 on the border; 2 from (0.01, 0.01) to (0, 0.01)
  SurfacePatchEstimator estimator;
  // Vertex 0 joins segments 3 and 0 (both border), vertex 1 joins 0 and 1 (both border): 2 and 3 remain.
  EXPECT_EQ(estimator.add(section_of(square), Eigen::Isometry3d::Identity()), 2);
}

}  // namespace
}  // namespace usvs::servo
