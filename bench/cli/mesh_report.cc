#include "bench/cli/mesh_report.h"

#include <cstdio>
#include <sstream>

#include "sim/mesh/mesh_io.h"

namespace usvs::bench {
namespace {

nlohmann::json vector_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::string vector_text(const Eigen::Vector3d& v) {
  char text[96];
  std::snprintf(text, sizeof text, "[%.6g %.6g %.6g]", v.x(), v.y(), v.z());
  return text;
}

}  // namespace

nlohmann::json mesh_info_json(const sim::MeshInfo& info, const std::string& file, double scale) {
  const sim::ManifoldReport& m = info.manifold;
  return {{"file", file},
          {"mesh_scale", scale},
          {"faces", info.face_count},
          {"vertices", info.vertex_count},
          {"bounds", {{"lower", vector_json(info.lower)}, {"upper", vector_json(info.upper)}}},
          {"centre", vector_json(info.centre)},
          {"size", vector_json(info.upper - info.lower)},
          {"longest_side", info.longest_side},
          {"volume", info.signed_volume},
          {"closed", m.closed_manifold()},
          {"defects",
           {{"open_edges", m.open_edges},
            {"non_manifold_edges", m.non_manifold_edges},
            {"misoriented_edges", m.misoriented_edges},
            {"degenerate_faces", m.degenerate_faces},
            {"duplicate_faces", m.duplicate_faces},
            {"non_finite_vertices", m.non_finite_vertices}}},
          {"describe", m.describe()},
          {"suggested_mesh_scale", info.suggested_scale * scale},
          {"unit_reason", info.unit_reason}};
}

std::string mesh_info_text(const sim::MeshInfo& info, const std::string& file, double scale) {
  std::ostringstream out;
  char line[256];
  out << file << ": " << info.face_count << " faces, " << info.vertex_count << " vertices";
  if (scale != 1) out << " (coordinates x " << scale << ")";
  out << "\n  bounds  " << vector_text(info.lower) << " .. " << vector_text(info.upper);
  out << "\n  centre  " << vector_text(info.centre) << "   size " << vector_text(info.upper - info.lower);
  std::snprintf(line, sizeof line, "\n  volume  %.6g%s", info.signed_volume,
                info.manifold.closed_manifold() ? (info.signed_volume < 0 ? " (faces point inward: flipped when loaded)" : "")
                                                : " (not closed: not a volume)");
  out << line;
  out << "\n  surface " << info.manifold.describe();
  out << "\n  units   " << info.unit_reason;
  if (info.suggested_scale != 1) {
    std::snprintf(line, sizeof line, ": use --mesh-scale %g", info.suggested_scale * scale);
    out << line;
  } else if (scale == 1 && info.longest_side >= 0.005 && info.longest_side <= 1) {
    out << ": --mesh-scale 1 (the default)";
  }
  if (!info.manifold.closed_manifold())
    out << "\n  next    the slicer needs a closed surface: usvs mesh repair " << file << " REPAIRED.stl";
  out << "\n";
  return out.str();
}

int mesh_repair_command(const std::string& in, const std::string& out, const sim::MeshRepairOptions& options) {
  const sim::TriangleMesh mesh = sim::load_mesh(in);
  sim::MeshRepairReport report;
  const sim::TriangleMesh repaired = sim::repair_mesh(mesh, options, &report);
  sim::save_mesh(repaired, out);
  std::printf("%s -> %s: %s\n", in.c_str(), out.c_str(), report.describe(options).c_str());
  if (report.closed()) return 0;
  std::fprintf(stderr, "usvs: %s: still not a closed surface (%s): expected a mesh whose holes are at most "
               "--max-hole-edges border edges and that is manifold after the vertex splits\n",
               out.c_str(), report.after.describe().c_str());
  return 2;
}

}  // namespace usvs::bench
