#include "sim/mesh/mesh_shapes.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "sim/core/input_error.h"
#include "sim/mesh/mesh_io.h"

namespace usvs::sim {
namespace {

double ellipsoid_volume(double a, double b, double c) {
  return 4.0 / 3.0 * std::numbers::pi * a * b * c;
}

double max_ellipsoid_residual(const TriangleMesh& mesh, double a, double b, double c) {
  double worst = 0;
  for (const auto& v : mesh.vertices) {
    const double level = std::pow(v.x() / a, 2) + std::pow(v.y() / b, 2) + std::pow(v.z() / c, 2);
    worst = std::max(worst, std::abs(level - 1.0));
  }
  return worst;
}

TEST(MeshShapes, IcosphereHasTwentyTimesFourToTheSubdivisionsFaces) {
  for (int s = 0; s <= 5; ++s) {
    const TriangleMesh mesh = make_ellipsoid(0.01, 0.02, 0.03, s);
    EXPECT_EQ(mesh.faces.size(), static_cast<std::size_t>(20 * std::pow(4, s))) << "s = " << s;
    EXPECT_EQ(mesh.vertices.size(), static_cast<std::size_t>(10 * std::pow(4, s) + 2));
    EXPECT_TRUE(check_manifold(mesh).closed_manifold()) << check_manifold(mesh).describe();
    EXPECT_GT(signed_volume(mesh), 0);
    EXPECT_LT(max_ellipsoid_residual(mesh, 0.01, 0.02, 0.03), 1e-12);
  }
}

TEST(MeshShapes, EllipsoidVolumeConvergesToTheAnalyticValue) {
  const double a = 0.01, b = 0.025, c = 0.04;
  double previous_error = 1;
  for (int s = 1; s <= 5; ++s) {
    const double error =
        std::abs(signed_volume(make_ellipsoid(a, b, c, s)) / ellipsoid_volume(a, b, c) - 1);
    // An inscribed polyhedron's error falls like the squared edge length: ~4x per subdivision.
    EXPECT_LT(error, previous_error / 3) << "s = " << s;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-3);
}

TEST(MeshShapes, SphereVerticesLieAtTheRadius) {
  const TriangleMesh sphere = make_sphere(0.02, 3);
  for (const auto& v : sphere.vertices) EXPECT_NEAR(v.norm(), 0.02, 1e-15);
}

TEST(MeshShapes, EllipsoidWithFacesHitsTheTargetCountAndConverges) {
  const double a = 0.01, b = 0.025, c = 0.04;
  double previous_error = 1;
  for (int target : {5000, 50000, 500000}) {
    const TriangleMesh mesh = make_ellipsoid_with_faces(a, b, c, target);
    EXPECT_NEAR(static_cast<double>(mesh.faces.size()), target, 0.1 * target);
    const ManifoldReport report = check_manifold(mesh);
    EXPECT_TRUE(report.closed_manifold()) << target << ": " << report.describe();
    EXPECT_LT(max_ellipsoid_residual(mesh, a, b, c), 1e-12);
    const double error = std::abs(signed_volume(mesh) / ellipsoid_volume(a, b, c) - 1);
    EXPECT_LT(error, previous_error / 5) << target;
    previous_error = error;
  }
}

TEST(MeshShapes, EllipticCylinderIsTheExactPrismOverTheInscribedPolygon) {
  const double a = 0.01, b = 0.025, length = 0.12;
  const int segments = 128, rings = 24;
  const TriangleMesh mesh = make_elliptic_cylinder(a, b, length, segments, rings);
  EXPECT_EQ(mesh.faces.size(), static_cast<std::size_t>(2 * segments * rings + 2 * segments));
  EXPECT_TRUE(check_manifold(mesh).closed_manifold()) << check_manifold(mesh).describe();
  const double polygon_area = a * b * segments / 2.0 * std::sin(2 * std::numbers::pi / segments);
  EXPECT_NEAR(signed_volume(mesh), polygon_area * length, 1e-12 * polygon_area * length);
  const SlicingMesh slicing(mesh, "cylinder");
  EXPECT_NEAR(slicing.lower().z(), -length / 2, 1e-15);
  EXPECT_NEAR(slicing.upper().z(), length / 2, 1e-15);
  EXPECT_NEAR(slicing.upper().x(), a, 1e-15);
  EXPECT_NEAR(slicing.upper().y(), b, 1e-15);
}

TEST(MeshShapes, KidneyIsAClosedManifoldOfKidneySize) {
  const SlicingMesh kidney(make_kidney(4), "kidney");
  const Eigen::Vector3d size = kidney.upper() - kidney.lower();
  EXPECT_NEAR(size.x(), 0.055, 0.003);
  EXPECT_NEAR(size.y(), 0.030, 0.003);
  EXPECT_NEAR(size.z(), 0.025, 0.003);
  // Close to the 21.5 cm^3 of the ellipsoid it is bent from (bend and twist keep volume, the taper
  // adds a little, the hilum dent takes some); a collapsed or inflated deformation falls outside.
  EXPECT_GT(kidney.volume(), 15e-6);
  EXPECT_LT(kidney.volume(), 23e-6);
}

TEST(MeshShapes, KidneyVolumeCentroidIsTheOrigin) {
  const TriangleMesh kidney = make_kidney(4);
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (const auto& [i, j, k] : kidney.faces) {
    const auto &a = kidney.vertices[i], &b = kidney.vertices[j], &c = kidney.vertices[k];
    weighted += a.dot(b.cross(c)) / 6.0 * (a + b + c) / 4.0;
  }
  EXPECT_LT((weighted / signed_volume(kidney)).norm(), 1e-12);
}

// Every face facing away from the centroid means every ray from it leaves the surface once: the
// surface is star-shaped about the centroid and cannot intersect itself.
TEST(MeshShapes, KidneyIsStarShapedAboutItsCentroid) {
  const SlicingMesh kidney(make_kidney(5), "kidney");
  for (int f = 0; f < kidney.face_count(); ++f) {
    const auto& face = kidney.faces()[f];
    const Eigen::Vector3d centre =
        (kidney.vertices()[face[0]] + kidney.vertices()[face[1]] + kidney.vertices()[face[2]]) / 3;
    ASSERT_GT(centre.dot(kidney.face_normal(f)), 0.005) << "face " << f;
  }
}

TEST(MeshShapes, KidneyIsSmooth) {
  for (int s : {4, 5}) {
    const SlicingMesh kidney(make_kidney(s), "kidney");
    double worst_angle = 0;
    for (int f = 0; f < kidney.face_count(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const double cosine = kidney.face_normal(f).dot(kidney.face_normal(kidney.neighbor(f, k)));
        worst_angle = std::max(worst_angle, std::acos(std::clamp(cosine, -1.0, 1.0)));
      }
    }
    // About as smooth as the plain ellipsoid of the same resolution (11 degrees at s = 4).
    EXPECT_LT(worst_angle, (s == 4 ? 12.0 : 6.0) * std::numbers::pi / 180) << "s = " << s;
  }
}

// Distance from p to the triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  }
  const double denominator = 1 / (va + vb + vc);
  return (p - (a + ab * vb * denominator + ac * vc * denominator)).norm();
}

// For each principal plane of the solid through its centroid: the largest distance from a
// mirrored vertex to the original surface. Zero (to faceting) for a mirror-symmetric mesh.
Eigen::Vector3d mirror_distances(const TriangleMesh& mesh) {
  // Volume centroid and second moments from the tetrahedra (origin, face).
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& [i, j, k] : mesh.faces) {
    const auto &a = mesh.vertices[i], &b = mesh.vertices[j], &c = mesh.vertices[k];
    const double tetra = a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d sum = a + b + c;
    volume += tetra;
    first += tetra * sum / 4.0;
    second += tetra / 20.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  const Eigen::Vector3d centroid = first / volume;
  const Eigen::Matrix3d covariance = second / volume - centroid * centroid.transpose();
  const Eigen::Matrix3d axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvectors();

  Eigen::Vector3d distances;
  for (int plane = 0; plane < 3; ++plane) {
    const Eigen::Vector3d normal = axes.col(plane);
    double worst = 0;
    for (const auto& v : mesh.vertices) {
      const Eigen::Vector3d mirrored = v - 2 * (v - centroid).dot(normal) * normal;
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& [i, j, k] : mesh.faces) {
        nearest = std::min(nearest, distance_to_triangle(mirrored, mesh.vertices[i],
                                                         mesh.vertices[j], mesh.vertices[k]));
      }
      worst = std::max(worst, nearest);
    }
    distances[plane] = worst;
  }
  return distances;
}

TEST(MeshShapes, MirrorDistanceIsZeroForTheSymmetricEllipsoid) {
  EXPECT_LT(mirror_distances(make_ellipsoid(0.01, 0.025, 0.04, 3)).maxCoeff(), 1e-6);
}

TEST(MeshShapes, KidneyHasNoMirrorSymmetryPlane) {
  const Eigen::Vector3d distances = mirror_distances(make_kidney(4));
  for (int plane = 0; plane < 3; ++plane) {
    EXPECT_GT(distances[plane], 0.001) << "principal plane " << plane;
  }
}

TEST(MeshShapes, BundledShapesAreClosedManifoldsOfTheDocumentedSize) {
  EXPECT_EQ(bundled_shape_names(), (std::vector<std::string>{"ellipsoid", "cylinder", "sphere", "kidney"}));
  struct Expected {
    std::string name;
    std::size_t faces;
    double volume;
  };
  const double cylinder_area = 0.01 * 0.025 * 64 * std::sin(2 * std::numbers::pi / 128);
  for (const Expected& expected : {Expected{"ellipsoid", 5120, ellipsoid_volume(0.01, 0.025, 0.04)},
                                   Expected{"sphere", 5120, ellipsoid_volume(0.02, 0.02, 0.02)},
                                   Expected{"cylinder", 6400, cylinder_area * 0.12},
                                   Expected{"kidney", 20480, 20.55e-6}}) {
    const TriangleMesh mesh = make_bundled_shape(expected.name);
    EXPECT_EQ(mesh.faces.size(), expected.faces) << expected.name;
    const SlicingMesh slicing(mesh, expected.name);
    EXPECT_NEAR(slicing.volume(), expected.volume, 0.003 * expected.volume) << expected.name;
  }
}

TEST(MeshShapes, UnknownBundledShapeIsAnInputError) {
  try {
    make_bundled_shape("liver");
    FAIL() << "no error for an unknown shape";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              "<input>: shape = liver: expected one of: ellipsoid, cylinder, sphere, kidney");
  }
}

// The meshes/ files are what `usvs mesh` writes; they must stay in step with the generators.
TEST(MeshShapes, BundledFilesMatchTheGenerators) {
  for (const std::string& name : bundled_shape_names()) {
    const std::string path = std::string(USVS_SOURCE_DIR) + "/meshes/" + name + ".stl";
    const SlicingMesh from_file = load_slicing_mesh(path);
    const SlicingMesh generated(make_bundled_shape(name), name);
    EXPECT_EQ(from_file.face_count(), generated.face_count()) << name;
    EXPECT_NEAR(from_file.volume(), generated.volume(), 1e-5 * generated.volume()) << name;
    EXPECT_LT((from_file.lower() - generated.lower()).norm(), 1e-7) << name;
    EXPECT_LT((from_file.upper() - generated.upper()).norm(), 1e-7) << name;
  }
}

}  // namespace
}  // namespace usvs::sim
