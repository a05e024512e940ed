// Cuts a mesh with the probe's image plane (z = 0 of the probe frame) into closed contours.
//
// The cut is walked through the mesh's face adjacency, so its cost is O(faces crossed), not
// O(faces): from a seed face that straddles the plane, each face is entered through its edge that
// runs from above the plane to below and left through the edge that runs back up, which orients
// every contour counter-clockwise around the material (holes clockwise) because faces are
// counter-clockwise seen from outside. A vertex exactly on the plane counts as above, so every
// straddling face has exactly one entry and one exit and the contours close.
// Seeds come from the AABB tree (every component, any plane) or from the previous frame's cut
// (temporal coherence: a short walk from last frame's faces), see MeshSlicer::slice_near.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "servo/section.h"
#include "sim/imaging/imager.h"
#include "sim/mesh/face_tree.h"
#include "sim/mesh/mesh.h"

namespace usvs::sim {

// The faces each contour of a section runs through, in contour order.
using ContourFaces = std::vector<std::vector<int>>;

// The section of one plane: contours in the probe frame (segment k of contour c lies on face
// faces[c][k], whose outward normal is contours[c].normals[k], in the probe frame).
struct PlaneSection {
  servo::Section contours;
  ContourFaces faces;
  bool empty() const { return contours.empty(); }
  int segment_count() const;
};

// Read-only: one per mesh, shared by every episode and thread. `mesh` must outlive it.
class MeshSlicer {
 public:
  explicit MeshSlicer(const SlicingMesh& mesh);

  // The whole section of the image plane of the probe pose X_OS (probe frame in object frame).
  PlaneSection slice(const Eigen::Isometry3d& X_OS) const;

  // The same section, seeded from `previous` (the faces of the cut of a nearby plane): each
  // previous contour is followed to the new plane by a short walk over the mesh. Falls back to
  // slice() when a contour cannot be followed. A component born between the two planes (the
  // plane passing a local extremum of the surface) is not in it: crosses_elsewhere_in_view
  // finds one, at the image where it appears.
  PlaneSection slice_near(const Eigen::Isometry3d& X_OS, const ContourFaces& previous) const;

  // True when the plane of X_OS crosses a face on none of `section`'s contours with its
  // crossing segment inside the probe's field of view: another component shows in the image.
  // `section` is a cut of this slicer's mesh (its faces index this mesh's).
  // The face tree's box test prunes to the field of view and stops at the first such face, so
  // it costs a fraction of slice() (bench/perf/sensing_benchmark.cc, BM_SplitCheck).
  bool crosses_elsewhere_in_view(const Eigen::Isometry3d& X_OS, const PlaneSection& section,
                                 const ProbeGeometry& probe) const;

  const SlicingMesh& mesh() const { return mesh_; }
  const FaceTree& tree() const { return tree_; }

 private:
  struct Plane;
  // Walks the contour through a straddling seed face; appends it to `out`. `expected_segments`
  // only sizes the buffers.
  void walk_contour(const Plane& plane, int seed, size_t expected_segments,
                    PlaneSection& out) const;
  // From `face`, steps across edges toward the plane until a straddling face; -1 if stuck.
  int descend_to_plane(const Plane& plane, int face) const;
  bool straddles(const Plane& plane, int face) const;

  const SlicingMesh& mesh_;
  FaceTree tree_;
};

}  // namespace usvs::sim
