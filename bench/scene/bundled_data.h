// Where the data that ships with usvs lives: the bundled scenes (scenes/), meshes (meshes/) and
// suites. One place, so that every loader resolves a bundled name the same way and a scene copied
// out of the tree still finds the arm and mesh it names.
//
// The data folder, first match wins:
//   1. $USVS_DATA when set: a folder holding scenes/, meshes/ and suites/ (an installed
//      share/usvs, or a copy of one; a source tree, whose suites are in bench/suites/, works too).
//      Set but not such a folder is an InputError naming the variable and the value.
//   2. The installed data beside the binary that contains this code (found with dladdr, so it is
//      the usvs program for P/bin/usvs and the extension module for
//      P/lib/python3/dist-packages/usvs/_usvs*.so): P/share/usvs, when it holds scenes/.
//   3. The source tree this library was built from (build-tree use).
#pragma once

#include <string>

namespace usvs::bench {

// The data folder chosen by the rules above (throws InputError for a bad USVS_DATA).
std::string bundled_data_directory();

std::string bundled_scenes_directory();
std::string bundled_meshes_directory();
std::string bundled_suites_directory();

// The bundled file of a name: scenes/NAME.json, suites/NAME.json, meshes/FILE (FILE with its
// extension, e.g. kidney.stl). The path is returned whether or not the file exists.
std::string bundled_scene_file(const std::string& name);
std::string bundled_suite_file(const std::string& name);
std::string bundled_mesh_file(const std::string& file_name);

}  // namespace usvs::bench
