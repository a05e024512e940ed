#include "servo/polar_contour.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "servo/moments.h"

namespace usvs::servo {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

}  // namespace

int PolarContour::valid_count() const {
  int n = 0;
  for (const auto& s : samples) n += s.valid;
  return n;
}

Contour PolarContour::polygon(const std::vector<Eigen::Vector3d>* vertex_normals) const {
  Contour c;
  c.points.reserve(samples.size());
  std::vector<Eigen::Vector3d> unit_normals;  // each end's normal made unit, so neither dominates
  unit_normals.reserve(samples.size());
  for (size_t k = 0; k < samples.size(); ++k) {
    if (!samples[k].valid) continue;
    c.points.push_back(samples[k].point);
    unit_normals.push_back((vertex_normals ? (*vertex_normals)[k] : samples[k].surface_normal).normalized());
  }
  const size_t n = c.points.size();
  c.normals.resize(n);
  for (size_t k = 0; k < n; ++k) {
    // The sign is irrelevant to K (eq. 19), but the two ends must agree before they are averaged.
    const Eigen::Vector3d& a = unit_normals[k];
    const Eigen::Vector3d& b = unit_normals[k + 1 == n ? 0 : k + 1];
    c.normals[k] = a.dot(b) < 0 ? Eigen::Vector3d(a - b) : Eigen::Vector3d(a + b);
  }
  return c;
}

PolarRays::PolarRays(int count) : step_(kTwoPi / count) {
  if (count < 3) throw std::invalid_argument("PolarRays: expected at least 3 rays, got " + std::to_string(count));
  directions_.reserve(count);
  for (int k = 0; k < count; ++k) directions_.emplace_back(std::cos(k * step_), std::sin(k * step_));
}

PolarContour sample_polar(const Section& section, int angle_count) {
  return sample_polar(section, PolarRays(angle_count));
}

PolarContour sample_polar(const Section& section, const PolarRays& rays) {
  const Eigen::Vector3d m = area_moments(section);
  if (!(m[0] > 0)) {
    PolarContour out;
    out.samples.assign(rays.count(), PolarSample{});
    return out;
  }
  return sample_polar(section, rays, Eigen::Vector2d(m[1] / m[0], m[2] / m[0]));
}

PolarContour sample_polar(const Section& section, const PolarRays& rays, const Eigen::Vector2d& origin) {
  const int angle_count = rays.count();
  PolarContour out;
  out.samples.assign(angle_count, PolarSample{});
  const Eigen::Vector2d g = origin;
  out.centre = g;
  const double step = rays.step();
  std::vector<double> best_t(angle_count, -1);
  auto cross = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) { return p.x() * q.y() - p.y() * q.x(); };
  // Rays are counted on an unwrapped integer index j (angle j * step); ray j is ray j mod N.
  auto ray_of = [angle_count](long j) {
    const long k = j % angle_count;
    return static_cast<int>(k < 0 ? k + angle_count : k);
  };
  // Ray k's crossing with segment a -> b (relative to g), kept if it is the outermost so far.
  auto cross_ray = [&](int k, const Eigen::Vector2d& a, const Eigen::Vector2d& d, const Contour& c, size_t s) {
    const Eigen::Vector2d& u = rays.direction(k);
    // a + s d = t u: solve the 2x2 system by cross products.
    const double denom = cross(d, u);
    if (denom == 0) return;
    const double t = cross(d, a) / denom;
    if (t <= 0) return;
    PolarSample& sample = out.samples[k];
    ++sample.crossings;
    if (t <= best_t[k]) return;
    best_t[k] = t;
    sample.valid = true;
    sample.point = g + t * u;
    sample.outward = Eigen::Vector2d(d.y(), -d.x()).normalized();
    sample.surface_normal = c.normals.empty() ? Eigen::Vector3d::Zero() : c.normals[s];
  };
  for (const Contour& c : section) {
    const size_t n = c.points.size();
    if (n == 0) continue;
    // Each segment a -> b crosses the rays whose angle lies in the swept interval [from, to)
    // (half-open, so that a ray through a vertex is counted once). The index of the first ray
    // at or after each vertex's angle is carried from segment to segment and moved by exact
    // cross-product tests, so only the contour's first vertex needs an angle (atan2).
    Eigen::Vector2d a = c.points[0] - g;
    long first_at_or_after_a = static_cast<long>(std::ceil(std::atan2(a.y(), a.x()) / step));
    for (size_t s = 0; s < n; ++s) {
      const Eigen::Vector2d b = c.points[s + 1 == n ? 0 : s + 1] - g;
      const Eigen::Vector2d d = b - a;
      const double turn = cross(a, b);
      long j = first_at_or_after_a;
      if (turn > 0 || (turn == 0 && a.dot(b) < 0)) {
        // Counter-clockwise: rays from a's index while their angle is before b's.
        for (int guard = 0; guard < angle_count && cross(rays.direction(ray_of(j)), b) > 0; ++guard, ++j)
          cross_ray(ray_of(j), a, d, c, s);
      } else if (turn < 0) {
        // Clockwise (the section is not star-shaped here): rays at or after b, before a.
        auto at_or_after_b = [&](long r) {
          const Eigen::Vector2d& u = rays.direction(ray_of(r));
          const double side = cross(b, u);
          return side > 0 || (side == 0 && b.dot(u) > 0);
        };
        for (int guard = 0; guard < angle_count && at_or_after_b(j - 1); ++guard) {
          --j;
          cross_ray(ray_of(j), a, d, c, s);
        }
      }
      first_at_or_after_a = j;
      a = b;
    }
  }
  for (const auto& s : out.samples)
    if (s.crossings != 1) out.star_shaped = false;
  return out;
}

Eigen::Vector3d polar_tangent(const PolarContour& contour, int k) {
  const Eigen::Vector2d& smoothed = contour.samples[k].tangent;
  if (smoothed.squaredNorm() > 0) return Eigen::Vector3d(smoothed.x(), smoothed.y(), 0);
  const int n = static_cast<int>(contour.samples.size());
  auto neighbour = [&](int direction) -> const PolarSample* {
    for (int j = 1; j < n / 2; ++j) {
      const PolarSample& s = contour.samples[((k + direction * j) % n + n) % n];
      if (s.valid) return &s;
    }
    return nullptr;
  };
  const PolarSample* next = neighbour(+1);
  const PolarSample* previous = neighbour(-1);
  if (!next && !previous) return Eigen::Vector3d::Zero();
  // At either end of an arc of valid rays (the rest missed the section, or lie beyond half a
  // turn), a one-sided difference: a zero tangent would make its normal zero, which the moments
  // read as a surface tangent to the image.
  const Eigen::Vector2d d = (next ? next->point : contour.samples[k].point) -
                            (previous ? previous->point : contour.samples[k].point);
  return Eigen::Vector3d(d.x(), d.y(), 0);
}

void smooth_polar(PolarContour& contour, const PolarRays& rays, int half_window) {
  if (half_window <= 0) return;
  const int n = static_cast<int>(contour.samples.size());
  if (rays.count() != n) {
    throw std::invalid_argument("smooth_polar: " + std::to_string(n) + " samples but " +
                                std::to_string(rays.count()) + " rays");
  }
  const double step = rays.step();
  // Radius and angle (relative to the ray's nominal angle) of every valid noisy sample.
  std::vector<double> radius(n, 0), angle(n, 0);
  for (int j = 0; j < n; ++j) {
    const PolarSample& sample = contour.samples[j];
    if (!sample.valid) continue;
    const Eigen::Vector2d d = sample.point - contour.centre;
    const Eigen::Vector2d& u = rays.direction(j);
    radius[j] = d.norm();
    angle[j] = std::atan2(u.x() * d.y() - u.y() * d.x(), u.dot(d));
  }
  std::vector<PolarSample> smoothed = contour.samples;
  for (int k = 0; k < n; ++k) {
    if (!contour.samples[k].valid) continue;
    // Normal equations of r = a + b x + c x^2, x = angle from ray k.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int used = 0;
    for (int o = -half_window; o <= half_window; ++o) {
      const int j = ((k + o) % n + n) % n;
      if (!contour.samples[j].valid) continue;
      const double x = o * step + angle[j];
      const Eigen::Vector3d phi(1, x, x * x);
      A += phi * phi.transpose();
      rhs += phi * radius[j];
      ++used;
    }
    if (used < 4) continue;
    const Eigen::Vector3d c = A.ldlt().solve(rhs);
    const Eigen::Vector2d& u = rays.direction(k);
    const Eigen::Vector2d u_perp(-u.y(), u.x());
    smoothed[k].point = contour.centre + c[0] * u;
    smoothed[k].tangent = c[1] * u + c[0] * u_perp;
  }
  contour.samples = std::move(smoothed);
}

}  // namespace usvs::servo
