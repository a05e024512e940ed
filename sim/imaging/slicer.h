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
#include <array>
#include <cstdint>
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

class MeshSlicer;

// What MeshSlicer::crosses_elsewhere_in_view keeps from one call to the next for one image plane:
// one per plane and episode (never shared between threads), so that the slicer stays shared and
// read-only.
//
// The faces within a reach of the field of view (its rectangle grown by the reach in the plane
// and out of it: the region) are gathered from the face tree, with their vertices copied into a
// compact array. While the field of view stays inside the region, every face it can meet is among
// them: a call computes the heights of those vertices above its plane (a sequential pass in
// float) and tests exactly, in double as the walk does, only the faces whose float heights could
// straddle the plane. The answer is the same as the tree's, face for face.
//
// The faces are held in bands of their clearance (0 for those that met the gathering plane, else
// the height of their nearest vertex above or below it), and their vertices numbered in the same
// order. A point's height changes from the gathering plane to a later one by
// n.(o0 - o) + (n - n0).(p - o0), at most the drift |n.(o0 - o)| + |n - n0| max|p - o0| (o, n the
// planes' origins and normals): a face whose clearance exceeds it keeps every vertex on its side
// and cannot straddle, so a call reads only the bands up to the drift and their vertices. Near a
// still pose that is little more than the section's own faces.
//
// The pass costs about what a descent of the tree costs when the region holds a band of a few
// faces around the section, so the reach is MeshSlicer::kNearbyReachEdges mean edges; and a
// gather pays off only over several calls, so the faces are gathered only while the field of
// view moves less than 1 / kImagesPerGather of the reach from one call to the next (converging,
// tracking a slow organ); faster, each call descends the tree.
class NearbyFaces {
 public:
  static constexpr double kImagesPerGather = 8;
  static constexpr int kBands = 16;  // the crossing faces, then clearances in (0, reach] in kBands - 1
  void clear() { *this = NearbyFaces(); }
  // How many times the faces were gathered from the tree, how many are held, and how many calls
  // were answered from them and from the tree.
  long gathers() const { return gathers_; }
  std::size_t size() const { return faces_.size(); }
  long images_from_faces() const { return images_from_faces_; }
  long images_from_tree() const { return images_from_tree_; }
  // Of the calls answered from the faces, those that read fewer bands than all.
  long images_pruned() const { return images_pruned_; }

 private:
  friend class MeshSlicer;
  struct Face {
    int index;                   // in the mesh
    std::array<int, 3> corners;  // in points_
  };
  std::uint64_t slicer_id_ = 0;  // MeshSlicer::id_ of the slicer gathered from (its nearby_reach()); 0: none
  Eigen::Isometry3d X_OS_ = Eigen::Isometry3d::Identity();  // the plane they were gathered at
  ProbeGeometry probe_;
  std::vector<Face> faces_;                    // by band
  std::array<int, kBands + 1> band_begin_{};   // band b is faces_[band_begin_[b], band_begin_[b + 1])
  std::array<int, kBands> band_points_end_{};  // bands 0 .. b use points_[0, band_points_end_[b])
  std::vector<Eigen::Vector3f> points_;  // the faces' vertices less the plane's origin, object frame
  double radius_ = 0;                     // the largest |point|, in double
  std::vector<float> heights_;            // the last call's heights of points_
  bool seen_ = false;                     // a call before this one, at X_previous_
  Eigen::Isometry3d X_previous_ = Eigen::Isometry3d::Identity();
  long gathers_ = 0, images_from_faces_ = 0, images_from_tree_ = 0, images_pruned_ = 0;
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
  // The same answer for a sequence of images of one plane, from the faces near the field of view
  // that `nearby` holds while the probe moves slowly (sensing_benchmark, BM_SplitLook*).
  bool crosses_elsewhere_in_view(const Eigen::Isometry3d& X_OS, const PlaneSection& section,
                                 const ProbeGeometry& probe, NearbyFaces& nearby) const;
  // NearbyFaces' reach in mean edge lengths of the mesh.
  static constexpr double kNearbyReachEdges = 2;
  double nearby_reach() const { return kNearbyReachEdges * mean_edge_; }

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
  // True when `face` straddles the plane with its crossing segment in the field of view.
  bool crosses_in_view(const Plane& plane, int face, const ProbeGeometry& probe) const;
  // Fills `nearby` with the faces near the field of view of X_OS and their clearances.
  void gather_nearby(const Eigen::Isometry3d& X_OS, const ProbeGeometry& probe, NearbyFaces& nearby) const;

  const SlicingMesh& mesh_;
  FaceTree tree_;
  const double mean_edge_;  // over the faces' edges
  // Unique over the process (never reused, unlike an address): which slicer a NearbyFaces holds.
  const std::uint64_t id_;
};

}  // namespace usvs::sim
