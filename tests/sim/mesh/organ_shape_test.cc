#include "sim/mesh/organ_shape.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace usvs::sim {
namespace {

constexpr int kSeeds = 20;

struct Box {
  Eigen::Vector3d lower, upper;
  Eigen::Vector3d size() const { return upper - lower; }
  Eigen::Vector3d centre() const { return (upper + lower) / 2; }
};

Box bounding_box(const TriangleMesh& mesh) {
  Box box{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
          Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
  for (const auto& v : mesh.vertices) {
    box.lower = box.lower.cwiseMin(v);
    box.upper = box.upper.cwiseMax(v);
  }
  return box;
}

// Computed here from the tetrahedra (origin, face), independently of the generator's helper.
Eigen::Vector3d centroid_of_volume(const TriangleMesh& mesh) {
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  double volume = 0;
  for (const auto& [i, j, k] : mesh.faces) {
    const auto &a = mesh.vertices[i], &b = mesh.vertices[j], &c = mesh.vertices[k];
    const double tetra = a.dot(b.cross(c)) / 6.0;
    volume += tetra;
    weighted += tetra * (a + b + c) / 4.0;
  }
  return weighted / volume;
}

// How far the farthest vertex lies in front of some face's plane. A convex polyhedron has every
// vertex behind every face plane (<= 0); a pocket deeper than faceting shows as a positive depth.
double concavity_depth(const TriangleMesh& mesh) {
  double deepest = -std::numeric_limits<double>::infinity();
  for (const auto& [i, j, k] : mesh.faces) {
    const auto &a = mesh.vertices[i], &b = mesh.vertices[j], &c = mesh.vertices[k];
    const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
    for (const auto& v : mesh.vertices) deepest = std::max(deepest, (v - a).dot(normal));
  }
  return deepest;
}

double max_vertex_distance(const TriangleMesh& a, const TriangleMesh& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) worst = std::max(worst, (a.vertices[i] - b.vertices[i]).norm());
  return worst;
}

OrganShapeParameters with(double irregularity, int target_faces = 20000) {
  OrganShapeParameters p;
  p.irregularity = irregularity;
  p.target_faces = target_faces;
  return p;
}

TEST(OrganShape, SeedsAreClosedOutwardManifoldsOfTheRequestedSizeCentredOnTheirCentroid) {
  for (double size_mm : {60.0, 25.0}) {
    OrganShapeParameters p;
    p.size_mm = size_mm;
    const double size = size_mm * 1e-3;
    for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
      const auto t0 = std::chrono::steady_clock::now();
      const TriangleMesh mesh = make_organ_shape(seed, p);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (seed == 0 && size_mm == 60.0) {
        std::printf("[ info     ] seed 0: %zu faces, %zu vertices in %.1f ms\n", mesh.faces.size(),
                    mesh.vertices.size(), ms);
      }
      const ManifoldReport report = check_manifold(mesh);
      EXPECT_TRUE(report.closed_manifold()) << "seed " << seed << ": " << report.describe();
      EXPECT_GT(signed_volume(mesh), 0) << "seed " << seed;
      const Box box = bounding_box(mesh);
      EXPECT_NEAR(box.size().maxCoeff(), size, 1e-9 * size) << "seed " << seed;
      EXPECT_LT(centroid_of_volume(mesh).norm(), 1e-9) << "seed " << seed;
      // An asymmetric shape's box is off its centroid, but only by a small part of its size.
      EXPECT_LT(box.centre().cwiseAbs().maxCoeff(), 0.1 * size) << "seed " << seed;
      EXPECT_GE(mesh.faces.size(), static_cast<std::size_t>(p.target_faces / 2)) << "seed " << seed;
      EXPECT_LE(mesh.faces.size(), static_cast<std::size_t>(p.target_faces * 2)) << "seed " << seed;
      EXPECT_NO_THROW(SlicingMesh(mesh, "organ")) << "seed " << seed;
    }
  }
}

// Every face facing away from the centroid means every ray from it leaves the surface once: the
// surface is star-shaped about its centroid, so the bend and taper made no fold or overlap.
TEST(OrganShape, ShapesAreStarShapedAboutTheirCentroidUpToTheLargestIrregularity) {
  for (double irregularity : {1.0, 2.0}) {
    for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
      const TriangleMesh mesh = make_organ_shape(seed, with(irregularity));
      int facing_inwards = 0;
      for (const auto& [i, j, k] : mesh.faces) {
        const auto &a = mesh.vertices[i], &b = mesh.vertices[j], &c = mesh.vertices[k];
        if (a.dot(b.cross(c)) <= 0) ++facing_inwards;
      }
      EXPECT_EQ(facing_inwards, 0) << "irregularity " << irregularity << ", seed " << seed;
    }
  }
}

TEST(OrganShape, ShapesAreSmooth) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    const SlicingMesh mesh(make_organ_shape(seed), "organ");
    double worst_angle = 0;
    for (int f = 0; f < mesh.face_count(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const double cosine = mesh.face_normal(f).dot(mesh.face_normal(mesh.neighbor(f, k)));
        worst_angle = std::max(worst_angle, std::acos(std::clamp(cosine, -1.0, 1.0)));
      }
    }
    // The bundled kidney at this resolution stays under 6 degrees, the thinnest plain ellipsoids
    // of the family reach 4.5; a bump narrow enough to make a crease would exceed this.
    EXPECT_LT(worst_angle, 10.0 * std::numbers::pi / 180) << "seed " << seed;
  }
}

TEST(OrganShape, SameSeedGivesBitwiseTheSameMesh) {
  for (std::uint64_t seed : {0ULL, 7ULL, 0xdeadbeefcafeULL}) {
    const TriangleMesh first = make_organ_shape(seed);
    const TriangleMesh second = make_organ_shape(seed);
    ASSERT_EQ(first.vertices.size(), second.vertices.size());
    EXPECT_EQ(std::memcmp(first.vertices.data(), second.vertices.data(),
                          first.vertices.size() * sizeof(Eigen::Vector3d)),
              0)
        << "seed " << seed;
    EXPECT_EQ(first.faces, second.faces) << "seed " << seed;
  }
}

TEST(OrganShape, DifferentSeedsGiveDifferentShapes) {
  std::vector<TriangleMesh> meshes;
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) meshes.push_back(make_organ_shape(seed, with(1.0, 1280)));
  for (int s = 0; s < kSeeds; ++s) {
    for (int t = s + 1; t < kSeeds; ++t) {
      // Same icosphere underneath, so vertex i is the same direction in both: 1 mm of a 60 mm
      // shape is far beyond rounding.
      EXPECT_GT(max_vertex_distance(meshes[s], meshes[t]), 1e-3) << "seeds " << s << " and " << t;
    }
  }
}

// Resolution changes the faceting, never which shape a seed is.
TEST(OrganShape, ResolutionDoesNotChangeTheShape) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    const Box coarse = bounding_box(make_organ_shape(seed, with(1.0, 1280)));
    const Box fine = bounding_box(make_organ_shape(seed, with(1.0, 20000)));
    EXPECT_LT((coarse.size() - fine.size()).cwiseAbs().maxCoeff(), 0.02 * 0.06) << "seed " << seed;
  }
}

TEST(OrganShape, ZeroIrregularityIsAnEllipsoidOfOrganProportions) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    for (double irregularity : {0.0, 1.0}) {
      const TriangleMesh mesh = make_organ_shape(seed, with(irregularity));
      const Box box = bounding_box(mesh);
      const Eigen::Vector3d half = box.size() / 2;
      double worst = 0;
      for (const auto& v : mesh.vertices) worst = std::max(worst, std::abs(v.cwiseQuotient(half).squaredNorm() - 1));
      if (irregularity == 0) {
        EXPECT_LT(worst, 1e-9) << "seed " << seed;
        EXPECT_LT(box.centre().norm(), 1e-12) << "seed " << seed;
        // Long along x, shortest along z, in the documented ranges.
        EXPECT_NEAR(half.x(), 0.03, 1e-15) << "seed " << seed;
        EXPECT_GE(half.y() / half.x(), 0.45 - 1e-12) << "seed " << seed;
        EXPECT_LE(half.y() / half.x(), 0.85 + 1e-12) << "seed " << seed;
        EXPECT_GE(half.z() / half.y(), 0.5 - 1e-12) << "seed " << seed;
        EXPECT_LE(half.z() / half.y(), 1.0 + 1e-12) << "seed " << seed;
      } else {
        // The same seed's organ-like shape is visibly off that ellipsoid.
        EXPECT_GT(worst, 0.05) << "seed " << seed;
      }
    }
  }
}

TEST(OrganShape, SomeSeedsAreNonConvexAndThePlainEllipsoidsAreConvex) {
  constexpr double kSize = 0.06;
  int non_convex = 0;
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    // Coarse meshes suffice: the pockets are a few millimetres, the faceting a tenth of that.
    EXPECT_LT(concavity_depth(make_organ_shape(seed, with(0.0, 1280))), 1e-9 * kSize) << "seed " << seed;
    if (concavity_depth(make_organ_shape(seed, with(1.0, 1280))) > 0.02 * kSize) ++non_convex;
  }
  // The hilum is drawn with probability 1/2; bends and negative bumps add a few more.
  EXPECT_GE(non_convex, 3);
  EXPECT_LT(non_convex, kSeeds);
  std::printf("[ info     ] %d of %d seeds have a pocket deeper than 2 %% of the size\n", non_convex, kSeeds);
}

TEST(OrganShape, FaceCountIsTheIcosphereLevelClosestToTheTarget) {
  for (int target : {50, 300, 1000, 5000, 20000, 80000, 300000}) {
    const std::size_t faces = make_organ_shape(3, with(1.0, target)).faces.size();
    const double levels = std::log(faces / 20.0) / std::log(4.0);
    EXPECT_NEAR(levels, std::round(levels), 1e-12) << "target " << target;
    EXPECT_LE(std::abs(std::log(static_cast<double>(faces) / target)), std::log(2.0)) << "target " << target;
  }
  EXPECT_EQ(make_organ_shape(0).faces.size(), 20480u);
}

TEST(OrganShape, OutOfRangeParametersAreRejected) {
  auto params = [](double size_mm, double irregularity, int target_faces) {
    OrganShapeParameters p;
    p.size_mm = size_mm;
    p.irregularity = irregularity;
    p.target_faces = target_faces;
    return p;
  };
  EXPECT_THROW(make_organ_shape(0, params(0, 1, 20000)), std::invalid_argument);
  EXPECT_THROW(make_organ_shape(0, params(std::nan(""), 1, 20000)), std::invalid_argument);
  EXPECT_THROW(make_organ_shape(0, params(std::numeric_limits<double>::infinity(), 1, 20000)), std::invalid_argument);
  EXPECT_THROW(make_organ_shape(0, params(60, -0.1, 20000)), std::invalid_argument);
  EXPECT_THROW(make_organ_shape(0, params(60, 2.1, 20000)), std::invalid_argument);
  EXPECT_THROW(make_organ_shape(0, params(60, 1, 0)), std::invalid_argument);
  EXPECT_THROW(make_organ_shape(0, params(60, 1, 2621441)), std::invalid_argument);
  EXPECT_NO_THROW(make_organ_shape(0, params(60, 2, 20)));
}

}  // namespace
}  // namespace usvs::sim
