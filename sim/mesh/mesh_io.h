// Mesh files through assimp: STL (binary and ASCII), OBJ, PLY, OFF in; STL, OBJ, PLY out.
// Third-party types stay inside mesh_io.cc.
#pragma once

#include <string>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

struct MeshLoadOptions {
  double scale = 1.0;              // multiplies every coordinate (file units -> metres); > 0
  double weld_tolerance = 1e-9;    // metres, after scaling
};

// Reads, scales, welds and returns the mesh (not yet checked for manifoldness: SlicingMesh does
// that). Throws usvs::InputError naming the file for a missing or unreadable file, an unknown
// format, an empty mesh, non-finite coordinates or a bad scale.
TriangleMesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});

// Loads and validates in one step: what the CLI and the scenes use.
SlicingMesh load_slicing_mesh(const std::string& path, const MeshLoadOptions& options = {});

// Writes a mesh; the format follows the extension (.stl binary, .obj, .ply). Throws InputError
// when the file cannot be written or the extension is unknown.
void save_mesh(const TriangleMesh& mesh, const std::string& path);

}  // namespace usvs::sim
