// What a mesh file holds, before it is used: counts, bounds, centre, enclosed volume, what keeps
// it from being a closed 2-manifold, and the unit its size suggests (`usvs mesh info`).
#pragma once

#include <Eigen/Core>
#include <string>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

struct MeshInfo {
  std::size_t vertex_count = 0, face_count = 0;
  Eigen::Vector3d lower = Eigen::Vector3d::Zero(), upper = Eigen::Vector3d::Zero();  // axis-aligned bounds
  // The bounding box's centre: where target-search and the anatomy scenes centre a mesh.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double longest_side = 0;  // of the bounding box
  // Enclosed volume by the divergence theorem (signed_volume): meaningful for a closed mesh
  // only; negative when the faces are oriented inward (SlicingMesh flips those).
  double signed_volume = 0;
  ManifoldReport manifold;
  // The factor from the file's units to metres its size suggests (1, 0.01 or 0.001), and why.
  double suggested_scale = 1;
  std::string unit_reason;
};

// The unit a longest bounding-box side (in file units) suggests: metres when it is an anatomical
// size (5 mm to 1 m) in metres, else millimetres when it is one in millimetres (CT exports are),
// else centimetres when it is one in those, else metres (no unit explains it).
double suggested_mesh_scale(double longest_side);

// Summarises `mesh` (already scaled: lengths are in the same units as its vertices).
MeshInfo mesh_info(const TriangleMesh& mesh);

}  // namespace usvs::sim
