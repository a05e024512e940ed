#include "bench/cli/slice_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bench/scene/pose_text.h"
#include "sim/core/input_error.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::bench {
namespace {

TEST(SliceReport, EllipsoidSectionHasTheContractKeys) {
  const sim::SlicingMesh mesh(sim::make_ellipsoid(0.01, 0.025, 0.04, 5), "ellipsoid");
  const sim::MeshSlicer slicer(mesh);
  const nlohmann::json j = slice_report(slicer, parse_pose("0 0 0.01 0 0 0", "test", "pose"), "ellipsoid");
  // Plane z = 1 cm: an ellipse of semi-axes a, b scaled by sqrt(1 - z^2/c^2).
  EXPECT_NEAR(j["area"].get<double>(), std::numbers::pi * 0.01 * 0.025 * (1 - 0.0625), 2e-3 * 7e-4);
  for (const char* m : {"m00", "m10", "m01", "m20", "m11", "m02", "m30", "m21", "m12", "m03"})
    EXPECT_TRUE(j["moments"].contains(m)) << m;
  for (const char* f : {"xg", "yg", "alpha", "sqrt_a", "phi1"}) EXPECT_TRUE(j["features"][f].is_number()) << f;
  // An ellipse is centrally symmetric: phi2 is null, with its reason.
  EXPECT_TRUE(j["features"]["phi2"].is_null());
  EXPECT_NE(j["undefined"]["phi2"].get<std::string>().find("I4 = 0"), std::string::npos);
  ASSERT_EQ(j["interaction_matrix"].size(), 6u);
  EXPECT_EQ(j["interaction_matrix"][0].size(), 6u);
  EXPECT_DOUBLE_EQ(j["interaction_matrix"][0][0].get<double>(), -1.0);  // L_xg vx = -1
  EXPECT_TRUE(j["interaction_matrix"][5][0].is_null());
  EXPECT_EQ(j["contours"].get<int>(), 1);
}

TEST(SliceReport, PlaneMissingTheObjectIsAnInputError) {
  const sim::SlicingMesh mesh(sim::make_sphere(0.02, 3), "sphere");
  const sim::MeshSlicer slicer(mesh);
  try {
    slice_report(slicer, parse_pose("0 0 0.05 0 0 0", "test", "pose"), "meshes/sphere.stl");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("meshes/sphere.stl: pose"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("misses"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace usvs::bench
