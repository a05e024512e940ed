#include "sim/mesh/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>

#include "sim/core/input_error.h"

namespace usvs::sim {
namespace {

// A face can take part in edge adjacency only if its three indices are valid and distinct; other
// faces are counted as degenerate and left out of the edge analysis.
bool has_valid_distinct_indices(const std::array<int, 3>& face, int vertex_count) {
  for (int index : face) {
    if (index < 0 || index >= vertex_count) return false;
  }
  return face[0] != face[1] && face[1] != face[2] && face[0] != face[2];
}

// Twice the area below this fraction of the longest edge squared means the three vertices are
// collinear to round-off: such a face has no usable normal. Relative, so it does not depend on
// the mesh's size or units.
constexpr double kCollinearRatio = 1e-12;

bool has_usable_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double longest_squared =
      std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  const double twice_area = (b - a).cross(c - a).norm();
  return twice_area > kCollinearRatio * longest_squared;
}

// One face's use of an undirected edge {low, high}, bucketed by `low`.
struct EdgeUse {
  int high;
  int face;
  int edge;           // k: the edge runs from face vertex k to vertex (k+1)%3
  bool low_to_high;   // the direction the face runs the edge
};

// Every use of every undirected edge, grouped by edge: uses of edge {low, high} are contiguous in
// `uses`, ordered by `high` within bucket `low` (bucket `low` is uses[begin[low], begin[low+1])).
// Counting sort on the low vertex plus tiny per-vertex sorts: O(F) for bounded valence, which
// matters for the 500k-face benchmark meshes.
struct EdgeUses {
  std::vector<int> begin;
  std::vector<EdgeUse> uses;
};

EdgeUses collect_edge_uses(const TriangleMesh& mesh) {
  const int vertex_count = static_cast<int>(mesh.vertices.size());
  EdgeUses result;
  result.begin.assign(vertex_count + 1, 0);
  for (const auto& face : mesh.faces) {
    if (!has_valid_distinct_indices(face, vertex_count)) continue;
    for (int k = 0; k < 3; ++k) ++result.begin[std::min(face[k], face[(k + 1) % 3]) + 1];
  }
  for (int v = 0; v < vertex_count; ++v) result.begin[v + 1] += result.begin[v];
  result.uses.resize(result.begin[vertex_count]);
  std::vector<int> fill = result.begin;
  for (int f = 0; f < static_cast<int>(mesh.faces.size()); ++f) {
    const auto& face = mesh.faces[f];
    if (!has_valid_distinct_indices(face, vertex_count)) continue;
    for (int k = 0; k < 3; ++k) {
      const int from = face[k], to = face[(k + 1) % 3];
      result.uses[fill[std::min(from, to)]++] = {std::max(from, to), f, k, from < to};
    }
  }
  for (int v = 0; v < vertex_count; ++v) {
    // Sorting by face too keeps the grouping independent of anything but the input order.
    std::sort(result.uses.begin() + result.begin[v], result.uses.begin() + result.begin[v + 1],
              [](const EdgeUse& x, const EdgeUse& y) {
                return x.high != y.high ? x.high < y.high : x.face < y.face;
              });
  }
  return result;
}

// Calls visit(first, count) for each undirected edge with its `count` uses starting at `first`.
template <typename Visit>
void for_each_edge(const EdgeUses& edges, Visit visit) {
  const int vertex_count = static_cast<int>(edges.begin.size()) - 1;
  for (int v = 0; v < vertex_count; ++v) {
    int i = edges.begin[v];
    const int end = edges.begin[v + 1];
    while (i < end) {
      int j = i + 1;
      while (j < end && edges.uses[j].high == edges.uses[i].high) ++j;
      visit(&edges.uses[i], j - i);
      i = j;
    }
  }
}

// Grid cell of a coordinate; clamped so that huge coordinates over a tiny tolerance cannot
// overflow (clamped cells still compare true distances, so welding stays correct, only slower).
std::int64_t cell_of(double coordinate, double tolerance) {
  constexpr double kLimit = 1e15;
  return static_cast<std::int64_t>(std::clamp(std::floor(coordinate / tolerance), -kLimit, kLimit));
}

struct Cell {
  std::int64_t x, y, z;
  bool operator==(const Cell&) const = default;
};

struct CellHash {
  std::size_t operator()(const Cell& c) const {
    std::uint64_t h = static_cast<std::uint64_t>(c.x) * 0x9E3779B97F4A7C15ULL;
    h ^= static_cast<std::uint64_t>(c.y) * 0xC2B2AE3D27D4EB4FULL + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(c.z) * 0x165667B19E3779F9ULL + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

// The 27 cells around a cell, its own first: STL repeats each vertex exactly, so most lookups end
// at the first probe.
constexpr std::array<Cell, 27> make_neighbour_cells() {
  std::array<Cell, 27> cells{};
  int next = 1;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        if (dx != 0 || dy != 0 || dz != 0) cells[next++] = {dx, dy, dz};
      }
    }
  }
  return cells;
}
constexpr std::array<Cell, 27> kNeighbourCells = make_neighbour_cells();

void append_count(std::ostringstream& out, int count, const char* singular, const char* plural) {
  if (count == 0) return;
  if (out.tellp() > 0) out << ", ";
  out << count << ' ' << (count == 1 ? singular : plural);
}

}  // namespace

std::string ManifoldReport::describe() const {
  if (closed_manifold()) return "closed 2-manifold";
  std::ostringstream out;
  append_count(out, open_edges, "open edge", "open edges");
  append_count(out, non_manifold_edges, "non-manifold edge", "non-manifold edges");
  append_count(out, misoriented_edges, "misoriented edge", "misoriented edges");
  append_count(out, degenerate_faces, "degenerate face", "degenerate faces");
  append_count(out, duplicate_faces, "duplicate face", "duplicate faces");
  append_count(out, non_finite_vertices, "non-finite vertex", "non-finite vertices");
  return out.str();
}

// Vertices are visited in index order; each joins the first representative within `tolerance`
// found in its grid cell or the 26 around it (probed in a fixed order), or becomes one itself, so
// the result depends only on the input.
// Non-finite vertices are kept apart (check_manifold reports them). Faces whose corners weld
// together are dropped: they are slivers thinner than the tolerance and would otherwise break
// the edge structure of an otherwise closed surface. A tolerance <= 0 merges exact duplicates only.
TriangleMesh weld_vertices(const TriangleMesh& mesh, double tolerance) {
  TriangleMesh welded;
  std::vector<int> representative(mesh.vertices.size());
  std::unordered_map<Cell, std::vector<int>, CellHash> grid;
  grid.reserve(mesh.vertices.size());
  // The grid only narrows the search (the distance test decides), so any positive cell size is
  // correct; one tolerance wide keeps the candidates few.
  constexpr double kExactMergeCellSize = 1e-9;
  const double cell_size = tolerance > 0 ? tolerance : kExactMergeCellSize;
  const double tolerance_squared = tolerance > 0 ? tolerance * tolerance : 0.0;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& p = mesh.vertices[i];
    if (!p.allFinite()) {
      representative[i] = static_cast<int>(welded.vertices.size());
      welded.vertices.push_back(p);
      continue;
    }
    const Cell cell{cell_of(p.x(), cell_size), cell_of(p.y(), cell_size), cell_of(p.z(), cell_size)};
    int match = -1;
    for (const Cell& offset : kNeighbourCells) {
      const auto found = grid.find({cell.x + offset.x, cell.y + offset.y, cell.z + offset.z});
      if (found == grid.end()) continue;
      for (int candidate : found->second) {
        if ((welded.vertices[candidate] - p).squaredNorm() <= tolerance_squared) {
          match = candidate;
          break;
        }
      }
      if (match >= 0) break;
    }
    if (match < 0) {
      match = static_cast<int>(welded.vertices.size());
      welded.vertices.push_back(p);
      grid[cell].push_back(match);
    }
    representative[i] = match;
  }
  welded.faces.reserve(mesh.faces.size());
  for (const auto& face : mesh.faces) {
    const std::array<int, 3> mapped{representative.at(face[0]), representative.at(face[1]),
                                    representative.at(face[2])};
    if (mapped[0] == mapped[1] || mapped[1] == mapped[2] || mapped[0] == mapped[2]) continue;
    welded.faces.push_back(mapped);
  }
  return welded;
}

ManifoldReport check_manifold(const TriangleMesh& mesh) {
  ManifoldReport report;
  const int vertex_count = static_cast<int>(mesh.vertices.size());
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite()) ++report.non_finite_vertices;
  }

  std::vector<std::array<int, 3>> vertex_sets;
  vertex_sets.reserve(mesh.faces.size());
  for (const auto& face : mesh.faces) {
    if (!has_valid_distinct_indices(face, vertex_count)) {
      ++report.degenerate_faces;
      continue;
    }
    const auto& a = mesh.vertices[face[0]];
    const auto& b = mesh.vertices[face[1]];
    const auto& c = mesh.vertices[face[2]];
    // Faces on non-finite vertices are already reported through their vertices.
    if (a.allFinite() && b.allFinite() && c.allFinite() && !has_usable_area(a, b, c)) {
      ++report.degenerate_faces;
    }
    std::array<int, 3> sorted = face;
    std::sort(sorted.begin(), sorted.end());
    vertex_sets.push_back(sorted);
  }
  // Every face of a group sharing one vertex set counts, as the header defines it.
  std::sort(vertex_sets.begin(), vertex_sets.end());
  for (std::size_t i = 0; i < vertex_sets.size();) {
    std::size_t j = i + 1;
    while (j < vertex_sets.size() && vertex_sets[j] == vertex_sets[i]) ++j;
    if (j - i > 1) report.duplicate_faces += static_cast<int>(j - i);
    i = j;
  }

  for_each_edge(collect_edge_uses(mesh), [&](const EdgeUse* uses, int count) {
    if (count == 1) {
      ++report.open_edges;
    } else if (count > 2) {
      ++report.non_manifold_edges;
    } else if (uses[0].low_to_high == uses[1].low_to_high) {
      ++report.misoriented_edges;
    }
  });
  return report;
}

// Sum of the signed volumes of the tetrahedra (origin, face). Face indices must be valid.
double signed_volume(const TriangleMesh& mesh) {
  double six_volume = 0;
  for (const auto& face : mesh.faces) {
    six_volume += mesh.vertices[face[0]].dot(mesh.vertices[face[1]].cross(mesh.vertices[face[2]]));
  }
  return six_volume / 6.0;
}

SlicingMesh::SlicingMesh(TriangleMesh mesh, const std::string& source) {
  constexpr const char* kExpected = "a closed, consistently oriented 2-manifold";
  if (mesh.faces.empty()) throw InputError(source, "mesh", "no faces", kExpected);
  const ManifoldReport report = check_manifold(mesh);
  if (!report.closed_manifold()) throw InputError(source, "mesh", report.describe(), kExpected);

  volume_ = signed_volume(mesh);
  if (volume_ < 0) {
    for (auto& face : mesh.faces) std::swap(face[1], face[2]);
    volume_ = -volume_;
  }
  const EdgeUses edges = collect_edge_uses(mesh);
  vertices_ = std::move(mesh.vertices);
  faces_ = std::move(mesh.faces);

  normals_.reserve(faces_.size());
  for (const auto& face : faces_) {
    const auto& a = vertices_[face[0]];
    normals_.push_back((vertices_[face[1]] - a).cross(vertices_[face[2]] - a).normalized());
  }

  // The manifold check guarantees exactly two uses, in opposite directions, per edge.
  neighbors_.assign(faces_.size(), {-1, -1, -1});
  for_each_edge(edges, [&](const EdgeUse* uses, int) {
    neighbors_[uses[0].face][uses[0].edge] = uses[1].face;
    neighbors_[uses[1].face][uses[1].edge] = uses[0].face;
  });

  lower_ = upper_ = vertices_.front();
  for (const auto& v : vertices_) {
    lower_ = lower_.cwiseMin(v);
    upper_ = upper_.cwiseMax(v);
  }
}

}  // namespace usvs::sim
