// A bounding-volume hierarchy over the faces of a SlicingMesh, built once per mesh and shared
// read-only: it answers "which faces does this plane touch" without visiting the whole mesh.
//
// Compact by design, for CT-sized meshes (millions of faces): flat arrays, float boxes rounded
// outwards, 32-bit indices, leaves of up to kLeafFaces faces, about 20 bytes a face in all. CGAL's
// AABB_tree, which this replaces, stored each triangle (72 bytes) and a double box with two
// pointers per node (64 bytes): ~140 bytes a face, 280 MB at 2 million faces.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

class FaceTree {
 public:
  static constexpr int kLeafFaces = 4;

  // `mesh` must outlive the tree.
  explicit FaceTree(const SlicingMesh& mesh);
  FaceTree(const FaceTree&) = delete;
  FaceTree& operator=(const FaceTree&) = delete;

  // Indices of the faces whose triangle meets the plane {p : normal . (p - origin) = 0}
  // (object frame; a face touching it with a vertex counts), sorted ascending.
  std::vector<int> faces_meeting_plane(const Eigen::Vector3d& origin,
                                       const Eigen::Vector3d& normal) const;

  // A rectangle of a plane: the points origin + a u + b v with a in [u_min, u_max] and b in
  // [v_min, v_max]; u, v, normal orthonormal (object frame).
  struct PlaneWindow {
    Eigen::Vector3d origin, normal, u, v;
    double u_min, u_max, v_min, v_max;
  };
  // Calls `visit` on the faces whose box meets both the plane and the window's slab (a superset
  // of the faces whose triangle meets the window; `visit` decides) until it returns true; returns
  // whether it did. The cheap question "does anything else cross the image?": an early exit at
  // the first hit and no list, so the tree is the whole cost.
  bool find_face_near_window(const PlaneWindow& window, const std::function<bool(int face)>& visit) const;

  std::size_t node_count() const { return nodes_.size(); }
  // Bytes the tree holds (nodes and face order).
  std::size_t memory_bytes() const;

 private:
  // A leaf holds faces order_[first, first + count); an inner node (count == 0) has its two
  // children at nodes_[first] and nodes_[first + 1].
  struct Node {
    float lower[3], upper[3];
    std::int32_t first;
    std::int32_t count;
  };

  const SlicingMesh& mesh_;
  std::vector<Node> nodes_;
  std::vector<std::int32_t> order_;
};

}  // namespace usvs::sim
