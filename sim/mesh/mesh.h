// A closed, oriented triangle mesh and the face adjacency the slicer walks.
// Units: metres, in the object frame {O}. Faces are counter-clockwise seen from outside, so
// face normals point out of the object.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace usvs::sim {

// A plain triangle soup or indexed mesh, as it comes from a file or a generator.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> faces;
};

// What is wrong with a mesh that is not a closed 2-manifold; all counts are zero for a good one.
struct ManifoldReport {
  int open_edges = 0;           // edges used by one face only
  int non_manifold_edges = 0;   // edges used by three or more faces
  int misoriented_edges = 0;    // edges whose two faces run them the same way
  int degenerate_faces = 0;     // faces with repeated vertices or ~zero area
  int duplicate_faces = 0;      // faces with the same three vertices as another
  int non_finite_vertices = 0;  // NaN or infinite coordinates
  bool closed_manifold() const {
    return open_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0 &&
           degenerate_faces == 0 && duplicate_faces == 0 && non_finite_vertices == 0;
  }
  // e.g. "12 open edges, 3 degenerate faces"; "closed 2-manifold" when all counts are zero.
  std::string describe() const;
};

// Merges vertices closer than `tolerance` (metres) and re-indexes the faces; STL stores no shared
// vertices, so without this no two faces would be adjacent. Deterministic (sorted grid hashing).
TriangleMesh weld_vertices(const TriangleMesh& mesh, double tolerance);

// Counts every defect of `mesh` against a closed, consistently oriented 2-manifold.
ManifoldReport check_manifold(const TriangleMesh& mesh);

// Enclosed volume (divergence theorem); positive when faces are oriented outward.
double signed_volume(const TriangleMesh& mesh);

// The read-only mesh model the slicer needs: validated geometry plus adjacency, built once and
// shared by every episode and thread. Construction throws usvs::InputError naming `source`
// (a file name or generator name) when the mesh is not a closed 2-manifold; an inward-oriented
// mesh is flipped so that normals point out.
class SlicingMesh {
 public:
  SlicingMesh(TriangleMesh mesh, const std::string& source);

  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  const std::vector<std::array<int, 3>>& faces() const { return faces_; }
  // Unit outward normal of face f.
  const Eigen::Vector3d& face_normal(int f) const { return normals_[f]; }
  // The face across edge k of face f, where edge k runs from vertex k to vertex (k+1)%3.
  int neighbor(int f, int k) const { return neighbors_[f][k]; }
  int face_count() const { return static_cast<int>(faces_.size()); }
  // Axis-aligned bounds of the vertices.
  const Eigen::Vector3d& lower() const { return lower_; }
  const Eigen::Vector3d& upper() const { return upper_; }
  double volume() const { return volume_; }

 private:
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<Eigen::Vector3d> normals_;
  std::vector<std::array<int, 3>> neighbors_;
  Eigen::Vector3d lower_, upper_;
  double volume_ = 0;
};

}  // namespace usvs::sim
