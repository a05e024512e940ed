// Closing and orienting a mesh that is almost a closed surface, as meshes exported from CT
// segmentation often are (`usvs mesh repair`). CGAL's Polygon Mesh Processing does the work;
// its types stay inside mesh_repair.cc.
//
// The steps, in order: the polygon soup is cleaned (duplicate points merged; degenerate,
// duplicate and unused elements removed), oriented consistently (a vertex where the surface is
// not manifold is split), and made a halfedge mesh; coincident borders are stitched, and a border
// that touches itself at a vertex is split there into simple holes; every hole of at most
// `max_hole_edges` border edges is triangulated (one CGAL cannot triangulate stays open); a
// closed result is oriented outward (orient_to_bound_a_volume; an open one keeps the soup step's
// consistent orientation). Self-intersections are not removed.
#pragma once

#include <string>
#include <vector>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

struct MeshRepairOptions {
  int max_hole_edges = 500;  // holes with more border edges stay open (a cut-off end, not a gap)
};

struct MeshRepairReport {
  ManifoldReport before, after;      // check_manifold of the input and of the output
  std::size_t faces_before = 0, faces_after = 0;
  std::size_t stitched_edges = 0;    // border halfedge pairs joined
  int holes_filled = 0;
  std::vector<int> holes_left;       // border edges of each hole left open (larger than the option)
  bool reoriented = false;           // an inward closed input came out outward
  bool closed() const { return after.closed_manifold(); }
  // One line: what was done and, when the output is still not closed, why.
  std::string describe(const MeshRepairOptions& options) const;
};

// Repairs `mesh` as above; `report` (when given) says what was done.
TriangleMesh repair_mesh(const TriangleMesh& mesh, const MeshRepairOptions& options = {},
                         MeshRepairReport* report = nullptr);

}  // namespace usvs::sim
