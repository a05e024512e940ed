#include "sim/mesh/mesh_info.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

TEST(MeshInfo, BoundsCentreAndVolumeOfAnOffsetEllipsoid) {
  TriangleMesh ellipsoid = make_ellipsoid(0.03, 0.02, 0.01, 4);
  const Eigen::Vector3d offset(0.12, -0.08, 0.3);
  for (auto& v : ellipsoid.vertices) v += offset;
  const MeshInfo info = mesh_info(ellipsoid);
  EXPECT_EQ(info.face_count, ellipsoid.faces.size());
  EXPECT_EQ(info.vertex_count, ellipsoid.vertices.size());
  EXPECT_TRUE(info.centre.isApprox(offset, 1e-9));
  EXPECT_NEAR(info.longest_side, 0.06, 1e-9);
  EXPECT_NEAR(info.signed_volume, 4.0 / 3.0 * std::numbers::pi * 0.03 * 0.02 * 0.01, 0.01 * 2.5e-5);
  EXPECT_TRUE(info.manifold.closed_manifold());
  EXPECT_EQ(info.suggested_scale, 1);
}

TEST(MeshInfo, SuggestedScaleIsTheUnitThatMakesAnAnatomicalSize) {
  EXPECT_EQ(suggested_mesh_scale(0.06), 1);     // 6 cm in metres
  EXPECT_EQ(suggested_mesh_scale(60), 0.001);   // 60 mm
  EXPECT_EQ(suggested_mesh_scale(600), 0.001);  // 60 cm in mm: a whole torso
  EXPECT_EQ(suggested_mesh_scale(3000), 1);     // 3 m in mm: no unit makes it an organ
  EXPECT_EQ(suggested_mesh_scale(1e-4), 1);     // 0.1 mm in metres: none either
  EXPECT_EQ(suggested_mesh_scale(0.4), 1);      // 40 cm in metres
  EXPECT_EQ(suggested_mesh_scale(30), 0.001);    // 30 mm or 30 cm: millimetres first, as CT exports
  EXPECT_EQ(suggested_mesh_scale(1500), 1);      // 1.5 m in mm, 15 m in cm: none
}

TEST(MeshInfo, MillimetreMeshIsSaidToBeInMillimetres) {
  TriangleMesh kidney = make_kidney(3);
  for (auto& v : kidney.vertices) v *= 1000;
  const MeshInfo info = mesh_info(kidney);
  EXPECT_EQ(info.suggested_scale, 0.001);
  EXPECT_NE(info.unit_reason.find("millimetres"), std::string::npos) << info.unit_reason;
}

TEST(MeshInfo, OpenMeshReportsItsOpenEdges) {
  TriangleMesh sphere = make_sphere(0.02, 2);
  sphere.faces.pop_back();
  const MeshInfo info = mesh_info(sphere);
  EXPECT_FALSE(info.manifold.closed_manifold());
  EXPECT_EQ(info.manifold.open_edges, 3);
}

}  // namespace
}  // namespace usvs::sim
