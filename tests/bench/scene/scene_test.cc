#include "bench/scene/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bench/scene/bundled_data.h"
#include "sim/mesh/organ_shape.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {

TEST(Scene, UnknownKeysAndBadValuesNameTheField) {
  auto message = [](const std::vector<std::string>& overrides) {
    try {
      load_scene("asymmetric", overrides);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({"servo.gian=0.5"}).find("servo.gian"), std::string::npos);
  EXPECT_NE(message({"servo.gain=-1"}).find("servo.gain = -1: expected a number in (0, 10]"), std::string::npos);
  EXPECT_NE(message({"servo.features=\"xg,foo\""}).find("servo.features"), std::string::npos);
  EXPECT_NE(message({"servo.rate_hz=30"}).find("divides arm.physics_rate_hz"), std::string::npos);
  EXPECT_NE(message({"arm.mode=\"floppy\""}).find("one of dynamic, kinematic"), std::string::npos);
  EXPECT_NE(message({"target_pose=[1,2]"}).find("target_pose"), std::string::npos);
  EXPECT_NE(message({"object.mesh_scale=0"}).find("object.mesh_scale = 0"), std::string::npos);
  EXPECT_NE(message({}).find("no error"), std::string::npos);
  try {
    load_scene("no-such-scene");
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("asymmetric"), std::string::npos);  // lists the known ones
  }
}

TEST(Scene, TheIntensityLawNeedsBmodeImages) {
  auto message = [](const std::string& scene, const std::vector<std::string>& overrides) {
    try {
      load_scene(scene, overrides);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("asymmetric", {"servo.law=intensity"}).find("sensing.source = \"geometry\": expected \"bmode\""),
            std::string::npos);
  // On every plane of a multi-plane probe, or on one.
  EXPECT_EQ(message("anatomy-bmode", {"servo.law=intensity"}), "no error");
  EXPECT_EQ(message("anatomy-bmode", {"servo.law=intensity", "probe.planes=single"}), "no error");
  // The moments' multi-plane limits are the moments': a model-free scene's L filter is inert
  // under the intensity law, on any number of planes.
  EXPECT_NE(message("soft-tissue-bmode", {"probe.planes=biplane"}).find("servo.interaction_filter_frames"), std::string::npos);
  EXPECT_EQ(message("soft-tissue-bmode", {"servo.law=intensity", "probe.planes=biplane"}), "no error");
  EXPECT_NE(message("soft-tissue-bmode", {"servo.law=intensity", "servo.intensity.stride=0"}).find("servo.intensity.stride"),
            std::string::npos);
  // Its settings are named as inert under the moments' law, and written only under its own.
  const SceneConfig moments = load_scene("soft-tissue-bmode");
  EXPECT_NE(inactive_setting(moments, "servo.intensity.blur_mm"), "");
  EXPECT_FALSE(moments.to_json()["servo"].contains("law"));
  const SceneConfig intensity = load_scene("soft-tissue-bmode", {"servo.law=intensity", "servo.intensity.blur_mm=2"});
  EXPECT_EQ(inactive_setting(intensity, "servo.intensity.blur_mm"), "");
  EXPECT_EQ(intensity.to_json()["servo"]["intensity"]["blur_mm"], 2.0);
  EXPECT_EQ(intensity.to_json()["servo"]["law"], "intensity");
  // Wide to narrow: the wide offset must be the wider; its hand-over step is inert without it.
  EXPECT_NE(message("soft-tissue-bmode", {"servo.law=intensity", "servo.intensity.wide_parallel_offset_mm=0.4"})
                .find("servo.intensity.wide_parallel_offset_mm = 0.4: expected 0 (one L) or more than "
                      "servo.intensity.parallel_offset_mm (0.5)"),
            std::string::npos);
  EXPECT_EQ(message("soft-tissue-bmode", {"servo.law=intensity", "servo.intensity.wide_parallel_offset_mm=2"}), "no error");
  EXPECT_EQ(inactive_setting(intensity, "servo.intensity.wide_settled_step_mm"), "");  // on by default
  EXPECT_NE(inactive_setting(load_scene("soft-tissue-bmode", {"servo.law=intensity", "servo.intensity.wide_parallel_offset_mm=0"}),
                             "servo.intensity.wide_settled_step_mm"),
            "");
}

TEST(Scene, BundledScenesLoadAndResolveTheirFiles) {
  for (const std::string name : {"ellipsoid", "cylinder", "asymmetric"}) {
    const SceneConfig c = load_scene(name);
    EXPECT_EQ(c.name, name);
    EXPECT_TRUE(std::filesystem::exists(c.mesh_path)) << c.mesh_path;
    EXPECT_TRUE(std::filesystem::exists(c.mjcf_path)) << c.mjcf_path;
  }
  EXPECT_EQ(load_scene("ellipsoid").law.features.count(), 5u);
  EXPECT_DOUBLE_EQ(load_scene("asymmetric", {"servo.gain=0.25"}).law.gain, 0.25);
}

TEST(Scene, OverrideErrorsBlameTheCommandLineAndSuggestTheKey) {
  const std::string message = test::input_error_of([] { load_scene("asymmetric", {"servo.gian=0.5"}); });
  EXPECT_EQ(message.rfind("command line: --set servo.gian = (unknown key): expected one of the known keys: ", 0), 0u)
      << message;
  EXPECT_NE(message.find("(did you mean servo.gain?)"), std::string::npos) << message;
  EXPECT_EQ(test::input_error_of([] { load_scene("asymmetric", {"servo.gain=-1"}); }),
            "command line: --set servo.gain = -1: expected a number in (0, 10]");
  // An error in the file itself still names the file.
  EXPECT_EQ(test::input_error_of([] { load_scene("asymmetric", {"servo.gain=0.5"}); }), "no error");
}

class CopiedScene : public test::TempDirTest {
 protected:
  CopiedScene() : TempDirTest("usvs_copied_scene_") {}
};

TEST_F(CopiedScene, FindsTheBundledArmAndMeshByName) {
  // scenes/asymmetric.json names "../meshes/kidney.stl" and the default arm.xml, neither of which
  // is beside a copy: both resolve to the bundled files of the same name.
  std::ifstream in(bundled_scene_file("asymmetric"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const SceneConfig c = load_scene(write("copy.json", text));
  EXPECT_EQ(std::filesystem::path(c.mesh_path), std::filesystem::path(bundled_mesh_file("kidney.stl")).lexically_normal());
  EXPECT_EQ(std::filesystem::path(c.mjcf_path).filename(), "arm.xml");
  EXPECT_TRUE(std::filesystem::exists(c.mjcf_path));
  // A file beside the scene wins over the bundled one.
  std::filesystem::create_directories(directory_ / "../meshes");
  std::filesystem::copy_file(bundled_mesh_file("sphere.stl"), directory_ / "sphere.stl");
  const SceneConfig beside = load_scene(write("beside.json", R"({"object": {"mesh": "sphere.stl"}, "target_pose": [0,0,0,0,0,0]})"));
  EXPECT_EQ(beside.mesh_path, (directory_ / "sphere.stl").lexically_normal().string());
}

TEST_F(CopiedScene, AMissingMeshNamesTheSceneTheFieldAndThePathAsWritten) {
  const std::string scene = write("lost.json", R"({"object": {"mesh": "organs/liver.stl"}, "target_pose": [0,0,0,0,0,0]})");
  const std::string message = test::input_error_of([&] { load_scene(scene); });
  EXPECT_EQ(message.rfind(scene + ": object.mesh = \"organs/liver.stl\": expected an existing mesh file", 0), 0u) << message;
}

TEST_F(CopiedScene, BuildsOnABaseSceneFieldByField) {
  // A user's scene on the bundled anatomy scene: its own name and gain, one plane back to the
  // default by null, everything else the base's.
  const SceneConfig mine = load_scene(write("mine.json", R"({"base": "anatomy", "name": "mine", "servo": {"gain": 0.3},
                                                              "probe": {"planes": null}})"));
  const SceneConfig anatomy = load_scene("anatomy");
  EXPECT_EQ(mine.name, "mine");
  EXPECT_EQ(mine.description, "");  // not the base's
  EXPECT_EQ(mine.law.gain, 0.3);
  EXPECT_TRUE(mine.extra_planes.empty());
  EXPECT_EQ(anatomy.extra_planes.size(), 1u);
  EXPECT_EQ(mine.organ_seed, anatomy.organ_seed);
  EXPECT_EQ(mine.components, anatomy.components);
  EXPECT_EQ(mine.clip_to_view, anatomy.clip_to_view);
  EXPECT_EQ(mine.mjcf_path, anatomy.mjcf_path);
  // The bundled single-plane scene is the anatomy scene with one plane, redundant invariants and
  // no clipping.
  const SceneConfig single = load_scene("anatomy-single-plane");
  EXPECT_TRUE(single.extra_planes.empty());
  EXPECT_TRUE(single.redundant.any());
  EXPECT_FALSE(anatomy.redundant.any());
  EXPECT_FALSE(single.clip_to_view);
  EXPECT_TRUE(anatomy.clip_to_view);
  // A mesh replaces the base's procedural organ (no "organ": null needed).
  std::filesystem::copy_file(bundled_mesh_file("sphere.stl"), directory_ / "sphere.stl");
  const SceneConfig meshed = load_scene(write("meshed.json", R"({"base": "anatomy", "object": {"mesh": "sphere.stl"}})"));
  EXPECT_EQ(meshed.organ_seed, std::nullopt);
  EXPECT_EQ(meshed.mesh_path, (directory_ / "sphere.stl").lexically_normal().string());
}

TEST_F(CopiedScene, TheReadmesOwnMeshScenesLoad) {
  // README.md, "Your own mesh", step 4: each scene written there loads as it stands beside a mesh
  // of the name it gives; the first builds on the anatomy scene (its biplane probe).
  std::ifstream in((std::filesystem::path(bundled_scenes_directory()) / "../README.md").lexically_normal());
  std::vector<std::string> scenes;
  std::string line, block;
  while (std::getline(in, line)) {
    if (line.rfind("       { ", 0) == 0) block = line;
    else if (!block.empty() && line.rfind("         ", 0) == 0) block += "\n" + line;
    else if (!block.empty()) scenes.push_back(block), block.clear();
  }
  ASSERT_EQ(scenes.size(), 2u);
  std::filesystem::copy_file(bundled_mesh_file("kidney.stl"), directory_ / "my_organ.stl");
  const SceneConfig on_anatomy = load_scene(write("a.json", scenes[0]));
  EXPECT_EQ(on_anatomy.extra_planes.size(), 1u);
  EXPECT_EQ(on_anatomy.law.gain, 0.5);
  EXPECT_EQ(on_anatomy.organ_seed, std::nullopt);
  EXPECT_EQ(on_anatomy.mesh_path, (directory_ / "my_organ.stl").string());
  const SceneConfig own = load_scene(write("b.json", scenes[1]));
  EXPECT_TRUE(own.extra_planes.empty());
  EXPECT_EQ(own.mesh_scale, 0.001);
}

TEST_F(CopiedScene, ABasesFilesStayRelativeToTheBase) {
  // A base in another folder names its mesh beside itself; the scene building on it, elsewhere,
  // still finds that mesh.
  std::filesystem::create_directories(directory_ / "lab");
  std::filesystem::copy_file(bundled_mesh_file("sphere.stl"), directory_ / "lab" / "organ.stl");
  write("lab/base.json", R"({"name": "lab", "object": {"mesh": "organ.stl"}, "target_pose": [0, 0, 0, 0, 0, 0]})");
  const SceneConfig c = load_scene(write("child.json", R"({"base": "lab/base.json", "servo": {"gain": 0.4}})"));
  EXPECT_EQ(c.mesh_path, (directory_ / "lab" / "organ.stl").lexically_normal().string());
  EXPECT_EQ(c.name, "child");
  EXPECT_EQ(c.law.gain, 0.4);
  // The same scene named by a path relative to the working directory: the base's mesh still.
  const SceneConfig relative = load_scene(std::filesystem::relative(path("child.json")).string());
  EXPECT_EQ(std::filesystem::absolute(relative.mesh_path).lexically_normal(), (directory_ / "lab" / "organ.stl").lexically_normal());
  // A procedural organ over a millimetre mesh's base: the base's scale goes with its mesh.
  write("lab/mm.json", R"({"object": {"mesh": "organ.stl", "mesh_scale": 0.001}, "target_pose": [0, 0, 0, 0, 0, 0]})");
  const SceneConfig organ = load_scene(write("organ.json", R"({"base": "lab/mm.json", "object": {"organ": {"seed": 2}}})"));
  EXPECT_EQ(organ.organ_seed, 2u);
  EXPECT_EQ(organ.mesh_scale, 1.0);
}

TEST_F(CopiedScene, AMissingOrCircularBaseIsNamed) {
  const std::string lost = write("lost.json", R"({"base": "no-such-scene"})");
  EXPECT_EQ(test::input_error_of([&] { load_scene(lost); })
                .rfind(lost + ": base = \"no-such-scene\": expected a bundled scene's name (not found at ", 0),
            0u);
  // A path is a file beside the scene, never one relative to the working directory.
  const std::string astray = write("astray.json", R"({"base": "lab/none.json"})");
  EXPECT_EQ(test::input_error_of([&] { load_scene(astray); })
                .rfind(astray + ": base = \"lab/none.json\": expected an existing scene file (not found at " +
                           (directory_ / "lab/none.json").lexically_normal().string(), 0),
            0u);
  write("a.json", R"({"base": "b.json"})");
  const std::string b = write("b.json", R"({"base": "a.json"})");
  EXPECT_NE(test::input_error_of([&] { load_scene(b); }).find("a cycle of bases"), std::string::npos);
  const std::string bad = write("bad.json", R"({"base": 3})");
  EXPECT_EQ(test::input_error_of([&] { load_scene(bad); }).rfind(bad + ": base = 3: expected", 0), 0u);
}

TEST(Scene, SettingsThatCannotActAreNamed) {
  const SceneConfig model_free = load_scene("asymmetric-model-free");  // a velocity move-away
  EXPECT_NE(inactive_setting(model_free, "start.offset").find("start.mode is \"velocity\""), std::string::npos);
  EXPECT_EQ(inactive_setting(model_free, "start.velocity"), "");
  EXPECT_EQ(inactive_setting(model_free, "odometry.translation_bias"), "");
  const SceneConfig model_based = load_scene("asymmetric");  // exact contours, a jump to an offset
  EXPECT_NE(inactive_setting(model_based, "odometry.translation_bias").find("servo.normals is \"mesh\""),
            std::string::npos);
  EXPECT_NE(inactive_setting(model_based, "estimator").find("servo.normals"), std::string::npos);
  EXPECT_NE(inactive_setting(model_based, "start.iterations").find("start.mode is \"offset\""), std::string::npos);
  EXPECT_NE(inactive_setting(model_based, "sensing.polar_angles").find("exact"), std::string::npos);
  EXPECT_EQ(inactive_setting(model_based, "start.offset"), "");
  EXPECT_EQ(inactive_setting(model_based, "servo.gain"), "");
  EXPECT_EQ(inactive_setting(model_based, "start.offsets"), "");  // another key, not a child
  // B-mode sensing: the image and the snake's fields act only with it, the noise model only without.
  EXPECT_NE(inactive_setting(model_based, "sensing.bmode.tgc_db_cm_mhz").find("sensing.source is \"geometry\""),
            std::string::npos);
  EXPECT_NE(inactive_setting(model_based, "sensing.snake").find("sensing.source"), std::string::npos);
  const SceneConfig bmode = load_scene("soft-tissue-bmode");
  EXPECT_EQ(inactive_setting(bmode, "sensing.bmode.tgc_db_cm_mhz"), "");
  EXPECT_EQ(inactive_setting(bmode, "sensing.snake.edge_locator"), "");
  EXPECT_NE(inactive_setting(bmode, "sensing.noise_sigma").find("sensing.source is \"bmode\""), std::string::npos);
  EXPECT_NE(inactive_setting(bmode, "sensing.dropout").find("noise model"), std::string::npos);
  EXPECT_EQ(inactive_setting(bmode, "sensing.smoothing_half_window"), "");
}

TEST(Scene, AProceduralOrganStandsInForAMeshFile) {
  const SceneConfig c = load_scene("anatomy", {"object.organ.seed=3", "arm.mode=kinematic"});
  ASSERT_TRUE(c.organ_seed);
  EXPECT_EQ(*c.organ_seed, 3u);
  EXPECT_TRUE(c.mesh_path.empty());
  EXPECT_TRUE(c.target_rule);
  const SceneModel model(c);
  const sim::TriangleMesh organ = sim::make_organ_shape(3, c.organ);
  EXPECT_EQ(model.mesh.face_count(), static_cast<int>(organ.faces.size()));
  EXPECT_NEAR((model.mesh.upper() - model.mesh.lower()).maxCoeff(), 0.060, 1e-9);
  // The resolved scene round-trips, and a mesh file replaces the organ only when the organ goes.
  const nlohmann::json again = scene_from_json(c.to_json(), "summary.json", "/").to_json();
  for (const char* key : {"object", "target", "target_pose", "servo"}) EXPECT_EQ(again[key], c.to_json()[key]) << key;
  EXPECT_NE(test::input_error_of([] { load_scene("anatomy", {"object.mesh=\"../meshes/kidney.stl\""}); })
                .find("either object.mesh or object.organ, not both"),
            std::string::npos);
  EXPECT_EQ(load_scene("anatomy", {"object.mesh=\"../meshes/kidney.stl\"", "object.organ=null"}).organ_seed, std::nullopt);
  EXPECT_NE(test::input_error_of([] { load_scene("anatomy", {"object.organ.seed=1.5"}); }).find("a whole number"),
            std::string::npos);
}

TEST(Scene, ResolvedConfigurationRoundTrips) {
  // summary.json's "config" reloads into the same scene: what `usvs render` relies on.
  const SceneConfig a = load_scene("asymmetric", {"servo.gain=0.3", "arm.mode=kinematic"});
  const SceneConfig b = scene_from_json(a.to_json(), "summary.json", "/");
  nlohmann::json ja = a.to_json(), jb = b.to_json();
  // Poses pass through a rotation matrix: equal to rounding.
  for (auto* path : {"/target_pose", "/start/offset"}) {
    const nlohmann::json::json_pointer p(path);
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(ja[p][k].get<double>(), jb[p][k].get<double>(), 1e-14) << path;
    ja[p] = jb[p] = nullptr;
  }
  EXPECT_EQ(ja.dump(), jb.dump());
  EXPECT_EQ(b.source, a.source);
}

TEST(Scene, TheEccentricityVectorsFeaturesGoByItsNames) {
  // The anatomy scene drives on the eccentricity vector; its features are named in that set, and
  // the resolved scene (summary.json's config) reloads with them.
  const SceneConfig anatomy = load_scene("anatomy");
  EXPECT_EQ(anatomy.feature_set.orientation, servo::Orientation::eccentricity_vector);
  EXPECT_EQ(anatomy.to_json()["servo"]["features"], "xg,yg,ecc_cos,sqrt_a,ecc_sin");
  EXPECT_EQ(scene_from_json(anatomy.to_json(), "summary.json", "/").law.features, anatomy.law.features);
  // A scene built on it that names alpha must turn the orientation back to the angle form.
  const std::string error = test::input_error_of([] { load_scene("anatomy", {"servo.features=xg,yg,alpha,sqrt_a"}); });
  EXPECT_NE(error.find("servo.features = 'xg,yg,alpha,sqrt_a': expected a comma-separated subset of xg, yg, ecc_cos, "
                       "sqrt_a, ecc_sin, phi2 (servo.orientation eccentricity_vector)"),
            std::string::npos)
      << error;
  EXPECT_NO_THROW(load_scene("anatomy", {"servo.orientation=angle", "servo.features=xg,yg,alpha,sqrt_a"}));
  // The single-plane scene built on it keeps the paper's angle form.
  EXPECT_EQ(load_scene("anatomy-single-plane").feature_set.orientation, servo::Orientation::angle);
}

}  // namespace
}  // namespace usvs::bench
