#include "sim/mesh/mesh_simplify.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace usvs::sim {
namespace {

// One clustering of the vertices on a grid of cell `cell` (metres) anchored at `lower`: the
// cluster of every vertex, numbered in order of the first vertex of each cluster.
struct Clustering {
  std::vector<std::int32_t> cluster_of;  // per vertex
  int clusters = 0;
};

Clustering cluster_vertices(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& lower,
                            double cell) {
  // Cell keys of 21 bits an axis, sorted with their vertex: no hash table, and an order that
  // depends only on the input.
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double index = std::floor((vertices[v][a] - lower[a]) / cell);
      key = key << 21 | static_cast<std::uint64_t>(std::clamp(index, 0.0, 2097151.0));
    }
    keyed[v] = {key, static_cast<std::int32_t>(v)};
  }
  std::sort(keyed.begin(), keyed.end());
  // Number clusters by their smallest vertex index, so that the output order follows the input.
  std::vector<std::int32_t> first_vertex;
  Clustering out;
  out.cluster_of.resize(vertices.size());
  std::vector<std::int32_t> provisional(vertices.size());
  for (std::size_t i = 0; i < keyed.size(); ++i) {
    if (i == 0 || keyed[i].first != keyed[i - 1].first) first_vertex.push_back(keyed[i].second);
    provisional[keyed[i].second] = static_cast<std::int32_t>(first_vertex.size() - 1);
  }
  std::vector<std::int32_t> rank(first_vertex.size());
  {
    std::vector<std::int32_t> by_first(first_vertex.size());
    for (std::size_t c = 0; c < by_first.size(); ++c) by_first[c] = static_cast<std::int32_t>(c);
    std::sort(by_first.begin(), by_first.end(), [&](int x, int y) { return first_vertex[x] < first_vertex[y]; });
    for (std::size_t r = 0; r < by_first.size(); ++r) rank[by_first[r]] = static_cast<std::int32_t>(r);
  }
  for (std::size_t v = 0; v < vertices.size(); ++v) out.cluster_of[v] = rank[provisional[v]];
  out.clusters = static_cast<int>(first_vertex.size());
  return out;
}

TriangleMesh clustered_mesh(const std::vector<Eigen::Vector3d>& vertices,
                            const std::vector<std::array<int, 3>>& faces, const Clustering& clustering) {
  TriangleMesh out;
  out.vertices.assign(clustering.clusters, Eigen::Vector3d::Zero());
  std::vector<int> members(clustering.clusters, 0);
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    out.vertices[clustering.cluster_of[v]] += vertices[v];
    ++members[clustering.cluster_of[v]];
  }
  for (int c = 0; c < clustering.clusters; ++c) out.vertices[c] /= members[c];
  // Faces over three distinct clusters, each vertex set once (the first face keeps its order).
  std::vector<std::pair<std::array<int, 3>, std::int32_t>> kept;
  kept.reserve(faces.size() / 8);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const std::array<int, 3> c{clustering.cluster_of[faces[f][0]], clustering.cluster_of[faces[f][1]],
                               clustering.cluster_of[faces[f][2]]};
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    std::array<int, 3> sorted = c;
    std::sort(sorted.begin(), sorted.end());
    kept.push_back({sorted, static_cast<std::int32_t>(f)});
  }
  std::sort(kept.begin(), kept.end());
  std::vector<std::int32_t> first_faces;
  for (std::size_t i = 0; i < kept.size(); ++i)
    if (i == 0 || kept[i].first != kept[i - 1].first) first_faces.push_back(kept[i].second);
  std::sort(first_faces.begin(), first_faces.end());
  out.faces.reserve(first_faces.size());
  for (const std::int32_t f : first_faces)
    out.faces.push_back({clustering.cluster_of[faces[f][0]], clustering.cluster_of[faces[f][1]],
                         clustering.cluster_of[faces[f][2]]});
  return out;
}

}  // namespace

TriangleMesh simplified_mesh(const std::vector<Eigen::Vector3d>& vertices,
                             const std::vector<std::array<int, 3>>& faces, int face_budget) {
  if (face_budget < 4) throw std::invalid_argument("simplified_mesh: face budget " + std::to_string(face_budget) + " < 4");
  if (static_cast<long long>(faces.size()) <= face_budget) return TriangleMesh{vertices, faces};
  Eigen::Vector3d lower = vertices.front(), upper = lower;
  double area = 0;
  for (const auto& v : vertices) {
    lower = lower.cwiseMin(v);
    upper = upper.cwiseMax(v);
  }
  for (const auto& f : faces) area += 0.5 * (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
  // A closed surface meshed with cells of side h has about area / h^2 clusters and twice as many
  // faces; the cell then shrinks or grows with the square root of the miss until the count is
  // within the budget and above 80 % of it (a few passes; the last one within budget is kept).
  const double extent = (upper - lower).maxCoeff();
  double cell = std::max(std::sqrt(2.0 * area / face_budget), extent / 2e6);
  TriangleMesh best;
  for (int pass = 0; pass < 8; ++pass) {
    TriangleMesh candidate = clustered_mesh(vertices, faces, cluster_vertices(vertices, lower, cell));
    const double ratio = static_cast<double>(candidate.faces.size()) / face_budget;
    if (ratio <= 1.0) {
      best = std::move(candidate);
      if (ratio >= 0.8) break;
    }
    cell *= std::sqrt(std::max(ratio, 0.05) / 0.9);
  }
  if (best.faces.empty()) throw std::invalid_argument("simplified_mesh: no grid gave at most " + std::to_string(face_budget) + " faces");
  return best;
}

TriangleMesh physics_mesh(const SlicingMesh& mesh) {
  if (mesh.face_count() <= kMaxPhysicsFaces) return TriangleMesh{mesh.vertices(), mesh.faces()};
  return simplified_mesh(mesh.vertices(), mesh.faces(), kPhysicsFaceBudget);
}

}  // namespace usvs::sim
