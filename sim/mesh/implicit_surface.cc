#include "sim/mesh/implicit_surface.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace usvs::sim {
namespace {

// The six Kuhn tetrahedra of the unit cube, corners as bit masks (x = 1, y = 2, z = 4): each
// walks from corner 0 to corner 7 adding one axis at a time, in one of the six axis orders.
constexpr std::array<std::array<int, 4>, 6> kTetrahedra = {{
    {0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7},
}};

}  // namespace

TriangleMesh mesh_level_set(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::Vector3d& lower,
                            const Eigen::Vector3d& upper, double cell) {
  if (!(cell > 0)) throw std::invalid_argument("mesh_level_set: the cell must be > 0");
  std::array<std::int64_t, 3> n;  // grid points per axis
  for (int a = 0; a < 3; ++a) n[a] = static_cast<std::int64_t>(std::ceil((upper[a] - lower[a]) / cell)) + 1;
  if (n[0] * n[1] * n[2] > (std::int64_t(1) << 31)) throw std::invalid_argument("mesh_level_set: too fine a grid");
  const auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return (k * n[1] + j) * n[0] + i; };
  const auto point = [&](std::int64_t id) {
    const std::int64_t i = id % n[0], j = (id / n[0]) % n[1], k = id / (n[0] * n[1]);
    return Eigen::Vector3d(lower.x() + i * cell, lower.y() + j * cell, lower.z() + k * cell);
  };
  // f at every grid point; an exact zero counts as outside, so every edge has a strict sign change.
  std::vector<double> value(static_cast<size_t>(n[0] * n[1] * n[2]));
  for (std::int64_t id = 0; id < static_cast<std::int64_t>(value.size()); ++id) {
    const double v = f(point(id));
    value[id] = v == 0 ? 1e-300 : v;
  }

  TriangleMesh mesh;
  std::unordered_map<std::uint64_t, int> edge_vertex;  // grid edge (a < b) -> mesh vertex
  const auto vertex_on = [&](std::int64_t a, std::int64_t b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint64_t>(b);
    const auto [it, inserted] = edge_vertex.try_emplace(key, static_cast<int>(mesh.vertices.size()));
    if (inserted) {
      const double t = std::clamp(value[a] / (value[a] - value[b]), 0.1, 0.9);
      mesh.vertices.push_back(point(a) + t * (point(b) - point(a)));
    }
    return it->second;
  };
  // Adds triangle (a, b, c), turned so that it faces the outside corner `out` and not `in`.
  const auto add = [&](int a, int b, int c, std::int64_t in, std::int64_t out) {
    const Eigen::Vector3d& pa = mesh.vertices[a];
    const Eigen::Vector3d normal = (mesh.vertices[b] - pa).cross(mesh.vertices[c] - pa);
    if (normal.dot(point(out) - point(in)) < 0) std::swap(b, c);
    mesh.faces.push_back({a, b, c});
  };

  for (std::int64_t k = 0; k + 1 < n[2]; ++k)
    for (std::int64_t j = 0; j + 1 < n[1]; ++j)
      for (std::int64_t i = 0; i + 1 < n[0]; ++i) {
        std::array<std::int64_t, 8> corner;
        for (int c = 0; c < 8; ++c) corner[c] = index(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1));
        for (const auto& tet : kTetrahedra) {
          std::array<std::int64_t, 4> inside, outside;
          int ni = 0, no = 0;
          for (int c : tet) (value[corner[c]] < 0 ? inside[ni++] : outside[no++]) = corner[c];
          if (ni == 0 || no == 0) continue;
          if (ni == 1 || no == 1) {
            // One corner apart: a triangle across its three edges.
            const bool lone_inside = ni == 1;
            const std::int64_t lone = lone_inside ? inside[0] : outside[0];
            const auto& others = lone_inside ? outside : inside;
            const int a = vertex_on(lone, others[0]), b = vertex_on(lone, others[1]), c = vertex_on(lone, others[2]);
            add(a, b, c, lone_inside ? lone : others[0], lone_inside ? others[0] : lone);
          } else {
            // Two and two: the quad across the four mixed edges, as two triangles.
            const int a = vertex_on(inside[0], outside[0]), b = vertex_on(inside[0], outside[1]),
                      c = vertex_on(inside[1], outside[1]), d = vertex_on(inside[1], outside[0]);
            add(a, b, c, inside[0], outside[0]);
            add(a, c, d, inside[0], outside[0]);
          }
        }
      }
  if (mesh.faces.empty()) throw std::invalid_argument("mesh_level_set: the function is positive everywhere in the box");
  return mesh;
}

}  // namespace usvs::sim
