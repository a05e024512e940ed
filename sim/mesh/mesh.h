// A closed, oriented triangle mesh and the face adjacency the slicer walks.
// Units: metres, in the object frame {O}. Faces are counter-clockwise seen from outside, so
// face normals point out of the object.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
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

// Welds vertices one at a time, in the order they are added: each joins the first earlier
// representative within `tolerance` (metres) met in its grid cell or the neighbour cells its
// tolerance ball reaches, probed in a fixed order, or becomes a representative itself; so the
// result depends only on the input order. A point equal to one of the recently added points
// takes that point's representative straight from a small cache (STL repeats every corner about
// six times, mostly within a few faces), which saves the table's cache misses and keeps the
// copies of one corner together. Non-finite points are kept apart (check_manifold reports
// them). A tolerance <= 0 merges exact duplicates only. Memory: the representatives plus a flat
// table of 32-bit indices (no per-vertex heap objects), so that a file reader can weld a CT-sized
// mesh while streaming it, without ever holding the unwelded triangle soup.
class VertexWelder {
 public:
  explicit VertexWelder(double tolerance, std::size_t expected_vertices = 0);
  // The index of p's representative among the vertices added so far (p's own when new).
  int add(const Eigen::Vector3d& p);
  // The representatives, in index order; the welder is empty afterwards.
  std::vector<Eigen::Vector3d> take_vertices();

 private:
  using Cell = std::array<std::int64_t, 3>;
  Cell cell_of(const Eigen::Vector3d& p) const;
  std::size_t slot_of(const Cell& c) const;
  void insert(int representative, const Cell& cell);
  int find_or_add(const Eigen::Vector3d& p);  // the grid search (add() checks the recent points first)

  double cell_size_, tolerance_, tolerance_squared_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::int32_t> slots_;  // open addressing, linear probing; -1 empty
  std::size_t finite_count_ = 0;
  // Direct-mapped, by the point's bits: 16k entries of 32 bytes, in the L2 cache.
  struct Recent {
    Eigen::Vector3d point = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    std::int32_t representative = -1;
  };
  static constexpr std::size_t kRecentEntries = 1 << 14;
  std::vector<Recent> recent_;
};

// Appends `face` (welded indices) to `faces` unless two of its corners welded together: such a
// face is a sliver thinner than the tolerance and would break the edge structure of an otherwise
// closed surface. Returns whether it was appended.
bool append_unless_collapsed(const std::array<int, 3>& face, std::vector<std::array<int, 3>>& faces);

// Merges vertices closer than `tolerance` (metres) and re-indexes the faces (VertexWelder, in
// vertex order; faces that collapse are dropped); STL stores no shared vertices, so without this
// no two faces would be adjacent.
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
  // Unit outward normal of face f, computed on demand: the slicer asks for the few hundred faces
  // of a section, and not storing them saves 24 bytes a face.
  Eigen::Vector3d face_normal(int f) const;
  // The face across edge k of face f, where edge k runs from vertex k to vertex (k+1)%3.
  int neighbor(int f, int k) const { return neighbors_[f][k]; }
  int face_count() const { return static_cast<int>(faces_.size()); }
  // Axis-aligned bounds of the vertices.
  const Eigen::Vector3d& lower() const { return lower_; }
  const Eigen::Vector3d& upper() const { return upper_; }
  double volume() const { return volume_; }
  // Bytes held by the arrays above (vertices, faces, adjacency): about 36 bytes a face.
  std::size_t memory_bytes() const;

 private:
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<std::array<int, 3>> neighbors_;
  Eigen::Vector3d lower_, upper_;
  double volume_ = 0;
};

}  // namespace usvs::sim
