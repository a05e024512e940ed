// `usvs mesh info` and `usvs mesh repair`: what a user's mesh file is, and a closed copy of it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sim/mesh/mesh_info.h"
#include "sim/mesh/mesh_repair.h"

namespace usvs::bench {

// {"file", "faces", "vertices", "bounds": {"lower", "upper"}, "centre", "size" (three sides),
//  "longest_side", "volume", "closed", "defects": {open_edges, ...}, "describe",
//  "suggested_mesh_scale", "unit_reason"}; lengths in the file's units times `scale`.
nlohmann::json mesh_info_json(const sim::MeshInfo& info, const std::string& file, double scale);

// The same as lines for a reader, ending with what to do next when the mesh is not usable as is.
std::string mesh_info_text(const sim::MeshInfo& info, const std::string& file, double scale);

// Reads `in` (file units kept), repairs it, writes `out` and prints what was done. Returns 0 when
// the output is a closed 2-manifold, 2 (after writing it) when it is not, saying why.
int mesh_repair_command(const std::string& in, const std::string& out, const sim::MeshRepairOptions& options);

}  // namespace usvs::bench
