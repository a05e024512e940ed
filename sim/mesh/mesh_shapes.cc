#include "sim/mesh/mesh_shapes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

#include "sim/core/input_error.h"

namespace usvs::sim {
namespace {

void require(bool condition, const char* what) {
  if (!condition) throw std::invalid_argument(what);
}

// Unit icosphere: the icosahedron with each face split into four `subdivisions` times, new
// vertices pushed onto the unit sphere. Nearly uniform triangles, unlike a UV sphere's poles.
TriangleMesh make_unit_icosphere(int subdivisions) {
  require(subdivisions >= 0, "icosphere subdivisions must be >= 0");
  const double t = std::numbers::phi;
  TriangleMesh mesh;
  mesh.vertices = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : mesh.vertices) v.normalize();
  mesh.faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    // Each edge is shared by two faces; the cache gives both the same midpoint vertex.
    std::unordered_map<std::uint64_t, int> midpoint_of_edge;
    midpoint_of_edge.reserve(mesh.faces.size() * 3 / 2);
    auto midpoint = [&](int a, int b) {
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                                static_cast<std::uint32_t>(std::max(a, b));
      const auto [it, inserted] =
          midpoint_of_edge.try_emplace(key, static_cast<int>(mesh.vertices.size()));
      if (inserted) mesh.vertices.push_back((mesh.vertices[a] + mesh.vertices[b]).normalized());
      return it->second;
    };
    std::vector<std::array<int, 3>> finer;
    finer.reserve(mesh.faces.size() * 4);
    for (const auto& [a, b, c] : mesh.faces) {
      const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      finer.push_back({a, ab, ca});
      finer.push_back({b, bc, ab});
      finer.push_back({c, ca, bc});
      finer.push_back({ab, bc, ca});
    }
    mesh.faces = std::move(finer);
  }
  return mesh;
}

void scale_axes(TriangleMesh& mesh, double a, double b, double c) {
  require(a > 0 && b > 0 && c > 0, "semi-axes must be > 0");
  const Eigen::Vector3d scale(a, b, c);
  for (auto& v : mesh.vertices) v = v.cwiseProduct(scale);
}

}  // namespace

// Centroid of the enclosed volume (sum over the tetrahedra origin-face).
void centre_and_fit(TriangleMesh& mesh, double longest_side) {
  const Eigen::Vector3d centroid = volume_centroid(mesh);
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d upper = -lower;
  for (Eigen::Vector3d& v : mesh.vertices) {
    v -= centroid;
    lower = lower.cwiseMin(v);
    upper = upper.cwiseMax(v);
  }
  const double scale = longest_side / (upper - lower).maxCoeff();
  for (Eigen::Vector3d& v : mesh.vertices) v *= scale;
}

Eigen::Vector3d volume_centroid(const TriangleMesh& mesh) {
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  double six_volume = 0;
  for (const auto& [i, j, k] : mesh.faces) {
    const auto &a = mesh.vertices[i], &b = mesh.vertices[j], &c = mesh.vertices[k];
    const double tetra = a.dot(b.cross(c));
    six_volume += tetra;
    weighted += tetra * (a + b + c) / 4.0;
  }
  return weighted / six_volume;
}

// Smooth bump on the unit sphere centred on unit direction `centre`, ~`width` radians wide.
double spherical_gaussian(const Eigen::Vector3d& direction, const Eigen::Vector3d& centre,
                          double width) {
  return std::exp(-(1.0 - direction.dot(centre)) / (width * width));
}

TriangleMesh make_ellipsoid(double a, double b, double c, int subdivisions) {
  TriangleMesh mesh = make_unit_icosphere(subdivisions);
  scale_axes(mesh, a, b, c);
  return mesh;
}

// UV sphere with `rings` latitude bands (the two polar bands are triangle fans) and `segments`
// meridians: 2 * segments * (rings - 1) faces. Segments ~ 2 * rings keeps equatorial cells
// square; the exact pair is searched to land closest to the target.
TriangleMesh make_ellipsoid_with_faces(double a, double b, double c, int target_faces) {
  require(target_faces > 0, "target face count must be > 0");
  int rings = 2, segments = 3;
  long best_error = -1;
  const int rings_guess = std::max(2, static_cast<int>(std::lround(std::sqrt(target_faces / 4.0))));
  for (int r = std::max(2, rings_guess - 2); r <= rings_guess + 2; ++r) {
    const int s = std::max(3, static_cast<int>(std::lround(target_faces / (2.0 * (r - 1)))));
    const long error = std::labs(2L * s * (r - 1) - target_faces);
    if (best_error < 0 || error < best_error) {
      best_error = error;
      rings = r;
      segments = s;
    }
  }

  TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(segments) * (rings - 1) + 2);
  mesh.faces.reserve(2 * static_cast<std::size_t>(segments) * (rings - 1));
  std::vector<double> cos_phi(segments), sin_phi(segments);
  for (int j = 0; j < segments; ++j) {
    const double phi = 2 * std::numbers::pi * j / segments;
    cos_phi[j] = std::cos(phi);
    sin_phi[j] = std::sin(phi);
  }
  const int north = 0;
  mesh.vertices.emplace_back(0, 0, c);
  // Ring i (1..rings-1) at polar angle theta = pi i / rings; vertex (i, j) has index
  // 1 + (i - 1) * segments + j.
  for (int i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    const double sin_theta = std::sin(theta), cos_theta = std::cos(theta);
    for (int j = 0; j < segments; ++j) {
      mesh.vertices.emplace_back(a * sin_theta * cos_phi[j], b * sin_theta * sin_phi[j],
                                 c * cos_theta);
    }
  }
  const int south = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, -c);

  auto ring_vertex = [segments](int i, int j) { return 1 + (i - 1) * segments + j % segments; };
  // Counter-clockwise from outside: going down (theta) then east (phi) turns about +radial.
  for (int j = 0; j < segments; ++j) mesh.faces.push_back({north, ring_vertex(1, j), ring_vertex(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const int upper = ring_vertex(i, j), upper_next = ring_vertex(i, j + 1);
      const int lower = ring_vertex(i + 1, j), lower_next = ring_vertex(i + 1, j + 1);
      mesh.faces.push_back({upper, lower, lower_next});
      mesh.faces.push_back({upper, lower_next, upper_next});
    }
  }
  for (int j = 0; j < segments; ++j) {
    mesh.faces.push_back({ring_vertex(rings - 1, j), south, ring_vertex(rings - 1, j + 1)});
  }
  return mesh;
}

TriangleMesh make_sphere(double r, int subdivisions) { return make_ellipsoid(r, r, r, subdivisions); }

TriangleMesh make_elliptic_cylinder(double a, double b, double length, int segments, int rings) {
  require(a > 0 && b > 0 && length > 0, "cylinder dimensions must be > 0");
  require(segments >= 3 && rings >= 1, "cylinder needs >= 3 segments and >= 1 ring");
  TriangleMesh mesh;
  // Circle i (0..rings) at z = -length/2 + length * i / rings; vertex (i, j) = i * segments + j.
  for (int i = 0; i <= rings; ++i) {
    const double z = length * (static_cast<double>(i) / rings - 0.5);
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * std::numbers::pi * j / segments;
      mesh.vertices.emplace_back(a * std::cos(phi), b * std::sin(phi), z);
    }
  }
  const int bottom_centre = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, -length / 2);
  const int top_centre = bottom_centre + 1;
  mesh.vertices.emplace_back(0, 0, length / 2);

  auto circle_vertex = [segments](int i, int j) { return i * segments + j % segments; };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      // East (phi) then up (z) turns about the outward radial direction.
      const int low = circle_vertex(i, j), low_next = circle_vertex(i, j + 1);
      const int high = circle_vertex(i + 1, j), high_next = circle_vertex(i + 1, j + 1);
      mesh.faces.push_back({low, low_next, high_next});
      mesh.faces.push_back({low, high_next, high});
    }
  }
  for (int j = 0; j < segments; ++j) {
    mesh.faces.push_back({top_centre, circle_vertex(rings, j), circle_vertex(rings, j + 1)});
    mesh.faces.push_back({bottom_centre, circle_vertex(0, j + 1), circle_vertex(0, j)});
  }
  return mesh;
}

// Every step is a smooth injective map, so the icosphere's closed, oriented, self-intersection-free
// surface stays so: (1) a positive radial profile on the unit sphere (the hilum dent on the
// concave +y side and a small off-axis bump), (2) the ellipsoid scaling, (3) a taper along x
// (x kept, y and z scaled by a positive factor), (4) a twist about x (a rotation of each x
// slice), (5) a bend that shifts y by a function of x. The taper breaks the x mirror, the bend
// and the hilum the y mirror, the hilum's tilt, the twist and the bump the z mirror; amplitudes
// are kept small enough that the surface stays star-shaped about its centroid.
namespace {

// Steps (1)-(5) above applied to a unit-sphere mesh, then centred on the volume centroid.
TriangleMesh kidney_from_unit_sphere(TriangleMesh mesh) {
  constexpr double kHalfLength = 0.0275, kHalfWidth = 0.0153, kHalfThickness = 0.0122;
  // Depths and heights are fractions of the radius, widths radians on the unit sphere.
  constexpr double kHilumDepth = 0.30, kHilumWidth = 0.42;
  constexpr double kBumpHeight = 0.06, kBumpWidth = 0.45;
  constexpr double kTaper = 0.14;        // relative thickening per half-length towards +x
  constexpr double kTwistAtPole = 0.30;  // radians of rotation about x at x = +half-length
  constexpr double kBendSag = 0.26;      // tip shift along +y, fraction of the half-length
  // Like a real kidney's, the hilum opens on the concave side but turned towards the front (+z).
  const Eigen::Vector3d hilum_direction = Eigen::Vector3d(0, 1, 0.4).normalized();
  const Eigen::Vector3d bump_direction = Eigen::Vector3d(0.55, -0.45, 0.70).normalized();

  for (auto& v : mesh.vertices) {
    const double radius = 1.0 - kHilumDepth * spherical_gaussian(v, hilum_direction, kHilumWidth) +
                          kBumpHeight * spherical_gaussian(v, bump_direction, kBumpWidth);
    Eigen::Vector3d p(kHalfLength * radius * v.x(), kHalfWidth * radius * v.y(),
                      kHalfThickness * radius * v.z());
    const double along = p.x() / kHalfLength;  // -1 .. 1 from pole to pole
    const double thickness_scale = 1.0 + kTaper * along;
    p.y() *= thickness_scale;
    p.z() *= thickness_scale;
    const double twist = kTwistAtPole * along;
    p = Eigen::Vector3d(p.x(), std::cos(twist) * p.y() - std::sin(twist) * p.z(),
                        std::sin(twist) * p.y() + std::cos(twist) * p.z());
    p.y() += kBendSag * kHalfLength * along * along;
    v = p;
  }
  const Eigen::Vector3d centroid = volume_centroid(mesh);
  for (auto& v : mesh.vertices) v -= centroid;
  return mesh;
}

}  // namespace

TriangleMesh make_kidney(int subdivisions) { return kidney_from_unit_sphere(make_unit_icosphere(subdivisions)); }

TriangleMesh make_kidney_with_faces(int target_faces) {
  return kidney_from_unit_sphere(make_ellipsoid_with_faces(1.0, 1.0, 1.0, target_faces));
}

std::vector<std::string> bundled_shape_names() { return {"ellipsoid", "cylinder", "sphere", "kidney"}; }

TriangleMesh make_bundled_shape(const std::string& name) {
  if (name == "ellipsoid") return make_ellipsoid(0.01, 0.025, 0.04, 4);
  if (name == "sphere") return make_sphere(0.02, 4);
  // Long enough that sections near the middle never reach the caps. Bundled with its axis along
  // x, (x, y, z) <- (z, x, y) (a rotation), so that the arm's home image plane (normal to the
  // object's x) cuts it across: an ellipse of semi-axes 1 cm (object y) and 2.5 cm (object z).
  if (name == "cylinder") {
    TriangleMesh mesh = make_elliptic_cylinder(0.01, 0.025, 0.12, 128, 24);
    for (auto& v : mesh.vertices) v = Eigen::Vector3d(v.z(), v.x(), v.y());
    return mesh;
  }
  if (name == "kidney") return make_kidney(5);
  throw InputError("", "shape", name, "one of: ellipsoid, cylinder, sphere, kidney");
}

}  // namespace usvs::sim
