#include "sim/mesh/mesh_info.h"

#include <cstdio>
#include <limits>

namespace usvs::sim {

namespace {
// An organ, a bone or a lesion spans 5 mm to 1 m: a longest side outside that range in metres is
// most likely a file in other units.
constexpr double kSmallestAnatomy = 0.005, kLargestAnatomy = 1.0;
bool anatomical(double metres) { return metres >= kSmallestAnatomy && metres <= kLargestAnatomy; }
}  // namespace

double suggested_mesh_scale(double longest_side) {
  if (anatomical(longest_side)) return 1;
  for (const double scale : {0.001, 0.01})
    if (anatomical(longest_side * scale)) return scale;
  return 1;
}

MeshInfo mesh_info(const TriangleMesh& mesh) {
  MeshInfo info;
  info.vertex_count = mesh.vertices.size();
  info.face_count = mesh.faces.size();
  if (!mesh.vertices.empty()) {
    info.lower = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    info.upper = -info.lower;
    for (const Eigen::Vector3d& v : mesh.vertices) {
      if (!v.allFinite()) continue;
      info.lower = info.lower.cwiseMin(v);
      info.upper = info.upper.cwiseMax(v);
    }
    if (!info.lower.allFinite()) info.lower = info.upper = Eigen::Vector3d::Zero();
  }
  info.centre = 0.5 * (info.lower + info.upper);
  info.longest_side = (info.upper - info.lower).maxCoeff();
  info.signed_volume = signed_volume(mesh);
  info.manifold = check_manifold(mesh);
  info.suggested_scale = suggested_mesh_scale(info.longest_side);
  char reason[160];
  if (info.suggested_scale != 1)
    std::snprintf(reason, sizeof reason, "%.4g units across: %.4g m if the units are %s", info.longest_side,
                  info.longest_side * info.suggested_scale, info.suggested_scale == 0.001 ? "millimetres" : "centimetres");
  else if (anatomical(info.longest_side))
    std::snprintf(reason, sizeof reason, "%.4g units across: an anatomical size in metres", info.longest_side);
  else
    std::snprintf(reason, sizeof reason, "%.4g units across: not an anatomical size (5 mm to 1 m) in m, cm or mm",
                  info.longest_side);
  info.unit_reason = reason;
  return info;
}

}  // namespace usvs::sim
