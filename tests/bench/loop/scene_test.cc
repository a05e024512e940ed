#include "bench/loop/scene.h"

#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace usvs::bench
