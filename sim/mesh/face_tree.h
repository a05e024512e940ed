// A bounding-volume hierarchy over the faces of a SlicingMesh, built once per mesh and shared
// read-only: it answers "which faces does this plane touch" without visiting the whole mesh.
//
// Compact by design, for CT-sized meshes (millions of faces): flat arrays, float boxes rounded
// outwards, 32-bit indices, leaves of up to kLeafFaces faces, about 20 bytes a face in all. CGAL's
// AABB_tree, which this replaces, stored each triangle (72 bytes) and a double box with two
// pointers per node (64 bytes): ~140 bytes a face, 280 MB at 2 million faces.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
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
  // [v_min, v_max]; u, v, normal orthonormal (object frame). With a thickness, the box of the
  // points origin + a u + b v + c normal with c in [-thickness, thickness].
  struct PlaneWindow {
    Eigen::Vector3d origin, normal, u, v;
    double u_min, u_max, v_min, v_max;
    double thickness = 0;
  };
  // Calls `visit` on the faces whose box meets the window (a superset of the faces whose
  // triangle meets it; `visit` decides) until it returns true; returns whether it did. The cheap
  // question "does anything else cross the image?": an early exit at the first hit and no list.
  // A template: the visitor is inlined into the traversal.
  template <class Visit>
  bool find_face_near_window(const PlaneWindow& window, Visit&& visit) const;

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

  // Depth-first over the nodes whose box passes box_meets(centre, half), calling visit(face) on
  // their leaves' faces until it returns true; returns whether it did.
  template <class BoxTest, class Visit>
  bool visit_faces(BoxTest&& box_meets, Visit&& visit) const;
  // A node's box as centre and half-extents, in double.
  static void box_of(const Node& node, Eigen::Vector3d& centre, Eigen::Vector3d& half) {
    for (int a = 0; a < 3; ++a) {
      centre[a] = 0.5 * (static_cast<double>(node.lower[a]) + node.upper[a]);
      half[a] = 0.5 * (static_cast<double>(node.upper[a]) - node.lower[a]);
    }
  }
  // The relative slack of the box test: the test's own rounding (a few ulps of its terms) must
  // never reject a box the plane touches; the leaves decide exactly anyway.
  static constexpr double kBoxTestSlack = 1e-12;

  const SlicingMesh& mesh_;
  std::vector<Node> nodes_;
  std::vector<std::int32_t> order_;
};

template <class BoxTest, class Visit>
bool FaceTree::visit_faces(BoxTest&& box_meets, Visit&& visit) const {
  // The tree is balanced (depth ~log2(F / kLeafFaces) + 1): 64 levels hold any int-sized mesh.
  std::int32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    Eigen::Vector3d centre, half;
    box_of(node, centre, half);
    if (!box_meets(centre, half)) continue;
    if (node.count == 0) {
      stack[top++] = node.first;
      stack[top++] = node.first + 1;
      continue;
    }
    for (std::int32_t i = node.first; i < node.first + node.count; ++i)
      if (visit(static_cast<int>(order_[i]))) return true;
  }
  return false;
}

template <class Visit>
bool FaceTree::find_face_near_window(const PlaneWindow& window, Visit&& visit) const {
  const Eigen::Vector3d abs_normal = window.normal.cwiseAbs(), abs_u = window.u.cwiseAbs(), abs_v = window.v.cwiseAbs();
  // A box's centre c and half-extent h reach [d - r, d + r] along an axis a, d = a.(c - o),
  // r = |a|.h: it misses the window when [d - r, d + r] misses [a_min, a_max] along one of the
  // window's three axes (with faces_meeting_plane's relative slack, outwards).
  const auto reaches = [](double distance, double reach, double low, double high) {
    const double slack = kBoxTestSlack * (std::abs(distance) + reach + std::abs(low) + std::abs(high));
    return distance + reach >= low - slack && distance - reach <= high + slack;
  };
  return visit_faces(
      [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
        const Eigen::Vector3d offset = centre - window.origin;
        return reaches(window.normal.dot(offset), abs_normal.dot(half), -window.thickness, window.thickness) &&
               reaches(window.u.dot(offset), abs_u.dot(half), window.u_min, window.u_max) &&
               reaches(window.v.dot(offset), abs_v.dot(half), window.v_min, window.v_max);
      },
      visit);
}

}  // namespace usvs::sim
