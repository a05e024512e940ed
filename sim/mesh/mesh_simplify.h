// A coarser copy of a mesh for the parts of usvs that do not need every triangle: the MuJoCo
// model (whose STL reader takes at most 200,000 faces; the physics never touches the object,
// which only the renderer shows) and so the video. Slicing, moments and surface normals always
// use the full mesh.
//
// Why vertex clustering and not CGAL's edge collapse (Surface_mesh_simplification), which the
// plan named: measured on this project's 2-core machine, edge collapse from 500k to 100k faces
// takes 13.8 s with the Lindstrom-Turk cost and 4.7 s with the edge-length cost (and ~110 bytes a
// face of extra memory); at 2 million faces that is 25-70 s and 200+ MB before the first servo
// iteration. The copy needs no manifold guarantee (MuJoCo renders it and computes nothing from it
// that the loop reads), so the O(F) uniform-grid clustering of Rossignac & Borrel (1993), the
// scheme of VTK's vtkQuadricClustering without its quadric placement, does it in a fraction of
// a second and a few bytes a face.
#pragma once

#include <array>
#include <vector>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

// MuJoCo 2.2's STL limit, and the size of the copy the physics and the renderer get of a larger
// object (at 960x540 a copy of this size is indistinguishable from the full mesh).
constexpr int kMaxPhysicsFaces = 200000;
constexpr int kPhysicsFaceBudget = 100000;

// A copy of `mesh` with at most `face_budget` faces (and close to it): vertices are clustered on
// a uniform grid whose cell is sized to the budget, each cluster replaced by the mean of its
// vertices; faces whose corners fall into fewer than three clusters are dropped, and repeated
// faces kept once. Deterministic. Returns `mesh` itself when it is already within the budget.
// The copy keeps the orientation and the shape to within a cell (about sqrt(area / budget)),
// but may be non-manifold where the object is thinner than a cell.
TriangleMesh simplified_mesh(const std::vector<Eigen::Vector3d>& vertices,
                             const std::vector<std::array<int, 3>>& faces, int face_budget);
inline TriangleMesh simplified_mesh(const TriangleMesh& mesh, int face_budget) {
  return simplified_mesh(mesh.vertices, mesh.faces, face_budget);
}

// What the physics and the renderer get of a validated object: the mesh itself up to
// kMaxPhysicsFaces faces, else its simplified copy of about kPhysicsFaceBudget faces.
TriangleMesh physics_mesh(const SlicingMesh& mesh);

}  // namespace usvs::sim
