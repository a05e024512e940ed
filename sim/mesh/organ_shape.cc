#include "sim/mesh/organ_shape.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "sim/mesh/mesh_shapes.h"
#include "sim/mesh/shape_draws.h"

namespace usvs::sim {
namespace {

constexpr int kMaxSubdivisions = 8;  // 1,310,720 faces; one more level is past any slicer's need

struct Bump {
  Eigen::Vector3d direction;
  double width;   // radians on the unit sphere
  double height;  // fraction of the radius at irregularity 1, signed
};

// Closest in ratio (not difference), so the face count is always within a factor 2 of the target.
int subdivisions_for(int target_faces) {
  int best = 0;
  double best_error = std::abs(std::log(20.0 / target_faces));
  for (int s = 1; s <= kMaxSubdivisions; ++s) {
    const double error = std::abs(std::log(20.0 * std::pow(4.0, s) / target_faces));
    if (error < best_error) {
      best_error = error;
      best = s;
    }
  }
  return best;
}

}  // namespace

TriangleMesh make_organ_shape(std::uint64_t seed, const OrganShapeParameters& p) {
  if (!(std::isfinite(p.size_mm) && p.size_mm > 0)) throw std::invalid_argument("organ size_mm must be finite and > 0");
  if (!(p.irregularity >= 0 && p.irregularity <= 2)) throw std::invalid_argument("organ irregularity must be in [0, 2]");
  if (p.target_faces < 1 || p.target_faces > 2 * 20 * (1 << (2 * kMaxSubdivisions)))
    throw std::invalid_argument("organ target_faces must be in [1, 2621440]");
  const double r = p.irregularity;

  // Every draw is made whatever the parameters, in a fixed order, so that irregularity and
  // resolution change the shape's amplitude and faceting, never which shape a seed is.
  ShapeDraws draw(seed);
  const double b = draw.uniform(0.45, 0.85);       // middle semi-axis over the long one
  const double c = b * draw.uniform(0.5, 1.0);     // short over the long one
  const int bump_count = 3 + static_cast<int>(draw.uniform(0, 5));  // 3..7
  std::vector<Bump> bumps(bump_count);
  double total_height = 0;
  for (Bump& bump : bumps) {
    bump.direction = draw.direction();
    bump.width = draw.uniform(0.35, 0.7);
    bump.height = draw.uniform(-0.12, 0.12);
    total_height += std::abs(bump.height);
  }
  // Bounds the profile's logarithm below by -(0.25 + 0.34) at irregularity 1, so the radius stays
  // above exp(-1.18) = 0.31 of the ellipsoid's at irregularity 2 wherever the bumps and hilum meet.
  constexpr double kMaxTotalHeight = 0.25;
  if (total_height > kMaxTotalHeight) {
    for (Bump& bump : bumps) bump.height *= kMaxTotalHeight / total_height;
  }
  const bool has_hilum = draw.uniform(0, 1) < 0.5;
  const double hilum_side = draw.uniform(0, 2 * std::numbers::pi);  // around the long axis
  const Eigen::Vector3d hilum_direction =
      Eigen::Vector3d(draw.uniform(-0.25, 0.25), std::cos(hilum_side), std::sin(hilum_side)).normalized();
  const double hilum_width = draw.uniform(0.3, 0.45);
  const double drawn_hilum_depth = draw.uniform(0.25, 0.34);
  const double hilum_depth = has_hilum ? drawn_hilum_depth : 0.0;
  const double taper = r * draw.uniform(-0.15, 0.15);  // relative thickening per half-length
  const double bend_sag = r * draw.uniform(0.05, 0.25);  // tip shift, fraction of the half-length
  const double free_bend_side = draw.uniform(0, 2 * std::numbers::pi);
  // A kidney's hilum opens on its concave side: the bend pulls both tips towards it. The side is
  // the direction of the hilum's point on the ellipsoid, not of its unit-sphere centre.
  const double bend_side = has_hilum ? std::atan2(c * std::sin(hilum_side), b * std::cos(hilum_side))
                                     : free_bend_side;
  const Eigen::Vector3d bend_direction(0, std::cos(bend_side), std::sin(bend_side));

  TriangleMesh mesh = make_sphere(1.0, subdivisions_for(p.target_faces));
  for (Eigen::Vector3d& v : mesh.vertices) {
    double log_radius = -hilum_depth * spherical_gaussian(v, hilum_direction, hilum_width);
    for (const Bump& bump : bumps) log_radius += bump.height * spherical_gaussian(v, bump.direction, bump.width);
    // exp keeps the profile positive without a clamp, and exp(0) = 1 exactly: the plain ellipsoid.
    const double radius = std::exp(r * log_radius);
    Eigen::Vector3d q(radius * v.x(), radius * b * v.y(), radius * c * v.z());
    // Both maps leave x alone and move each x slice within itself (a positive scaling, then a
    // shift), so they are injective and orientation-preserving: the smooth surface cannot fold,
    // and being gentle they keep the faceted one star-shaped about its centroid (tested).
    // |taper * x| <= 0.3 * exp(0.5) < 1 keeps the scaling positive.
    const double along = q.x();
    q.y() *= 1 + taper * along;
    q.z() *= 1 + taper * along;
    q += bend_sag * along * along * bend_direction;
    v = q;
  }

  centre_and_fit(mesh, p.size_mm * 1e-3);
  return mesh;
}

}  // namespace usvs::sim
