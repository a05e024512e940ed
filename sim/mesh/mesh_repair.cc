#include "sim/mesh/mesh_repair.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/merge_border_vertices.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>
#include <algorithm>
#include <iterator>
#include <sstream>

namespace usvs::sim {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Surface = CGAL::Surface_mesh<Point>;
using Halfedge = boost::graph_traits<Surface>::halfedge_descriptor;

int border_edge_count(const Surface& surface, Halfedge start) {
  int count = 0;
  for (Halfedge h : CGAL::halfedges_around_face(start, surface)) {
    (void)h;
    ++count;
  }
  return count;
}

TriangleMesh triangles_of(const Surface& surface) {
  TriangleMesh mesh;
  std::vector<int> index(surface.number_of_vertices() + surface.number_of_removed_vertices(), -1);
  for (const auto v : surface.vertices()) {
    index[v.idx()] = static_cast<int>(mesh.vertices.size());
    const Point& p = surface.point(v);
    mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (const auto f : surface.faces()) {
    std::array<int, 3> face{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) {
      if (k < 3) face[k] = index[v.idx()];
      ++k;
    }
    if (k == 3) mesh.faces.push_back(face);
  }
  return mesh;
}

}  // namespace

TriangleMesh repair_mesh(const TriangleMesh& mesh, const MeshRepairOptions& options, MeshRepairReport* report) {
  MeshRepairReport local;
  MeshRepairReport& r = report ? *report : local;
  r = {};
  r.before = check_manifold(mesh);
  r.faces_before = mesh.faces.size();

  std::vector<Point> points;
  points.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) {
    // Indices out of range cannot be repaired, only dropped (check_manifold counted them degenerate).
    const bool valid = std::all_of(f.begin(), f.end(), [&](int i) { return i >= 0 && i < static_cast<int>(points.size()); });
    if (valid) polygons.push_back({static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]), static_cast<std::size_t>(f[2])});
  }
  PMP::repair_polygon_soup(points, polygons);
  // Non-manifold vertices are duplicated here so that the soup becomes a valid halfedge mesh.
  PMP::orient_polygon_soup(points, polygons);
  Surface surface;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, surface);

  r.stitched_edges = PMP::stitch_borders(surface);
  // A hole pinched at a vertex (two gaps touching at a corner) came out of the soup's vertex split
  // as one cycle through two copies of that vertex: merged, it is two simple holes, each filled
  // without a face between the copies (which would become a non-manifold edge once a file reader
  // welds them again).
  PMP::merge_duplicated_vertices_in_boundary_cycles(surface);

  std::vector<Halfedge> borders;
  PMP::extract_boundary_cycles(surface, std::back_inserter(borders));
  for (Halfedge h : borders) {
    const int edges = border_edge_count(surface, h);
    if (edges > options.max_hole_edges) {
      r.holes_left.push_back(edges);
      continue;
    }
    std::vector<boost::graph_traits<Surface>::face_descriptor> patch;
    PMP::triangulate_hole(surface, h, std::back_inserter(patch));
    if (patch.empty()) r.holes_left.push_back(edges);  // no triangulation found: still open
    else ++r.holes_filled;
  }
  std::sort(r.holes_left.rbegin(), r.holes_left.rend());

  // Outward by the volume it bounds; CGAL orients only a closed surface (an open one keeps the
  // soup step's consistent orientation, and the report says it is still open).
  if (CGAL::is_closed(surface)) PMP::orient_to_bound_a_volume(surface);
  surface.collect_garbage();
  TriangleMesh repaired = triangles_of(surface);
  // Judged as a reader of the written file sees it: vertices at one position are one vertex.
  r.after = check_manifold(weld_vertices(repaired, 0));
  // Against the input, so that flips by the soup step count too: an inward input (a small hole
  // aside) has a negative signed volume. Only a closed result bounds a volume to compare.
  r.reoriented = r.after.closed_manifold() && signed_volume(mesh) * signed_volume(repaired) < 0;
  r.faces_after = repaired.faces.size();
  return repaired;
}

std::string MeshRepairReport::describe(const MeshRepairOptions& options) const {
  std::ostringstream out;
  out << faces_before << " -> " << faces_after << " faces; " << stitched_edges << " border edges stitched, "
      << holes_filled << (holes_filled == 1 ? " hole" : " holes") << " filled"
      << (reoriented ? ", faces flipped to point outward" : "") << "; now: " << after.describe();
  if (!holes_left.empty()) {
    out << "; " << holes_left.size() << (holes_left.size() == 1 ? " hole" : " holes") << " left open (the largest "
        << holes_left.front() << " border edges, over --max-hole-edges " << options.max_hole_edges << ")";
  }
  return out.str();
}

}  // namespace usvs::sim
