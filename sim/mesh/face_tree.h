// An AABB tree over the faces of a SlicingMesh (CGAL), built once per mesh and shared read-only:
// it answers "which faces does this plane touch" without visiting the whole mesh. CGAL types
// stay inside face_tree.cc, the one translation unit that pays CGAL's compile time.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

class FaceTree {
 public:
  // `mesh` must outlive the tree.
  explicit FaceTree(const SlicingMesh& mesh);
  ~FaceTree();
  FaceTree(const FaceTree&) = delete;
  FaceTree& operator=(const FaceTree&) = delete;

  // Indices of the faces whose triangle meets the plane {p : normal . (p - origin) = 0}
  // (object frame), sorted ascending.
  std::vector<int> faces_meeting_plane(const Eigen::Vector3d& origin,
                                       const Eigen::Vector3d& normal) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usvs::sim
