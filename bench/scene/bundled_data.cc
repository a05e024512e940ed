#include "bench/scene/bundled_data.h"

#include <dlfcn.h>
#include <link.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

bool holds_scenes(const fs::path& folder) {
  std::error_code ec;
  return fs::is_directory(folder / "scenes", ec);
}

// The file of the executable or shared object this function was linked into. dladdr names the
// main program by its argv[0] (maybe relative, maybe a bare name found on PATH), so the main
// program is taken from /proc/self/exe instead.
fs::path binary_containing_this_code() {
  Dl_info info{};
  link_map* map = nullptr;
  if (dladdr1(reinterpret_cast<void*>(&binary_containing_this_code), &info, reinterpret_cast<void**>(&map),
              RTLD_DL_LINKMAP) == 0)
    return {};
  std::error_code ec;
  if (map == nullptr || map->l_name == nullptr || map->l_name[0] == '\0') return fs::read_symlink("/proc/self/exe", ec);
  return fs::weakly_canonical(info.dli_fname, ec);
}

// share/usvs relative to the folder of an installed binary (set by CMake from the install layout:
// from bin/ for the program, from lib/python3/dist-packages/usvs/ for the extension module), when
// it is there.
fs::path installed_data_directory() {
  const fs::path binary = binary_containing_this_code();
  if (binary.empty()) return {};
  for (const char* relative : {USVS_DATA_FROM_BINDIR, USVS_DATA_FROM_PYTHONDIR}) {
    const fs::path candidate = (binary.parent_path() / relative).lexically_normal();
    if (holds_scenes(candidate)) return candidate;
  }
  return {};
}

}  // namespace

std::string bundled_data_directory() {
  if (const char* env = std::getenv("USVS_DATA"); env != nullptr && env[0] != '\0') {
    if (!holds_scenes(env))
      throw InputError("environment", "USVS_DATA", "\"" + std::string(env) + "\"",
                       "a usvs data folder holding scenes/, meshes/ and suites/ (e.g. PREFIX/share/usvs), or unset");
    return fs::path(env).lexically_normal().string();
  }
  if (const fs::path installed = installed_data_directory(); !installed.empty()) return installed.string();
  return USVS_SOURCE_DIR;
}

std::string bundled_scenes_directory() { return (fs::path(bundled_data_directory()) / "scenes").string(); }
std::string bundled_meshes_directory() { return (fs::path(bundled_data_directory()) / "meshes").string(); }
// Installed: share/usvs/suites; in a source tree: bench/suites.
std::string bundled_suites_directory() {
  const fs::path root = bundled_data_directory();
  std::error_code ec;
  if (fs::is_directory(root / "suites", ec) || !fs::is_directory(root / "bench" / "suites", ec))
    return (root / "suites").string();
  return (root / "bench" / "suites").string();
}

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
