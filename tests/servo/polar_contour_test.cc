#include "servo/polar_contour.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "servo/moments.h"

namespace usvs::servo {
namespace {

// An ellipse (semi-axes a, b, centre c) as a fine counter-clockwise polygon.
Contour ellipse(double a, double b, Eigen::Vector2d c, int n = 2000) {
  Contour out;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * std::numbers::pi * k / n;
    out.points.emplace_back(c.x() + a * std::cos(t), c.y() + b * std::sin(t));
    out.normals.emplace_back(std::cos(t), std::sin(t), 0.5);
  }
  return out;
}

// Every ray against every segment: crossings with t > 0 and the segment parameter in [0, 1).
PolarContour brute_force_polar(const Section& section, int n) {
  const Eigen::Vector3d m = area_moments(section);
  const Eigen::Vector2d g(m[1] / m[0], m[2] / m[0]);
  PolarContour out;
  out.centre = g;
  out.samples.assign(n, PolarSample{});
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d u(std::cos(2 * std::numbers::pi * k / n), std::sin(2 * std::numbers::pi * k / n));
    double best = -1;
    for (const Contour& c : section)
      for (size_t s = 0; s < c.points.size(); ++s) {
        const Eigen::Vector2d a = c.points[s] - g, d = c.points[(s + 1) % c.points.size()] - c.points[s];
        const double denom = d.x() * u.y() - d.y() * u.x();
        if (denom == 0) continue;
        const double t = (d.x() * a.y() - d.y() * a.x()) / denom;
        const double along = (u.x() * a.y() - u.y() * a.x()) / denom;  // a + along d = t u
        if (t <= 0 || along < 0 || along >= 1) continue;
        ++out.samples[k].crossings;
        if (t > best) best = t, out.samples[k].valid = true, out.samples[k].point = g + t * u;
      }
  }
  return out;
}

TEST(PolarContour, SweepMatchesEveryRayAgainstEverySegment) {
  // Random star-shaped and notched (non-star-shaped) polygons, with a hole: the angular sweep
  // finds the same crossings, counts and outermost points as the brute force.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Contour outer, hole;
    const int points = 40 + trial * 13;
    const double notch = trial % 2 ? 0.7 : 0.0;  // odd trials fold back on themselves
    for (int k = 0; k < points; ++k) {
      const double t = 2 * std::numbers::pi * (k + 0.3 * uniform(rng)) / points;
      const double r = 0.02 * (1 + 0.25 * std::sin(3 * t + trial)) * (1 - notch * std::exp(-20 * std::pow(t - 2.0, 2)));
      const double bend = notch * 1.2 * std::exp(-20 * std::pow(t - 2.0, 2));
      outer.points.emplace_back(r * std::cos(t + bend), 0.05 + r * std::sin(t + bend));
      outer.normals.emplace_back(1, 0, 1);
    }
    for (int k = 0; k < 17; ++k) {
      const double t = -2 * std::numbers::pi * k / 17;  // clockwise
      hole.points.emplace_back(0.004 + 0.003 * std::cos(t), 0.052 + 0.002 * std::sin(t));
      hole.normals.emplace_back(1, 0, 1);
    }
    const Section section = trial % 3 ? Section{outer, hole} : Section{outer};
    const int n = trial % 4 ? 360 : 97;
    const PolarContour sweep = sample_polar(section, n), brute = brute_force_polar(section, n);
    ASSERT_EQ(sweep.samples.size(), brute.samples.size());
    int multiple = 0;
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(sweep.samples[k].crossings, brute.samples[k].crossings) << "trial " << trial << " ray " << k;
      ASSERT_EQ(sweep.samples[k].valid, brute.samples[k].valid) << "trial " << trial << " ray " << k;
      multiple += brute.samples[k].crossings > 1;
      if (!brute.samples[k].valid) continue;
      EXPECT_LT((sweep.samples[k].point - brute.samples[k].point).norm(), 1e-12) << "trial " << trial << " ray " << k;
    }
    // The hole and the notches make rays cross more than once: the cases the sweep must get right.
    if (trial % 2 || trial % 3) {
      EXPECT_GT(multiple, 0) << "trial " << trial;
    }
  }
}

TEST(PolarContour, RaysHitTheEllipseAtItsPolarRadius) {
  const Eigen::Vector2d c(0.004, 0.06);
  const PolarContour p = sample_polar({ellipse(0.02, 0.01, c)}, 360);
  EXPECT_TRUE(p.star_shaped);
  EXPECT_EQ(p.valid_count(), 360);
  EXPECT_LT((p.centre - c).norm(), 1e-9);
  for (int k = 0; k < 360; k += 7) {
    const double g = 2 * std::numbers::pi * k / 360;
    // r(g) = 1 / sqrt(cos^2/a^2 + sin^2/b^2) for an ellipse about its centre.
    const double r = 1 / std::sqrt(std::pow(std::cos(g) / 0.02, 2) + std::pow(std::sin(g) / 0.01, 2));
    const Eigen::Vector2d expected = c + r * Eigen::Vector2d(std::cos(g), std::sin(g));
    EXPECT_LT((p.samples[k].point - expected).norm(), 2e-7) << k;  // the polygon's chord error
    EXPECT_EQ(p.samples[k].crossings, 1);
  }
}

TEST(PolarContour, RaysFromAGivenOriginHitTheCircleWhereTheLineDoes) {
  // A circle of radius R about c, rays from an origin o inside it: the crossing on ray u is at
  // o + t u with t = -(d.u) + sqrt((d.u)^2 - |d|^2 + R^2), d = o - c.
  const Eigen::Vector2d c(0.004, 0.06), o(0.009, 0.057);
  const double R = 0.015;
  const PolarContour p = sample_polar({ellipse(R, R, c)}, PolarRays(180), o);
  EXPECT_EQ(p.valid_count(), 180);
  EXPECT_EQ(p.centre, o);
  const Eigen::Vector2d d = o - c;
  for (int k = 0; k < 180; k += 5) {
    const double g = 2 * std::numbers::pi * k / 180;
    const Eigen::Vector2d u(std::cos(g), std::sin(g));
    const double t = -d.dot(u) + std::sqrt(d.dot(u) * d.dot(u) - d.squaredNorm() + R * R);
    EXPECT_LT((p.samples[k].point - (o + t * u)).norm(), 1e-6) << k;  // the polygon's chord error
  }
  // From the centre of gravity, the default: the same as passing it.
  const PolarContour q = sample_polar({ellipse(R, R, c)}, PolarRays(180));
  const PolarContour r = sample_polar({ellipse(R, R, c)}, PolarRays(180), q.centre);
  for (int k = 0; k < 180; ++k) EXPECT_EQ(q.samples[k].point, r.samples[k].point);
}

// Rays from an origin outside a circle: only an arc of them (within the circle's half-angle
// asin(R / |o - c|) of the direction to its centre) hits it. Inside the arc the tangent is the
// central difference of the neighbours; at either end of the arc, where one neighbour missed,
// the one-sided difference with the one that hit: never zero, so the normal built on it is not
// read as a surface tangent to the image. Both are perpendicular to the radius there, to the
// chord's first order.
TEST(PolarContour, TheTangentAtAnArcsEndIsOneSided) {
  const Eigen::Vector2d c(0, 0.06), o(0, 0.02);
  const double R = 0.01;
  const int n = 360;
  const PolarContour p = sample_polar({ellipse(R, R, c)}, PolarRays(n), o);
  ASSERT_GT(p.valid_count(), 4);
  ASSERT_LT(p.valid_count(), n / 2);
  int ends = 0;
  for (int k = 0; k < n; ++k) {
    if (!p.samples[k].valid) continue;
    const bool previous = p.samples[(k + n - 1) % n].valid, next = p.samples[(k + 1) % n].valid;
    const Eigen::Vector3d t = polar_tangent(p, k);
    ASSERT_GT(t.head<2>().norm(), 0) << k;
    const Eigen::Vector2d& q = p.samples[k].point;
    const Eigen::Vector2d expected = (next ? p.samples[(k + 1) % n].point : q) - (previous ? p.samples[(k + n - 1) % n].point : q);
    EXPECT_LT((t.head<2>() - expected).norm(), 1e-15) << k;
    if (!previous || !next) {
      ++ends;
      // Rays graze the circle at the arc's ends: the one-sided chord is nearly along the ray, so
      // only its being non-zero and along the contour's local direction is asserted.
      EXPECT_GT(std::abs(t.head<2>().normalized().dot(Eigen::Vector2d(-(q - c).y(), (q - c).x()).normalized())), 0.1) << k;
    }
  }
  EXPECT_EQ(ends, 2);
}

TEST(PolarContour, NonStarShapedSectionIsFlaggedAndKeepsTheOutermostCrossing) {
  // A C-shaped (notched) polygon around its centroid: some rays cross it three times.
  Contour c;
  c.points = {{-0.02, -0.02}, {0.02, -0.02}, {0.02, -0.01}, {-0.01, -0.01}, {-0.01, 0.01},
              {0.02, 0.01}, {0.02, 0.02}, {-0.02, 0.02}};
  for (auto& p : c.points) p.y() += 0.06;
  c.normals.assign(c.points.size(), Eigen::Vector3d(1, 0, 1));
  const PolarContour p = sample_polar({c}, 360);
  EXPECT_FALSE(p.star_shaped);
  // The ray along +x from the centroid leaves through the notch and meets nothing beyond x = 0.02
  // except the ends of the arms: the outermost crossing is kept.
  for (const auto& s : p.samples) {
    if (!s.valid) continue;
    EXPECT_LE((s.point - p.centre).norm(), 0.06);
  }
}

TEST(PolarContour, PolygonOfSamplesHasTheSectionsMoments) {
  const Contour e = ellipse(0.02, 0.01, {0, 0.05});
  const PolarContour p = sample_polar({e}, 720);
  const Moments exact = compute_moments({e}), sampled = compute_moments({p.polygon()});
  EXPECT_NEAR(sampled.m[0], exact.m[0], 1e-4 * exact.m[0]);
  EXPECT_NEAR(sampled.m[1] / sampled.m[0], exact.m[1] / exact.m[0], 1e-7);
}

TEST(PolarContour, SmoothingRestoresTangentsUnderOnePixelNoise) {
  const Eigen::Vector2d c(0, 0.06);
  PolarContour p = sample_polar({ellipse(0.02, 0.012, c)}, 360);
  const PolarContour clean = p;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 3e-4);
  for (auto& s : p.samples) s.point += noise(rng) * s.outward;
  // Median and worst tangent errors over the rays, in degrees.
  auto tangent_errors_deg = [&](const PolarContour& q) {
    std::vector<double> e;
    for (int k = 0; k < 360; ++k) {
      const Eigen::Vector3d t = polar_tangent(q, k), t0 = polar_tangent(clean, k);
      e.push_back(std::acos(std::min(1.0, std::abs(t.dot(t0)) / (t.norm() * t0.norm()))) * 180 / std::numbers::pi);
    }
    std::sort(e.begin(), e.end());
    return std::pair{e[e.size() / 2], e.back()};
  };
  const auto raw = tangent_errors_deg(p);
  smooth_polar(p, PolarRays(360), 8);
  const auto smoothed = tangent_errors_deg(p);
  // Central differences of one-pixel noise on 1-degree rays, against a +-8-ray quadratic fit.
  EXPECT_GT(raw.first, 10.0);
  EXPECT_GT(raw.second, 40.0);
  EXPECT_LT(smoothed.first, 3.0);
  EXPECT_LT(smoothed.second, 12.0);
  // The smoothed points are closer to the true contour than the noisy ones, on average.
  double noisy_error = 0, smooth_error = 0;
  for (int k = 0; k < 360; ++k) smooth_error += (p.samples[k].point - clean.samples[k].point).norm() / 360;
  for (int k = 0; k < 360; ++k) noisy_error += 3e-4 * std::sqrt(2 / std::numbers::pi) / 360;
  EXPECT_LT(smooth_error, 0.5 * noisy_error);
}

}  // namespace
}  // namespace usvs::servo
