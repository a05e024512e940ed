// Where the data that ships with usvs lives: the bundled scenes (scenes/), meshes (meshes/) and
// suites (bench/suites/). One place, so that every loader resolves a bundled name the same way and
// a scene copied out of the tree still finds the arm and mesh it names.
#pragma once

#include <string>

namespace usvs::bench {

std::string bundled_scenes_directory();
std::string bundled_meshes_directory();
std::string bundled_suites_directory();

// The bundled file of a name: scenes/NAME.json, bench/suites/NAME.json, meshes/FILE (FILE with
// its extension, e.g. kidney.stl). The path is returned whether or not the file exists.
std::string bundled_scene_file(const std::string& name);
std::string bundled_suite_file(const std::string& name);
std::string bundled_mesh_file(const std::string& file_name);

}  // namespace usvs::bench
