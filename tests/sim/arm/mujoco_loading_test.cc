#include "sim/arm/mujoco_loading.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

TEST(MujocoLoading, TheDiscardVisualCompilerGoesFirstInTheRootAfterCommentsAndDeclarations) {
  EXPECT_EQ(mujoco_loading::with_visual_geoms_discarded("<?xml version=\"1.0\"?>\n<!-- arm -->\n<mujoco model=\"a\"><worldbody/></mujoco>"),
            "<?xml version=\"1.0\"?>\n<!-- arm -->\n<mujoco model=\"a\"><compiler discardvisual=\"true\"/><worldbody/></mujoco>");
  // A comment that holds a <mujoco> is skipped, not taken for the root.
  EXPECT_EQ(mujoco_loading::with_visual_geoms_discarded("<!-- <mujoco> --><mujoco></mujoco>"),
            "<!-- <mujoco> --><mujoco><compiler discardvisual=\"true\"/></mujoco>");
  // No root to put it in: empty, and the caller keeps the full model.
  EXPECT_EQ(mujoco_loading::with_visual_geoms_discarded("<robot></robot>"), "");
  EXPECT_EQ(mujoco_loading::with_visual_geoms_discarded("<mujoco/>"), "");
  EXPECT_EQ(mujoco_loading::with_visual_geoms_discarded(""), "");
}

TEST(MujocoLoading, BinaryStlHoldsEveryFaceWithItsNormal) {
  const TriangleMesh mesh = make_sphere(0.02, 1);  // 80 faces
  const std::vector<char> stl = mujoco_loading::binary_stl(mesh);
  ASSERT_EQ(stl.size(), 84 + 50 * mesh.faces.size());
  std::uint32_t count = 0;
  std::memcpy(&count, stl.data() + 80, 4);
  EXPECT_EQ(count, mesh.faces.size());
  // The last face: its unit normal, then its three vertices, as floats.
  float values[12];
  std::memcpy(values, stl.data() + 84 + 50 * (mesh.faces.size() - 1), sizeof values);
  const auto& f = mesh.faces.back();
  const Eigen::Vector3d a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  for (int i = 0; i < 3; ++i) {
    EXPECT_FLOAT_EQ(values[i], static_cast<float>(n[i]));
    EXPECT_FLOAT_EQ(values[3 + i], static_cast<float>(a[i]));
    EXPECT_FLOAT_EQ(values[9 + i], static_cast<float>(c[i]));
  }
  // Outward: the normal points away from the sphere's centre.
  EXPECT_GT(n.dot(a), 0);
  TriangleMesh broken = mesh;
  broken.faces[3][1] = static_cast<int>(mesh.vertices.size());
  EXPECT_THROW(mujoco_loading::binary_stl(broken), std::invalid_argument);
}

TEST(MujocoLoading, MessagesAreJoinedOnOneLine) {
  EXPECT_EQ(mujoco_loading::one_line("XML Error: bad\nElement 'body', line 3\r\n"), "XML Error: bad Element 'body', line 3");
  EXPECT_EQ(mujoco_loading::one_line("one"), "one");
}

}  // namespace
}  // namespace usvs::sim
