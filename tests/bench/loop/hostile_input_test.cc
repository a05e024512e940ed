// Hostile inputs at the scene level (issue 7): every bad file or field a researcher can hand the
// simulator ends in one usvs::InputError whose message names the file, the field and what was
// expected, or (for what happens during an episode) in a failure status with a reason. Mesh-level
// cases of sim/mesh_io and sim/mesh are tested there; these go through load_scene and SceneModel.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
#include "sim/core/input_error.h"
#include "tests/test_support.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_simplify.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::bench {
namespace {

namespace fs = std::filesystem;

// A tetrahedron with outward faces, as OBJ text, plus `extra` lines (more vertices or faces).
std::string obj_tetrahedron(const std::string& extra = "") {
  return "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\n"
         "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n" + extra;
}

class HostileInput : public test::TempDirTest {
 protected:
  HostileInput() : test::TempDirTest("usvs_hostile_") {}

  // A valid scene (the ellipsoid scenario, kinematic arm) on `mesh`, absolute paths only.
  static nlohmann::json scene_on(const std::string& mesh) {
    nlohmann::json scene = nlohmann::json::parse(R"({
      "name": "hostile",
      "object": { "mesh": "", "mesh_scale": 1 },
      "arm": { "mjcf": "", "mode": "kinematic", "physics_rate_hz": 500 },
      "servo": { "features": "xg,yg,alpha,sqrt_a,phi1", "gain": 0.7, "normals": "mesh", "rate_hz": 25 },
      "target_pose": [-0.007519,-0.006402,0.058514,-0.859230,1.279475,-1.399545],
      "start": { "mode": "offset", "offset": [0.003, -0.002, 0.003, 0.06, -0.05, 0.08] },
      "stop": { "max_iterations": 50 }
    })");
    scene["object"]["mesh"] = mesh;
    scene["arm"]["mjcf"] = std::string(USVS_SOURCE_DIR) + "/scenes/arm.xml";
    return scene;
  }

  std::string write_scene(const nlohmann::json& scene, const std::string& name = "scene.json") const {
    return write(name, scene.dump(2));
  }

  // A small valid mesh in the temp directory.
  std::string ellipsoid_mesh() const {
    const std::string file = path("ellipsoid.stl");
    sim::save_mesh(sim::make_ellipsoid(0.01, 0.025, 0.04, 3), file);
    return file;
  }

  // The message of the InputError that loading `scene_file` (and building its model) throws.
  static std::string model_error(const std::string& scene_file) {
    try {
      const SceneModel model(load_scene(scene_file));
    } catch (const InputError& error) {
      return error.what();
    } catch (const std::exception& error) {
      ADD_FAILURE() << "not an InputError: " << error.what();
      return "";
    }
    ADD_FAILURE() << "no InputError for " << scene_file;
    return "";
  }

  // The message for a valid scene with `patch` merged in (RFC 7386; a null removes a key).
  std::string patched_error(const nlohmann::json& patch) const {
    nlohmann::json scene = scene_on(ellipsoid_mesh());
    scene.merge_patch(patch);
    return model_error(write_scene(scene));
  }

};

bool starts_with(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// --- the object's mesh file ---

TEST_F(HostileInput, SceneOnEmptyMeshFileNamesTheMeshFile) {
  const std::string mesh = write("empty.stl", "");
  EXPECT_EQ(model_error(write_scene(scene_on(mesh))),
            mesh + ": faces = 0 (empty file): expected a mesh with at least one triangle");
}

TEST_F(HostileInput, SceneOnOpenMeshNamesTheOpenEdges) {
  const std::string mesh = write("open.obj", "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\n"
                                             "f 1 3 2\nf 1 2 4\nf 1 4 3\n");
  EXPECT_EQ(model_error(write_scene(scene_on(mesh))),
            mesh + ": mesh = 3 open edges: expected a closed, consistently oriented 2-manifold "
              "(`usvs mesh repair` closes small holes and orients the faces)");
}

TEST_F(HostileInput, SceneOnNonManifoldMeshNamesTheNonManifoldEdges) {
  // A second tetrahedron hinged on the first one's edge 1-2: that edge has four faces.
  const std::string mesh =
      write("hinge.obj", obj_tetrahedron("v 0.005 -0.01 -0.01\nv 0.005 -0.01 0.01\n"
                                         "f 1 2 5\nf 1 6 2\nf 1 5 6\nf 2 6 5\n"));
  const std::string message = model_error(write_scene(scene_on(mesh)));
  EXPECT_TRUE(starts_with(message, mesh + ": mesh = ")) << message;
  EXPECT_NE(message.find("1 non-manifold edge"), std::string::npos) << message;
  EXPECT_NE(message.find(": expected a closed, consistently oriented 2-manifold"), std::string::npos) << message;
}

TEST_F(HostileInput, SceneOnMeshWithDegenerateFaceNamesIt) {
  // A zero-area face: three distinct collinear vertices on the edge 1-2 (welding keeps it).
  const std::string mesh =
      write("degenerate.obj", obj_tetrahedron("v 0.005 0 0\nf 1 5 2\n"));
  const std::string message = model_error(write_scene(scene_on(mesh)));
  EXPECT_TRUE(starts_with(message, mesh + ": mesh = ")) << message;
  EXPECT_NE(message.find("1 degenerate face"), std::string::npos) << message;
  EXPECT_NE(message.find(": expected a closed, consistently oriented 2-manifold"), std::string::npos) << message;
}

TEST_F(HostileInput, SceneOnMeshWithDuplicateFaceNamesIt) {
  // Face 2 3 4 twice: both copies count, and their three edges now have three faces each.
  const std::string mesh = write("duplicate.obj", obj_tetrahedron("f 2 3 4\n"));
  EXPECT_EQ(model_error(write_scene(scene_on(mesh))),
            mesh + ": mesh = 3 non-manifold edges, 2 duplicate faces: expected a closed, consistently "
                   "oriented 2-manifold (`usvs mesh repair` closes small holes and orients the faces)");
}

TEST_F(HostileInput, SceneOnMeshWithNanCoordinatesNamesTheVertex) {
  const std::string mesh = write("nan.obj", "v 0 0 0\nv 0.01 0 0\nv 0 nan 0\nv 0 0 0.01\n"
                                            "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  const std::string message = model_error(write_scene(scene_on(mesh)));
  EXPECT_TRUE(starts_with(message, mesh + ": vertex ")) << message;
  const std::string ending = " = (0, nan, 0): expected finite coordinates";
  ASSERT_GT(message.size(), ending.size()) << message;
  EXPECT_EQ(message.substr(message.size() - ending.size()), ending) << message;
}

TEST_F(HostileInput, ZeroAndNegativeMeshScaleNameTheSceneField) {
  for (const double scale : {0.0, -1.0}) {
    nlohmann::json scene = scene_on(ellipsoid_mesh());
    scene["object"]["mesh_scale"] = scale;
    const std::string file = write_scene(scene);
    const std::string shown = scale == 0 ? "0.0" : "-1.0";
    EXPECT_EQ(model_error(file), file + ": object.mesh_scale = " + shown + ": expected a number in (0, 1e+06]");
  }
}

TEST_F(HostileInput, MeshBeyondMujocosFaceLimitIsSlicedWholeAndGivesTheArmACoarseCopy) {
  const sim::TriangleMesh big = sim::make_ellipsoid_with_faces(0.01, 0.025, 0.04, 210000);
  ASSERT_GT(big.faces.size(), static_cast<std::size_t>(sim::kMaxPhysicsFaces));
  const std::string mesh = path("big.stl");
  sim::save_mesh(big, mesh);
  // Before: refused with "object mesh = 210000 faces: expected 1 to 200000 faces". Now the
  // slicer keeps every face, and the arm (MuJoCo) gets the simplified copy.
  const SceneModel model(load_scene(write_scene(scene_on(mesh))));
  EXPECT_EQ(model.mesh.face_count(), static_cast<int>(big.faces.size()));
  EXPECT_LE(model.arm.object_face_count(), sim::kPhysicsFaceBudget);
  EXPECT_GE(model.arm.object_face_count(), sim::kPhysicsFaceBudget / 2);
}

// --- the arm's MJCF ---

TEST_F(HostileInput, GarbageMjcfIsAnInputErrorNamingTheMjcf) {
  const std::string mjcf = write("garbage.xml", "<mujoco><worldbody><body name=\"a\"><geom type=\n\x01 this is not xml");
  nlohmann::json scene = scene_on(ellipsoid_mesh());
  scene["arm"]["mjcf"] = mjcf;
  const std::string message = model_error(write_scene(scene));
  EXPECT_TRUE(starts_with(message, mjcf + ": mjcf = ")) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;  // one line
  EXPECT_NE(message.find(": expected "), std::string::npos) << message;
}

// --- scene fields ---

TEST_F(HostileInput, UnknownTopLevelKeyIsNamed) {
  nlohmann::json scene = scene_on(ellipsoid_mesh());
  scene["colour"] = "red";
  const std::string file = write_scene(scene);
  const std::string message = model_error(file);
  EXPECT_TRUE(starts_with(message, file + ": colour = (unknown key): expected one of the known keys: "))
      << message;
  EXPECT_NE(message.find("target_pose"), std::string::npos) << message;
}

TEST_F(HostileInput, UnknownNestedKeyIsNamedWithItsPath) {
  const std::string message = patched_error({{"servo", {{"gian", 0.5}}}});
  EXPECT_NE(message.find("scene.json: servo.gian = (unknown key): expected one of the known keys: "),
            std::string::npos) << message;
  EXPECT_NE(message.find("(did you mean servo.gain?)"), std::string::npos) << message;
}

TEST_F(HostileInput, StringForANumberIsNamed) {
  const std::string message = patched_error({{"servo", {{"gain", "fast"}}}});
  EXPECT_NE(message.find("scene.json: servo.gain = \"fast\": expected a number in (0, 10]"), std::string::npos)
      << message;
}

TEST_F(HostileInput, ObjectForAnArrayIsNamed) {
  const std::string message = patched_error({{"start", {{"offset", {{"x", 1}}}}}});
  EXPECT_NE(message.find("scene.json: start.offset = {\"x\":1}: expected an array of 6 finite numbers"),
            std::string::npos) << message;
}

TEST_F(HostileInput, ZeroGainIsOutOfRange) {
  const std::string message = patched_error({{"servo", {{"gain", 0}}}});
  EXPECT_NE(message.find("scene.json: servo.gain = 0: expected a number in (0, 10]"), std::string::npos) << message;
}

TEST_F(HostileInput, ZeroServoRateIsOutOfRange) {
  const std::string message = patched_error({{"servo", {{"rate_hz", 0}}}});
  EXPECT_NE(message.find("scene.json: servo.rate_hz = 0: expected a number in [1, 1000]"), std::string::npos)
      << message;
}

TEST_F(HostileInput, HugePhysicsRateIsOutOfRange) {
  const std::string message = patched_error({{"arm", {{"physics_rate_hz", 1e9}}}});
  EXPECT_NE(message.find("scene.json: arm.physics_rate_hz = 1000000000.0: expected a number in [50, 20000]"),
            std::string::npos) << message;
}

TEST_F(HostileInput, ServoRateNotDividingThePhysicsRateIsNamed) {
  const std::string message = patched_error({{"servo", {{"rate_hz", 30}}}});
  EXPECT_NE(message.find("scene.json: servo.rate_hz = 30"), std::string::npos) << message;
  EXPECT_NE(message.find(": expected a rate that divides arm.physics_rate_hz (500"), std::string::npos) << message;
}

// --- during the episode: a status with a reason, never an exception ---

TEST_F(HostileInput, StartPlaneMissingTheObjectEndsTargetLost) {
  // 5 cm along the image plane's normal from a plane 5 mm off the centre of an ellipsoid whose
  // largest semi-axis is 4 cm: the plane cuts nothing.
  nlohmann::json scene = scene_on(ellipsoid_mesh());
  scene["start"]["offset"] = {0, 0, 0.05, 0, 0, 0};
  const SceneModel model(load_scene(write_scene(scene)));
  EpisodeResult result;
  ASSERT_NO_THROW(result = run_episode(model, {.seed = 0, .record_trace = false}));
  EXPECT_EQ(result.status, EpisodeStatus::target_lost) << status_name(result.status) << ": " << result.reason;
  EXPECT_FALSE(result.converged);
  EXPECT_NE(result.reason.find("no longer cuts the object"), std::string::npos) << result.reason;
}

}  // namespace
}  // namespace usvs::bench
