#include "sim/mesh/face_tree.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <iterator>

namespace usvs::sim {
namespace {

// Plain double arithmetic: the tree only proposes candidate faces. MeshSlicer decides with its own
// sign test which faces straddle the plane, and walks each contour through the mesh's adjacency
// from any one of them, so a face misjudged by a rounding error is found by the walk anyway;
// only a contour all of whose faces the tree misjudges (one of rounding-error size, a plane
// grazing a vertex) could be missed. Epick's filtered predicates cost ~3x more per box test.
using Kernel = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<Kernel::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Kernel::Point_3 to_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

struct FaceTree::Impl {
  Triangles triangles;
  Tree tree;
};

FaceTree::FaceTree(const SlicingMesh& mesh) : impl_(std::make_unique<Impl>()) {
  const auto& v = mesh.vertices();
  impl_->triangles.reserve(mesh.faces().size());
  for (const auto& f : mesh.faces())
    impl_->triangles.emplace_back(to_point(v[f[0]]), to_point(v[f[1]]), to_point(v[f[2]]));
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
}

FaceTree::~FaceTree() = default;

std::vector<int> FaceTree::faces_meeting_plane(const Eigen::Vector3d& origin,
                                               const Eigen::Vector3d& normal) const {
  const Kernel::Plane_3 plane(to_point(origin), Kernel::Vector_3(normal.x(), normal.y(), normal.z()));
  std::vector<Primitive::Id> hits;
  impl_->tree.all_intersected_primitives(plane, std::back_inserter(hits));
  std::vector<int> faces;
  faces.reserve(hits.size());
  for (const auto& id : hits)
    faces.push_back(static_cast<int>(std::distance(impl_->triangles.cbegin(), id)));
  std::sort(faces.begin(), faces.end());
  return faces;
}

}  // namespace usvs::sim
