#include "sim/mesh/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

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

// One face's use of an undirected edge {low, high}, bucketed by `low`: 8 bytes, so that a
// CT-sized mesh (2 million faces, 6 million edge uses) needs 48 MB here, not 96.
struct EdgeUse {
  int high;
  std::uint32_t packed;  // face << 3 | edge << 1 | low_to_high
  int face() const { return static_cast<int>(packed >> 3); }
  int edge() const { return static_cast<int>((packed >> 1) & 3u); }  // the edge runs from face vertex k to (k+1)%3
  bool low_to_high() const { return (packed & 1u) != 0; }             // the direction the face runs the edge
};
constexpr std::size_t kMaxFaces = std::size_t{1} << 29;  // what EdgeUse::packed can hold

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
      const auto packed = static_cast<std::uint32_t>(f) << 3 | static_cast<std::uint32_t>(k) << 1 |
                          static_cast<std::uint32_t>(from < to);
      result.uses[fill[std::min(from, to)]++] = {std::max(from, to), packed};
    }
  }
  for (int v = 0; v < vertex_count; ++v) {
    // Sorting by face too keeps the grouping independent of anything but the input order.
    std::sort(result.uses.begin() + result.begin[v], result.uses.begin() + result.begin[v + 1],
              [](const EdgeUse& x, const EdgeUse& y) {
                return x.high != y.high ? x.high < y.high : x.packed < y.packed;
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
constexpr double kCellLimit = 1e15;
std::int64_t grid_cell(double coordinate, double cell_size) {
  return static_cast<std::int64_t>(std::clamp(std::floor(coordinate / cell_size), -kCellLimit, kCellLimit));
}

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

// The grid only narrows the search (the distance test decides), so any cell at least one
// tolerance wide is correct. Four tolerances wide, a point needs the neighbour cell on one side
// of an axis only when it lies within a tolerance of that side: most points probe their own cell
// alone, where a one-tolerance grid would probe all 27.
constexpr double kCellsPerTolerance = 4.0;
constexpr double kExactMergeCellSize = 1e-9;

VertexWelder::VertexWelder(double tolerance, std::size_t expected_vertices)
    : cell_size_(tolerance > 0 ? kCellsPerTolerance * tolerance : kExactMergeCellSize),
      tolerance_(std::max(tolerance, 0.0)),
      tolerance_squared_(tolerance > 0 ? tolerance * tolerance : 0.0) {
  vertices_.reserve(expected_vertices);
  std::size_t slots = 64;
  while (slots < 2 * expected_vertices) slots *= 2;
  slots_.assign(slots, -1);
  recent_.resize(kRecentEntries);
}

VertexWelder::Cell VertexWelder::cell_of(const Eigen::Vector3d& p) const {
  return {grid_cell(p.x(), cell_size_), grid_cell(p.y(), cell_size_), grid_cell(p.z(), cell_size_)};
}

std::size_t VertexWelder::slot_of(const Cell& c) const {
  std::uint64_t h = static_cast<std::uint64_t>(c[0]) * 0x9E3779B97F4A7C15ULL;
  h ^= static_cast<std::uint64_t>(c[1]) * 0xC2B2AE3D27D4EB4FULL + (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(c[2]) * 0x165667B19E3779F9ULL + (h << 6) + (h >> 2);
  h ^= h >> 29;
  return static_cast<std::size_t>(h) & (slots_.size() - 1);
}

void VertexWelder::insert(int representative, const Cell& cell) {
  // Linear probing without deletions: entries of one cell sit along its probe sequence in the
  // order they were inserted, so a lookup meets them oldest first.
  std::size_t slot = slot_of(cell);
  while (slots_[slot] >= 0) slot = (slot + 1) & (slots_.size() - 1);
  slots_[slot] = representative;
}

int VertexWelder::add(const Eigen::Vector3d& p) {
  const int index = static_cast<int>(vertices_.size());
  if (!p.allFinite()) {
    vertices_.push_back(p);
    return index;
  }
  // NaN never compares equal, so empty entries never match.
  std::uint64_t bits[3];
  std::memcpy(bits, p.data(), sizeof(bits));
  Recent& recent = recent_[((bits[0] * 0x9E3779B97F4A7C15ULL) ^ (bits[1] * 0xC2B2AE3D27D4EB4FULL) ^
                            (bits[2] * 0x165667B19E3779F9ULL)) >> 50];
  if (recent.point == p) return recent.representative;
  recent.point = p;
  recent.representative = find_or_add(p);
  return recent.representative;
}

int VertexWelder::find_or_add(const Eigen::Vector3d& p) {
  const int index = static_cast<int>(vertices_.size());
  const Cell cell = cell_of(p);
  // The neighbour offsets along each axis that the tolerance ball around p reaches (own cell
  // first); rounding in the fraction is covered by the margin, and clamped cells probe all.
  std::array<std::array<int, 3>, 3> offsets{};
  std::array<int, 3> counts{};
  const double reach = tolerance_ / cell_size_ + 1e-6;
  for (int a = 0; a < 3; ++a) {
    const double scaled = p[a] / cell_size_;
    const double fraction = scaled - std::floor(scaled);
    const bool clamped = std::abs(scaled) >= kCellLimit;
    offsets[a][counts[a]++] = 0;
    if (clamped || fraction < reach) offsets[a][counts[a]++] = -1;
    if (clamped || fraction > 1.0 - reach) offsets[a][counts[a]++] = 1;
  }
  for (int i = 0; i < counts[0]; ++i) {
    for (int j = 0; j < counts[1]; ++j) {
      for (int k = 0; k < counts[2]; ++k) {
        const Cell probe{cell[0] + offsets[0][i], cell[1] + offsets[1][j], cell[2] + offsets[2][k]};
        for (std::size_t slot = slot_of(probe); slots_[slot] >= 0; slot = (slot + 1) & (slots_.size() - 1)) {
          const int candidate = slots_[slot];
          if ((vertices_[candidate] - p).squaredNorm() <= tolerance_squared_) return candidate;
        }
      }
    }
  }
  vertices_.push_back(p);
  ++finite_count_;
  if (2 * finite_count_ > slots_.size()) {
    // Grow, re-inserting in index order so that the oldest-first order within a cell survives.
    slots_.assign(2 * slots_.size(), -1);
    for (int v = 0; v < static_cast<int>(vertices_.size()); ++v)
      if (vertices_[v].allFinite()) insert(v, cell_of(vertices_[v]));
  } else {
    insert(index, cell);
  }
  return index;
}

std::vector<Eigen::Vector3d> VertexWelder::take_vertices() {
  slots_.clear();
  slots_.shrink_to_fit();
  recent_.assign(kRecentEntries, Recent{});
  return std::move(vertices_);
}

bool append_unless_collapsed(const std::array<int, 3>& face, std::vector<std::array<int, 3>>& faces) {
  if (face[0] == face[1] || face[1] == face[2] || face[0] == face[2]) return false;
  faces.push_back(face);
  return true;
}

TriangleMesh weld_vertices(const TriangleMesh& mesh, double tolerance) {
  VertexWelder welder(tolerance, mesh.vertices.size() / 2);
  std::vector<int> representative(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) representative[i] = welder.add(mesh.vertices[i]);
  TriangleMesh welded;
  welded.faces.reserve(mesh.faces.size());
  for (const auto& face : mesh.faces) {
    append_unless_collapsed({representative.at(face[0]), representative.at(face[1]), representative.at(face[2])},
                    welded.faces);
  }
  welded.vertices = welder.take_vertices();
  return welded;
}

namespace {

ManifoldReport check_manifold(const TriangleMesh& mesh, const EdgeUses& edges) {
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

  for_each_edge(edges, [&](const EdgeUse* uses, int count) {
    if (count == 1) {
      ++report.open_edges;
    } else if (count > 2) {
      ++report.non_manifold_edges;
    } else if (uses[0].low_to_high() == uses[1].low_to_high()) {
      ++report.misoriented_edges;
    }
  });
  return report;
}

}  // namespace

ManifoldReport check_manifold(const TriangleMesh& mesh) { return check_manifold(mesh, collect_edge_uses(mesh)); }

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
  if (mesh.faces.size() > kMaxFaces)
    throw InputError(source, "mesh", std::to_string(mesh.faces.size()) + " faces",
                     "at most " + std::to_string(kMaxFaces) + " faces");
  // One edge table serves the check and the adjacency: the largest temporary of the build.
  EdgeUses edges = collect_edge_uses(mesh);
  const ManifoldReport report = check_manifold(mesh, edges);
  if (!report.closed_manifold())
    throw InputError(source, "mesh", report.describe(),
                     std::string(kExpected) + " (`usvs mesh repair` closes small holes and orients the faces)");

  // The manifold check guarantees exactly two uses, in opposite directions, per edge.
  neighbors_.assign(mesh.faces.size(), {-1, -1, -1});
  for_each_edge(edges, [&](const EdgeUse* uses, int) {
    neighbors_[uses[0].face()][uses[0].edge()] = uses[1].face();
    neighbors_[uses[1].face()][uses[1].edge()] = uses[0].face();
  });
  edges = {};

  volume_ = signed_volume(mesh);
  if (volume_ < 0) {
    // Inward faces: (a, b, c) becomes (a, c, b), whose edge 2 - k is the old edge k reversed.
    for (auto& face : mesh.faces) std::swap(face[1], face[2]);
    for (auto& n : neighbors_) std::swap(n[0], n[2]);
    volume_ = -volume_;
  }
  vertices_ = std::move(mesh.vertices);
  faces_ = std::move(mesh.faces);

  lower_ = upper_ = vertices_.front();
  for (const auto& v : vertices_) {
    lower_ = lower_.cwiseMin(v);
    upper_ = upper_.cwiseMax(v);
  }
}

Eigen::Vector3d SlicingMesh::face_normal(int f) const {
  const auto& face = faces_[f];
  const auto& a = vertices_[face[0]];
  return (vertices_[face[1]] - a).cross(vertices_[face[2]] - a).normalized();
}

std::size_t SlicingMesh::memory_bytes() const {
  return vertices_.capacity() * sizeof(vertices_[0]) + faces_.capacity() * sizeof(faces_[0]) +
         neighbors_.capacity() * sizeof(neighbors_[0]);
}

}  // namespace usvs::sim
