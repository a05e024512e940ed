#include "sim/mesh/mesh_simplify.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

TEST(MeshSimplify, MeetsTheBudgetAndKeepsTheShapeToWithinACell) {
  const TriangleMesh kidney = make_kidney_with_faces(300000);
  const int budget = 20000;
  const TriangleMesh coarse = simplified_mesh(kidney, budget);
  EXPECT_LE(static_cast<int>(coarse.faces.size()), budget);
  EXPECT_GE(static_cast<int>(coarse.faces.size()), budget * 7 / 10);  // close to it, not far below
  // Orientation kept (outward) and the volume within 2 %.
  const double volume = signed_volume(kidney);
  EXPECT_NEAR(signed_volume(coarse), volume, 0.02 * volume);
  // Every coarse vertex is the mean of a cluster of surface points within a cell
  // (about sqrt(2 area / budget), 0.6 mm here) of the surface: close to some original vertex.
  double area = 0;
  for (const auto& f : kidney.faces)
    area += 0.5 * (kidney.vertices[f[1]] - kidney.vertices[f[0]]).cross(kidney.vertices[f[2]] - kidney.vertices[f[0]]).norm();
  const double cell = std::sqrt(2 * area / budget);
  for (std::size_t v = 0; v < coarse.vertices.size(); v += 97) {
    double nearest = 1e300;
    for (const auto& p : kidney.vertices) nearest = std::min(nearest, (p - coarse.vertices[v]).norm());
    EXPECT_LT(nearest, 1.5 * cell) << "vertex " << v;
  }
  for (const auto& f : coarse.faces) {
    for (int k : f) ASSERT_TRUE(k >= 0 && k < static_cast<int>(coarse.vertices.size()));
    EXPECT_TRUE(f[0] != f[1] && f[1] != f[2] && f[0] != f[2]);
  }
}

TEST(MeshSimplify, IsDeterministicAndLeavesASmallMeshAlone) {
  const TriangleMesh mesh = make_kidney_with_faces(50000);
  const TriangleMesh a = simplified_mesh(mesh, 10000), b = simplified_mesh(mesh, 10000);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.vertices, b.vertices);
  const TriangleMesh same = simplified_mesh(mesh, 50000);
  EXPECT_EQ(same.faces, mesh.faces);
  EXPECT_THROW(simplified_mesh(mesh, 3), std::invalid_argument);
}

TEST(MeshSimplify, PhysicsGetsTheMeshItselfUpToMujocosLimitAndACopyBeyond) {
  const SlicingMesh small(make_kidney(5), "kidney");
  EXPECT_EQ(physics_mesh(small).faces, small.faces());
  const SlicingMesh big(make_ellipsoid_with_faces(0.01, 0.025, 0.04, 250000), "ellipsoid");
  const TriangleMesh copy = physics_mesh(big);
  EXPECT_LE(static_cast<int>(copy.faces.size()), kPhysicsFaceBudget);
  EXPECT_GT(static_cast<int>(copy.faces.size()), kPhysicsFaceBudget / 2);
}

}  // namespace
}  // namespace usvs::sim
