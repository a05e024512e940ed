#include "bench/cli/mesh_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "sim/core/input_error.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::bench {
namespace {

TEST(MeshReport, JsonLengthsAreInMetresAtTheScaleGivenAndTheSuggestionUndoesAWrongOne) {
  sim::TriangleMesh kidney = sim::make_kidney(3);
  for (auto& v : kidney.vertices) v *= 1000;  // a file in millimetres read at --mesh-scale 1
  const nlohmann::json j = mesh_info_json(sim::mesh_info(kidney), "kidney-mm.stl", 1);
  EXPECT_EQ(j["suggested_mesh_scale"].get<double>(), 0.001);
  EXPECT_TRUE(j["closed"].get<bool>());
  EXPECT_GT(j["longest_side"].get<double>(), 20);
  EXPECT_EQ(j["faces"].get<std::size_t>(), kidney.faces.size());
}

TEST(MeshReport, TextOfAnOpenMeshSaysToRepairIt) {
  sim::TriangleMesh sphere = sim::make_sphere(0.02, 2);
  sphere.faces.pop_back();
  const std::string text = mesh_info_text(sim::mesh_info(sphere), "open.stl", 1);
  EXPECT_NE(text.find("3 open edges"), std::string::npos) << text;
  EXPECT_NE(text.find("usvs mesh repair open.stl"), std::string::npos) << text;
}

TEST(MeshReport, RepairWritesAClosedCopyThatLoadsForSlicing) {
  const auto dir = std::filesystem::temp_directory_path() / "usvs_mesh_report_test";
  std::filesystem::create_directories(dir);
  sim::TriangleMesh sphere = sim::make_sphere(0.02, 3);
  // The fan around vertex 0 removed: a hole of five or six border edges.
  std::erase_if(sphere.faces, [](const std::array<int, 3>& f) { return f[0] == 0 || f[1] == 0 || f[2] == 0; });
  const std::string in = (dir / "holed.stl").string(), out = (dir / "closed.stl").string();
  sim::save_mesh(sphere, in);
  EXPECT_THROW(sim::load_slicing_mesh(in), InputError);
  EXPECT_EQ(mesh_repair_command(in, out, {}), 0);
  EXPECT_NO_THROW(sim::load_slicing_mesh(out));
  // A limit the hole exceeds: the copy is written, the command says it is still open.
  EXPECT_EQ(mesh_repair_command(in, out, {.max_hole_edges = 3}), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace usvs::bench
