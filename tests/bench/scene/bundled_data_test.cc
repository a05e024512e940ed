#include "bench/scene/bundled_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>

#include "bench/scene/scene.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {
namespace fs = std::filesystem;

// Each test sets USVS_DATA as it needs and puts back what the environment had.
class BundledData : public test::TempDirTest {
 protected:
  BundledData() : TempDirTest("usvs_bundled_data_") {}
  void SetUp() override {
    TempDirTest::SetUp();
    if (const char* env = std::getenv("USVS_DATA")) saved_ = env;
    ::unsetenv("USVS_DATA");
  }
  void TearDown() override {
    if (saved_) ::setenv("USVS_DATA", saved_->c_str(), 1);
    else ::unsetenv("USVS_DATA");
    TempDirTest::TearDown();
  }

  // An installed data folder's layout (scenes/, meshes/, suites/), copied from the source tree.
  fs::path copy_of_data() const {
    const fs::path data = directory_ / "share" / "usvs";
    const fs::path source(USVS_SOURCE_DIR);
    fs::create_directories(data);
    fs::copy(source / "scenes", data / "scenes", fs::copy_options::recursive);
    fs::copy(source / "meshes", data / "meshes", fs::copy_options::recursive);
    fs::copy(source / "bench" / "suites", data / "suites", fs::copy_options::recursive);
    return data;
  }

  std::optional<std::string> saved_;
};

TEST_F(BundledData, TheBuildTreeUsesTheSourceTree) {
  // The test program is not installed: no share/usvs beside it, so the source tree is used.
  EXPECT_EQ(bundled_data_directory(), USVS_SOURCE_DIR);
  EXPECT_EQ(bundled_suites_directory(), (fs::path(USVS_SOURCE_DIR) / "bench" / "suites").string());
  EXPECT_EQ(bundled_mesh_file("kidney.stl"), (fs::path(USVS_SOURCE_DIR) / "meshes" / "kidney.stl").string());
}

TEST_F(BundledData, UsvsDataPointsToACopiedDataFolder) {
  const fs::path data = copy_of_data();
  // A scene that exists only in the copy, so that a lookup in the source tree cannot pass.
  fs::copy_file(data / "scenes" / "asymmetric.json", data / "scenes" / "only-in-the-copy.json");
  ::setenv("USVS_DATA", data.c_str(), 1);

  EXPECT_EQ(bundled_data_directory(), data.string());
  EXPECT_EQ(bundled_scenes_directory(), (data / "scenes").string());
  EXPECT_EQ(bundled_suites_directory(), (data / "suites").string());
  EXPECT_EQ(bundled_suite_file("domain"), (data / "suites" / "domain.json").string());
  const std::vector<std::string> names = bundled_scene_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "only-in-the-copy"), names.end());

  // The scene's relative mesh (../meshes/kidney.stl) and its arm (arm.xml) resolve in the copy.
  const SceneConfig config = load_scene("only-in-the-copy");
  EXPECT_EQ(config.source, (data / "scenes" / "only-in-the-copy.json").string());
  EXPECT_EQ(config.mesh_path, (data / "meshes" / "kidney.stl").string());
  EXPECT_EQ(config.mjcf_path, (data / "scenes" / "arm.xml").string());
}

TEST_F(BundledData, AFileBesideACopiedSceneFallsBackToTheDataFolder) {
  // A scene copied out of the data folder on its own finds arm.xml and the mesh in USVS_DATA.
  const fs::path data = copy_of_data();
  ::setenv("USVS_DATA", data.c_str(), 1);
  fs::create_directories(directory_ / "elsewhere");
  const fs::path scene = directory_ / "elsewhere" / "mine.json";
  fs::copy_file(data / "scenes" / "asymmetric.json", scene);
  const SceneConfig config = load_scene(scene.string());
  EXPECT_EQ(config.mesh_path, (data / "meshes" / "kidney.stl").string());
  EXPECT_EQ(config.mjcf_path, (data / "scenes" / "arm.xml").string());
}

TEST_F(BundledData, ABadUsvsDataIsAnErrorNamingIt) {
  for (const std::string& bad : {path("missing"), write("a-file", "x")}) {
    ::setenv("USVS_DATA", bad.c_str(), 1);
    const std::string message = test::input_error_of([] { bundled_data_directory(); });
    EXPECT_EQ(message, "environment: USVS_DATA = \"" + bad +
                           "\": expected a usvs data folder holding scenes/, meshes/ and suites/ (e.g. "
                           "PREFIX/share/usvs), or unset");
    EXPECT_EQ(message.find('\n'), std::string::npos);
    EXPECT_EQ(test::input_error_of([] { load_scene("asymmetric"); }), message);
  }
  // A folder without scenes/ (say, the prefix instead of PREFIX/share/usvs) is refused too.
  fs::create_directories(directory_ / "prefix" / "share" / "usvs" / "scenes");
  ::setenv("USVS_DATA", path("prefix").c_str(), 1);
  EXPECT_NE(test::input_error_of([] { bundled_scenes_directory(); }).find("USVS_DATA = \"" + path("prefix") + "\""),
            std::string::npos);
}

}  // namespace
}  // namespace usvs::bench
