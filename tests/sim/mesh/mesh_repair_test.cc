#include "sim/mesh/mesh_repair.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

// The faces of `mesh` whose centroid is within `radius` of `point` removed: a hole there.
TriangleMesh with_hole(const TriangleMesh& mesh, const Eigen::Vector3d& point, double radius) {
  TriangleMesh holed = mesh;
  holed.faces.clear();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d c = (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3;
    if ((c - point).norm() > radius) holed.faces.push_back(f);
  }
  return holed;
}

TriangleMesh flipped(TriangleMesh mesh) {
  for (auto& f : mesh.faces) std::swap(f[1], f[2]);
  return mesh;
}

constexpr double kRadius = 0.02;
double sphere_volume() { return 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius; }

TEST(MeshRepair, ClosedOutwardMeshComesBackUnchangedInShape) {
  const TriangleMesh sphere = make_sphere(kRadius, 3);
  MeshRepairReport report;
  const TriangleMesh repaired = repair_mesh(sphere, {}, &report);
  EXPECT_TRUE(report.before.closed_manifold());
  EXPECT_TRUE(report.closed());
  EXPECT_EQ(repaired.faces.size(), sphere.faces.size());
  EXPECT_EQ(report.holes_filled, 0);
  EXPECT_FALSE(report.reoriented);
  EXPECT_NEAR(signed_volume(repaired), signed_volume(sphere), 1e-12);
}

TEST(MeshRepair, SmallHoleIsClosedAndTheVolumeIsAlmostTheSphere) {
  const TriangleMesh sphere = make_sphere(kRadius, 4);
  const TriangleMesh holed = with_hole(sphere, {0, 0, kRadius}, 0.15 * kRadius);
  ASSERT_LT(holed.faces.size(), sphere.faces.size());
  MeshRepairReport report;
  const TriangleMesh repaired = repair_mesh(holed, {}, &report);
  EXPECT_GT(report.before.open_edges, 0);
  EXPECT_EQ(report.holes_filled, 1);
  EXPECT_TRUE(report.closed()) << report.describe({});
  // The patch is flat where the sphere was a cap of height ~0.011 r: the volume lost is that cap's.
  EXPECT_NEAR(signed_volume(repaired), signed_volume(sphere), 2e-3 * sphere_volume());
  EXPECT_NO_THROW(SlicingMesh(repaired, "repaired"));
}

TEST(MeshRepair, InwardFacesAreFlippedToPointOut) {
  const TriangleMesh inward = flipped(make_sphere(kRadius, 3));
  ASSERT_LT(signed_volume(inward), 0);
  MeshRepairReport report;
  const TriangleMesh repaired = repair_mesh(inward, {}, &report);
  EXPECT_TRUE(report.reoriented);
  EXPECT_NEAR(signed_volume(repaired), -signed_volume(inward), 1e-12);
}

TEST(MeshRepair, PatchOfFlippedFacesIsMadeConsistent) {
  TriangleMesh mixed = make_sphere(kRadius, 3);
  int flipped_count = 0;
  for (std::size_t k = 0; k < mixed.faces.size(); ++k) {
    const auto& f = mixed.faces[k];
    const Eigen::Vector3d c = (mixed.vertices[f[0]] + mixed.vertices[f[1]] + mixed.vertices[f[2]]) / 3;
    if (c.x() > 0.5 * kRadius) {
      std::swap(mixed.faces[k][1], mixed.faces[k][2]);
      ++flipped_count;
    }
  }
  ASSERT_GT(flipped_count, 0);
  MeshRepairReport report;
  const TriangleMesh repaired = repair_mesh(mixed, {}, &report);
  EXPECT_GT(report.before.misoriented_edges, 0);
  EXPECT_TRUE(report.closed()) << report.describe({});
  EXPECT_NEAR(signed_volume(repaired), signed_volume(make_sphere(kRadius, 3)), 1e-12);
}

TEST(MeshRepair, DuplicateFacesAreRemoved) {
  TriangleMesh doubled = make_sphere(kRadius, 2);
  const std::size_t faces = doubled.faces.size();
  for (std::size_t k = 0; k < 10; ++k) doubled.faces.push_back(doubled.faces[k]);
  MeshRepairReport report;
  const TriangleMesh repaired = repair_mesh(doubled, {}, &report);
  EXPECT_GT(report.before.duplicate_faces, 0);
  EXPECT_TRUE(report.closed()) << report.describe({});
  EXPECT_EQ(repaired.faces.size(), faces);
}

TEST(MeshRepair, HoleLargerThanTheLimitStaysOpenAndTheReportSaysWhy) {
  const TriangleMesh sphere = make_sphere(kRadius, 4);
  // Half the sphere cut away: the border is a great circle of many edges.
  const TriangleMesh cup = with_hole(sphere, {0, 0, kRadius}, kRadius * std::sqrt(2.0));
  MeshRepairReport report;
  const MeshRepairOptions options{.max_hole_edges = 20};
  repair_mesh(cup, options, &report);
  EXPECT_FALSE(report.closed());
  ASSERT_EQ(report.holes_left.size(), 1u);
  EXPECT_GT(report.holes_left.front(), 20);
  const std::string text = report.describe(options);
  EXPECT_NE(text.find("1 hole left open"), std::string::npos) << text;
  EXPECT_NE(text.find("--max-hole-edges 20"), std::string::npos) << text;
  // With the limit raised the same cut is closed.
  MeshRepairReport raised;
  repair_mesh(cup, {.max_hole_edges = 100000}, &raised);
  EXPECT_TRUE(raised.closed()) << raised.describe({});
}

}  // namespace
}  // namespace usvs::sim
