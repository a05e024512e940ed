#include "bench/loop/bundled_data.h"

#include <filesystem>

namespace usvs::bench {
namespace fs = std::filesystem;

// The source tree (USVS_SOURCE_DIR, set by CMake): usvs runs from its build tree.
std::string bundled_scenes_directory() { return (fs::path(USVS_SOURCE_DIR) / "scenes").string(); }
std::string bundled_meshes_directory() { return (fs::path(USVS_SOURCE_DIR) / "meshes").string(); }
std::string bundled_suites_directory() { return (fs::path(USVS_SOURCE_DIR) / "bench" / "suites").string(); }

std::string bundled_scene_file(const std::string& name) {
  return (fs::path(bundled_scenes_directory()) / (name + ".json")).string();
}
std::string bundled_suite_file(const std::string& name) {
  return (fs::path(bundled_suites_directory()) / (name + ".json")).string();
}
std::string bundled_mesh_file(const std::string& file_name) {
  return (fs::path(bundled_meshes_directory()) / file_name).string();
}

}  // namespace usvs::bench
