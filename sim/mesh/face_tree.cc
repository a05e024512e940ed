#include "sim/mesh/face_tree.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace usvs::sim {
namespace {

// Floats that bound a double from below and from above: boxes rounded outwards still contain
// their faces exactly, so the tree never drops a face the plane meets.
float float_below(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float float_above(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

}  // namespace

FaceTree::FaceTree(const SlicingMesh& mesh) : mesh_(mesh) {
  const auto& vertices = mesh.vertices();
  const auto& faces = mesh.faces();
  const int face_count = mesh.face_count();
  // Faces in Morton (Z-curve) order of their centroids, 21 bits an axis over the mesh's box:
  // one sort instead of a median search per level (5x faster to build at 2 million faces), and
  // halving a range of the curve gives two spatially compact halves. Ties go by face index, so
  // the tree depends only on the mesh.
  const Eigen::Vector3d lower = mesh.lower();
  const Eigen::Vector3d extent = (mesh.upper() - mesh.lower()).cwiseMax(Eigen::Vector3d::Constant(1e-300));
  const auto spread_bits = [](std::uint64_t x) {  // 21 bits to every third of 63
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
  };
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(face_count);
  for (int f = 0; f < face_count; ++f) {
    const Eigen::Vector3d c = (vertices[faces[f][0]] + vertices[faces[f][1]] + vertices[faces[f][2]]) / 3.0;
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const double unit = std::clamp((c[a] - lower[a]) / extent[a], 0.0, 1.0);
      code |= spread_bits(static_cast<std::uint64_t>(unit * 2097151.0)) << a;
    }
    keyed[f] = {code, f};
  }
  std::sort(keyed.begin(), keyed.end());
  order_.resize(face_count);
  for (int f = 0; f < face_count; ++f) order_[f] = keyed[f].second;
  keyed = {};

  // Top down: each range split in two halves of whole leaves, so that leaves are full and the
  // tree is balanced (depth ~log2(F / kLeafFaces)).
  nodes_.reserve(2 * (static_cast<std::size_t>(face_count) / kLeafFaces + 1));
  nodes_.push_back({{}, {}, 0, face_count});
  struct Range { int node, begin, end; };
  std::vector<Range> pending{{0, 0, face_count}};
  while (!pending.empty()) {
    const Range range = pending.back();
    pending.pop_back();
    const int size = range.end - range.begin;
    if (size <= kLeafFaces) continue;
    const int leaves = (size + kLeafFaces - 1) / kLeafFaces;
    const int middle = range.begin + (leaves / 2) * kLeafFaces;
    const int left = static_cast<int>(nodes_.size());
    nodes_[range.node].first = left;
    nodes_[range.node].count = 0;
    nodes_.push_back({{}, {}, range.begin, middle - range.begin});
    nodes_.push_back({{}, {}, middle, range.end - middle});
    pending.push_back({left, range.begin, middle});
    pending.push_back({left + 1, middle, range.end});
  }

  // Bottom up: children always come after their parent, so one backward pass sees them first.
  for (auto node = nodes_.rbegin(); node != nodes_.rend(); ++node) {
    if (node->count > 0) {
      Eigen::Vector3d lo = vertices[faces[order_[node->first]][0]], hi = lo;
      for (int i = node->first; i < node->first + node->count; ++i) {
        for (int v : faces[order_[i]]) {
          lo = lo.cwiseMin(vertices[v]);
          hi = hi.cwiseMax(vertices[v]);
        }
      }
      for (int a = 0; a < 3; ++a) {
        node->lower[a] = float_below(lo[a]);
        node->upper[a] = float_above(hi[a]);
      }
    } else {
      const Node& l = nodes_[node->first];
      const Node& r = nodes_[node->first + 1];
      for (int a = 0; a < 3; ++a) {
        node->lower[a] = std::min(l.lower[a], r.lower[a]);
        node->upper[a] = std::max(l.upper[a], r.upper[a]);
      }
    }
  }
}

std::size_t FaceTree::memory_bytes() const {
  return nodes_.capacity() * sizeof(Node) + order_.capacity() * sizeof(std::int32_t);
}

std::vector<int> FaceTree::faces_meeting_plane(const Eigen::Vector3d& origin,
                                               const Eigen::Vector3d& normal) const {
  const auto& vertices = mesh_.vertices();
  const auto& faces = mesh_.faces();
  const Eigen::Vector3d abs_normal = normal.cwiseAbs();
  std::vector<int> hits;
  visit_faces(
      // The plane meets the box iff the centre's distance is within the box's extent along normal.
      [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
        const double distance = normal.dot(centre - origin);
        const double reach = abs_normal.dot(half);
        return !(std::abs(distance) > reach + kBoxTestSlack * (std::abs(distance) + reach));
      },
      [&](int face) {
        const auto& f = faces[face];
        const double a = normal.dot(vertices[f[0]] - origin), b = normal.dot(vertices[f[1]] - origin),
                     c = normal.dot(vertices[f[2]] - origin);
        if (std::min({a, b, c}) <= 0 && std::max({a, b, c}) >= 0) hits.push_back(face);
        return false;
      });
  std::sort(hits.begin(), hits.end());
  return hits;
}

}  // namespace usvs::sim
