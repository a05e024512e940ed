#include "sim/mesh/shape_families.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "sim/mesh/implicit_surface.h"
#include "sim/mesh/mesh_shapes.h"
#include "sim/mesh/shape_draws.h"

namespace usvs::sim {
namespace {

// A rounded cone from a (radius ra) to b (radius rb): distance to the segment minus the radius
// interpolated at the closest point. Not an exact distance where ra != rb, but a smooth function
// with the right zero set for the gentle tapers used here.
struct Capsule {
  Eigen::Vector3d a, b;
  double ra, rb;
  double value(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (p - (a + t * ab)).norm() - (ra + t * (rb - ra));
  }
};

// An ellipsoid with semi-axes `radii` along the columns of `axes`; (|q / radii| - 1) min(radii),
// q in the ellipsoid's frame: exact on the surface and along the axes, smooth elsewhere.
struct Ellipsoid {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d radii;
  double value(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = axes.transpose() * (p - centre);
    return (q.cwiseQuotient(radii).norm() - 1) * radii.minCoeff();
  }
};

// The smooth union of the parts (the polynomial smooth minimum of Quilez, blending within
// `blend` of a seam), and the box the parts lie in.
struct Blend {
  std::vector<Capsule> capsules;
  std::vector<Ellipsoid> ellipsoids;
  double blend = 0.03;

  double value(const Eigen::Vector3d& p) const {
    double f = std::numeric_limits<double>::infinity();
    const auto unite = [&](double d) {
      const double h = std::max(blend - std::abs(f - d), 0.0) / blend;
      f = std::min(f, d) - 0.25 * h * h * blend;
    };
    for (const Capsule& c : capsules) unite(c.value(p));
    for (const Ellipsoid& e : ellipsoids) unite(e.value(p));
    return f;
  }
  void bounds(Eigen::Vector3d& lower, Eigen::Vector3d& upper) const {
    lower.setConstant(std::numeric_limits<double>::infinity());
    upper = -lower;
    for (const Capsule& c : capsules) {
      const double r = std::max(c.ra, c.rb);
      for (const Eigen::Vector3d& end : {c.a, c.b}) {
        lower = lower.cwiseMin(end - Eigen::Vector3d::Constant(r));
        upper = upper.cwiseMax(end + Eigen::Vector3d::Constant(r));
      }
    }
    for (const Ellipsoid& e : ellipsoids) {
      const Eigen::Vector3d reach = Eigen::Vector3d::Constant(e.radii.maxCoeff());
      lower = lower.cwiseMin(e.centre - reach);
      upper = upper.cwiseMax(e.centre + reach);
    }
  }
  double thinnest() const {
    double r = std::numeric_limits<double>::infinity();
    for (const Capsule& c : capsules) r = std::min({r, c.ra, c.rb});
    for (const Ellipsoid& e : ellipsoids) r = std::min(r, e.radii.minCoeff());
    return r;
  }
};

// A unit vector perpendicular to d, turned by `angle` about d from a fixed reference.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& d, double angle) {
  const Eigen::Vector3d reference = std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = d.cross(reference).normalized(), e2 = d.cross(e1);
  return std::cos(angle) * e1 + std::sin(angle) * e2;
}

// A wandering polyline of `segments` steps of length `length / segments` from `start` along
// `direction`, each step turned by up to `wander` radians about a drawn perpendicular axis.
std::vector<Eigen::Vector3d> wandering_path(ShapeDraws& draw, Eigen::Vector3d start, Eigen::Vector3d direction,
                                            double length, int segments, double wander) {
  std::vector<Eigen::Vector3d> path = {start};
  for (int k = 0; k < segments; ++k) {
    const double turn = wander * draw.uniform(-1, 1);
    const Eigen::Vector3d axis = perpendicular(direction, draw.uniform(0, 2 * std::numbers::pi));
    direction = (Eigen::AngleAxisd(turn, axis) * direction).normalized();
    start += (length / segments) * direction;
    path.push_back(start);
  }
  return path;
}

void add_tube(Blend& shape, const std::vector<Eigen::Vector3d>& path, double r_start, double r_end) {
  const int n = static_cast<int>(path.size()) - 1;
  for (int k = 0; k < n; ++k)
    shape.capsules.push_back({path[k], path[k + 1], r_start + (r_end - r_start) * k / n,
                              r_start + (r_end - r_start) * (k + 1) / n});
}

// Long bone along x in [-0.5, 0.5].
Blend long_bone(ShapeDraws& draw, double irregularity) {
  Blend bone;
  bone.blend = 0.03;
  const double shaft = draw.uniform(0.045, 0.07);
  const double bow = irregularity * draw.uniform(0, 0.04);
  const double bow_side = draw.uniform(0, 2 * std::numbers::pi);
  const Eigen::Vector3d bow_direction(0, std::cos(bow_side), std::sin(bow_side));
  std::vector<Eigen::Vector3d> axis;
  std::vector<double> radius;
  for (int k = 0; k <= 8; ++k) {
    const double x = -0.42 + 0.84 * k / 8;
    axis.push_back(Eigen::Vector3d(x, 0, 0) + bow * (1 - std::pow(x / 0.42, 2)) * bow_direction);
    radius.push_back(shaft * (1 + 0.6 * std::pow(std::abs(x) / 0.42, 4)));  // flaring to the ends
  }
  for (int k = 0; k < 8; ++k) bone.capsules.push_back({axis[k], axis[k + 1], radius[k], radius[k + 1]});
  // Distal end: two condyles side by side.
  const double spread = draw.uniform(0.04, 0.07);
  for (const double side : {-1.0, 1.0}) {
    const Eigen::Vector3d radii =
        Eigen::Vector3d(0.06, 0.05, 0.065) * (1 + irregularity * draw.uniform(-0.15, 0.15));
    bone.ellipsoids.push_back({Eigen::Vector3d(0.44, side * spread, 0), Eigen::Matrix3d::Identity(), radii});
  }
  // Proximal end: a head on a neck with a trochanter, or a plateau.
  const bool head = draw.uniform(0, 1) < 0.5;
  const double neck_angle = draw.uniform(0.6, 0.9), neck_length = draw.uniform(0.07, 0.1);
  const double head_radius = draw.uniform(0.06, 0.08);
  const Eigen::Vector3d plateau(0.05, draw.uniform(0.09, 0.12), draw.uniform(0.07, 0.1));
  if (head) {
    const Eigen::Vector3d root(-0.40, 0, 0);
    const Eigen::Vector3d end = root + neck_length * Eigen::Vector3d(-std::cos(neck_angle), std::sin(neck_angle), 0);
    bone.capsules.push_back({root, end, 0.8 * shaft, 0.8 * shaft});
    bone.ellipsoids.push_back({end, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(head_radius)});
    bone.ellipsoids.push_back({Eigen::Vector3d(-0.42, -0.05, 0), Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, 0.04, 0.04)});
  } else {
    bone.ellipsoids.push_back({Eigen::Vector3d(-0.45, 0, 0), Eigen::Matrix3d::Identity(), plateau});
  }
  return bone;
}

// A vessel: a trunk of 8 steps and up to three branches, Murray's law at each branching.
Blend vessel_tree(ShapeDraws& draw, double irregularity) {
  Blend vessel;
  vessel.blend = 0.02;
  const double trunk_radius = draw.uniform(0.07, 0.1);
  const std::vector<Eigen::Vector3d> trunk =
      wandering_path(draw, {-0.5, 0, 0}, Eigen::Vector3d::UnitX(), 1.0, 8, 0.25 * irregularity);
  const int branch_count = 1 + static_cast<int>(draw.uniform(0, 3));  // 1..3
  struct Branch {
    int at;
    double angle, roll, length, ratio;
    std::vector<Eigen::Vector3d> path;
  };
  std::vector<Branch> branches(3);
  for (int b = 0; b < 3; ++b) {
    Branch& branch = branches[b];
    branch.at = 2 + 2 * b + static_cast<int>(draw.uniform(0, 2));  // trunk points 2..7, in order
    branch.angle = draw.uniform(0.5, 1.2);
    branch.roll = draw.uniform(0, 2 * std::numbers::pi);
    branch.length = draw.uniform(0.3, 0.5);
    branch.ratio = draw.uniform(0.5, 0.75);
    const Eigen::Vector3d along = (trunk[std::min(branch.at + 1, 8)] - trunk[branch.at - 1]).normalized();
    const Eigen::Vector3d out = Eigen::AngleAxisd(branch.angle, perpendicular(along, branch.roll)) * along;
    branch.path = wandering_path(draw, trunk[branch.at], out, branch.length, 4, 0.2 * irregularity);
  }
  // The trunk narrows at each branching: r_before^3 = r_after^3 + r_branch^3.
  double r = trunk_radius;
  int from = 0;
  for (int b = 0; b < branch_count; ++b) {
    const Branch& branch = branches[b];
    add_tube(vessel, std::vector<Eigen::Vector3d>(trunk.begin() + from, trunk.begin() + branch.at + 1), r, r);
    const double r_branch = branch.ratio * r;
    add_tube(vessel, branch.path, r_branch, 0.85 * r_branch);
    r = std::cbrt(r * r * r - r_branch * r_branch * r_branch);
    from = branch.at;
  }
  add_tube(vessel, std::vector<Eigen::Vector3d>(trunk.begin() + from, trunk.end()), r, 0.9 * r);
  return vessel;
}

// Two to four lobes along an arc.
Blend lobed_organ(ShapeDraws& draw, double irregularity) {
  Blend organ;
  organ.blend = 0.06;
  const int lobe_count = 2 + static_cast<int>(draw.uniform(0, 3));  // 2..4
  const double sag = irregularity * draw.uniform(0, 0.15);
  std::vector<Ellipsoid> lobes;
  double x = 0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d radii(draw.uniform(0.18, 0.3), draw.uniform(0.15, 0.25), draw.uniform(0.1, 0.18));
    const Eigen::Vector3d tilt_axis = draw.direction();
    const double tilt = irregularity * draw.uniform(0, 0.4);
    const double lift = irregularity * draw.uniform(-0.05, 0.05);
    const double overlap = draw.uniform(0.55, 0.75);  // centre spacing over the two lobes' half-lengths
    if (k >= lobe_count) continue;
    // Each lobe overlaps the previous one, so that the lobes join through a cleft.
    if (k > 0) x += overlap * (lobes.back().radii.x() + radii.x());
    lobes.push_back({Eigen::Vector3d(x, 0, lift), Eigen::AngleAxisd(tilt, tilt_axis).toRotationMatrix(), radii});
  }
  // Centred along x, on an arc sagging by `sag` of the chain's length at its middle.
  const double middle = 0.5 * x, half = std::max(0.5 * x, 1e-9);
  for (Ellipsoid& lobe : lobes) {
    const double u = (lobe.centre.x() - middle) / half;
    lobe.centre.x() -= middle;
    lobe.centre.y() = sag * 2 * half * (1 - u * u);
    organ.ellipsoids.push_back(lobe);
  }
  return organ;
}

// A trunk with four legs, a neck and head and a tail.
Blend limbed_animal(ShapeDraws& draw, double irregularity) {
  Blend animal;
  animal.blend = 0.03;
  const double girth = draw.uniform(0.85, 1.15);
  animal.ellipsoids.push_back({Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.32, 0.12 * girth, 0.11 * girth)});
  for (const double front : {-1.0, 1.0})
    for (const double side : {-1.0, 1.0}) {
      const double length = 0.35 * draw.uniform(0.85, 1.15);
      const double splay = irregularity * draw.uniform(-0.05, 0.05);
      animal.capsules.push_back({Eigen::Vector3d(0.2 * front, 0.07 * side * girth, -0.05),
                                 Eigen::Vector3d(0.2 * front + splay, 0.09 * side * girth, -length), 0.045, 0.032});
    }
  const double neck_rise = draw.uniform(0.08, 0.14), head_size = draw.uniform(0.8, 1.2);
  const Eigen::Vector3d neck_end(0.4, 0, 0.04 + neck_rise);
  animal.capsules.push_back({Eigen::Vector3d(0.28, 0, 0.04), neck_end, 0.05, 0.045});
  animal.ellipsoids.push_back({neck_end + Eigen::Vector3d(0.05, 0, 0.03), Eigen::Matrix3d::Identity(),
                               head_size * Eigen::Vector3d(0.09, 0.06, 0.06)});
  const double tail_lift = irregularity * draw.uniform(-0.1, 0.1);
  animal.capsules.push_back({Eigen::Vector3d(-0.3, 0, 0.03), Eigen::Vector3d(-0.5, 0, 0.1 + tail_lift), 0.03, 0.02});
  return animal;
}

}  // namespace

const std::vector<std::string>& shape_family_names() {
  static const std::vector<std::string> names = {"organ", "bone", "vessel", "lobed", "limbed"};
  return names;
}

const std::string& shape_family_name(ShapeFamily family) { return shape_family_names()[static_cast<int>(family)]; }

ShapeFamily shape_family_from_name(const std::string& name) {
  const auto& names = shape_family_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::invalid_argument("unknown shape family '" + name + "'");
  return static_cast<ShapeFamily>(it - names.begin());
}

TriangleMesh make_family_shape(ShapeFamily family, std::uint64_t seed, const OrganShapeParameters& p) {
  if (family == ShapeFamily::organ) return make_organ_shape(seed, p);
  if (!(std::isfinite(p.size_mm) && p.size_mm > 0)) throw std::invalid_argument("shape size_mm must be finite and > 0");
  if (!(p.irregularity >= 0 && p.irregularity <= 2)) throw std::invalid_argument("shape irregularity must be in [0, 2]");
  if (p.target_faces < 200 || p.target_faces > 2621440)
    throw std::invalid_argument("shape target_faces must be in [200, 2621440]");
  // Every draw is made whatever the parameters, so irregularity changes a seed's amplitude only.
  ShapeDraws draw(seed ^ (static_cast<std::uint64_t>(family) << 56));
  const Blend shape = family == ShapeFamily::bone     ? long_bone(draw, p.irregularity)
                      : family == ShapeFamily::vessel ? vessel_tree(draw, p.irregularity)
                      : family == ShapeFamily::lobed  ? lobed_organ(draw, p.irregularity)
                                                      : limbed_animal(draw, p.irregularity);
  Eigen::Vector3d lower, upper;
  shape.bounds(lower, upper);
  const auto f = [&](const Eigen::Vector3d& x) { return shape.value(x); };
  // Marching tetrahedra gives about (surface area / cell^2) times a constant faces: each pass
  // measures the constant and the next meets the target (three passes land within ~10 %),
  // never coarser than 2/3 of the thinnest part's radius (which would cut a limb or a branch).
  const auto mesh_at = [&](double cell) {
    const Eigen::Vector3d margin = Eigen::Vector3d::Constant(shape.blend + 2 * cell);
    return mesh_level_set(f, lower - margin, upper + margin, cell);
  };
  const double finest_needed = shape.thinnest() / 1.5;
  double cell = std::min((upper - lower).maxCoeff() / 40, finest_needed);
  TriangleMesh mesh = mesh_at(cell);
  for (int pass = 0; pass < 2; ++pass) {
    const double next = std::min(cell * std::sqrt(static_cast<double>(mesh.faces.size()) / p.target_faces), finest_needed);
    if (std::abs(next / cell - 1) < 0.05) break;
    mesh = mesh_at(cell = next);
  }
  centre_and_fit(mesh, p.size_mm * 1e-3);
  return mesh;
}

}  // namespace usvs::sim
