#include "servo/moments.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "servo/section.h"

namespace usvs::servo {
namespace {

Contour polygon(std::vector<Eigen::Vector2d> points) {
  Contour c;
  c.points = std::move(points);
  c.normals.assign(c.points.size(), Eigen::Vector3d(1, 0, 0));
  return c;
}

// Axis-aligned rectangle [x0, x1] x [y0, y1], counter-clockwise.
Contour rectangle(double x0, double y0, double x1, double y1) {
  return polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// Closed form of m_ij over [x0,x1]x[y0,y1]: (x1^(i+1)-x0^(i+1))/(i+1) * (y1^(j+1)-y0^(j+1))/(j+1).
double rectangle_moment(int i, int j, double x0, double y0, double x1, double y1) {
  return (std::pow(x1, i + 1) - std::pow(x0, i + 1)) / (i + 1) *
         (std::pow(y1, j + 1) - std::pow(y0, j + 1)) / (j + 1);
}

TEST(Moments, RectangleMatchesClosedForm) {
  const double x0 = -0.013, y0 = 0.041, x1 = 0.022, y1 = 0.067;
  const Moments m = compute_moments({rectangle(x0, y0, x1, y1)});
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      const double expected = rectangle_moment(i, j, x0, y0, x1, y1);
      EXPECT_NEAR(m(i, j), expected, 1e-13 * std::abs(expected) + 1e-22) << "m" << i << j;
    }
}

TEST(Moments, RotatedRectangleCentralMomentsMatchClosedForm) {
  // A w x h rectangle rotated by theta about its centre (cx, cy): mu20 = A/12 (w^2 c^2 + h^2 s^2),
  // mu02 = A/12 (w^2 s^2 + h^2 c^2), mu11 = A/12 (w^2 - h^2) c s; odd central moments vanish.
  const double w = 0.03, h = 0.012, theta = 0.37, cx = 0.004, cy = 0.055;
  const double c = std::cos(theta), s = std::sin(theta);
  std::vector<Eigen::Vector2d> corners;
  for (auto [u, v] : {std::pair{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}})
    corners.emplace_back(cx + c * u * w - s * v * h, cy + s * u * w + c * v * h);
  const Moments m = compute_moments({polygon(corners)});
  const double A = w * h;
  EXPECT_NEAR(m(0, 0), A, 1e-16);
  EXPECT_NEAR(m(1, 0) / m(0, 0), cx, 1e-15);
  EXPECT_NEAR(m(0, 1) / m(0, 0), cy, 1e-15);
  const CentralMoments mu = central_moments(m);
  const double scale = A * w * w;
  EXPECT_NEAR(mu.mu20, A / 12 * (w * w * c * c + h * h * s * s), 1e-12 * scale);
  EXPECT_NEAR(mu.mu02, A / 12 * (w * w * s * s + h * h * c * c), 1e-12 * scale);
  EXPECT_NEAR(mu.mu11, A / 12 * (w * w - h * h) * c * s, 1e-12 * scale);
  for (double odd : {mu.mu30, mu.mu21, mu.mu12, mu.mu03}) EXPECT_NEAR(odd, 0, 1e-11 * scale * w);
}

TEST(Moments, ClockwiseHoleIsSubtracted) {
  // Outer square minus an off-centre inner square (clockwise): moments are the difference.
  Contour outer = rectangle(-0.02, 0.03, 0.02, 0.07);
  Contour hole = rectangle(-0.005, 0.04, 0.011, 0.052);
  std::reverse(hole.points.begin(), hole.points.end());
  EXPECT_LT(signed_area(hole), 0);
  const Moments m = compute_moments({outer, hole});
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      const double expected = rectangle_moment(i, j, -0.02, 0.03, 0.02, 0.07) -
                              rectangle_moment(i, j, -0.005, 0.04, 0.011, 0.052);
      const double scale = std::pow(0.07, i + j + 2);  // the outer square's magnitude
      EXPECT_NEAR(m(i, j), expected, 1e-13 * scale)
          << "m" << i << j;
    }
}

TEST(Moments, AreaMomentsMatchClosedFormAndFullMoments) {
  // The shoelace sums against the rectangle closed form (with a clockwise hole) and against the
  // Gauss-rule moments on an irregular star polygon.
  Contour outer = rectangle(-0.02, 0.03, 0.02, 0.07);
  Contour hole = rectangle(-0.005, 0.04, 0.011, 0.052);
  std::reverse(hole.points.begin(), hole.points.end());
  const Eigen::Vector3d m = area_moments({outer, hole});
  for (int k = 0; k < 3; ++k) {
    const int i = k == 1, j = k == 2;
    const double expected = rectangle_moment(i, j, -0.02, 0.03, 0.02, 0.07) -
                            rectangle_moment(i, j, -0.005, 0.04, 0.011, 0.052);
    EXPECT_NEAR(m[k], expected, 1e-15 * std::pow(0.07, i + j + 2)) << k;
  }
  std::vector<Eigen::Vector2d> star;
  for (int k = 0; k < 37; ++k) {
    const double t = 2 * std::numbers::pi * k / 37, r = 0.01 * (1 + 0.4 * std::sin(5 * t + 0.3));
    star.emplace_back(0.003 + r * std::cos(t), 0.05 + r * std::sin(t));
  }
  const Eigen::Vector3d shoelace = area_moments({polygon(star)});
  const Moments full = compute_moments({polygon(star)});
  EXPECT_NEAR(shoelace[0], full(0, 0), 1e-14 * full(0, 0));
  EXPECT_NEAR(shoelace[1], full(1, 0), 1e-13 * std::abs(full(1, 0)));
  EXPECT_NEAR(shoelace[2], full(0, 1), 1e-13 * std::abs(full(0, 1)));
}

TEST(Moments, TriangleSecondMomentsMatchVertexFormula) {
  // Centroid and second moments of a triangle: m20 = A/6 (x1^2 + x2^2 + x3^2 + x1x2 + x2x3 + x3x1).
  const Eigen::Vector2d a(0.001, 0.04), b(0.03, 0.05), c(-0.01, 0.08);
  const Moments m = compute_moments({polygon({a, b, c})});
  const double A = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  EXPECT_NEAR(m(0, 0), A, 1e-17);
  EXPECT_NEAR(m(2, 0), A / 6 * (a.x() * a.x() + b.x() * b.x() + c.x() * c.x() + a.x() * b.x() +
                                b.x() * c.x() + c.x() * a.x()), 1e-18);
  EXPECT_NEAR(m(1, 1), A / 12 * (2 * a.x() * a.y() + 2 * b.x() * b.y() + 2 * c.x() * c.y() +
                                 a.x() * b.y() + b.x() * a.y() + b.x() * c.y() + c.x() * b.y() +
                                 c.x() * a.y() + a.x() * c.y()), 1e-18);
}

TEST(Moments, NormalIntegralsOfAConstantKMatchGreen) {
  // With one normal on every segment K is constant, so by Green's theorem (counter-clockwise
  // contour: closed int P dx + Q dy = double int (dQ/dx - dP/dy) dA), xm_ij - ym_ij =
  // Ky closed int x^i y^j dx - Kx closed int x^i y^j dy:
  //   (0,0): 0;   (0,1): -Ky m00;   (1,0): -Kx m00;   (1,1): -Ky m10 - Kx m01;
  //   (2,0): -2 Kx m10;   (0,2): -2 Ky m01.
  Contour c = rectangle(-0.01, 0.04, 0.02, 0.06);
  const Eigen::Vector3d n(0.3, -0.5, 0.8);
  c.normals.assign(4, n);
  const SectionIntegrals s = integrate_section({c});
  const double kx = n.x() * n.z() / (n.x() * n.x() + n.y() * n.y());
  const double ky = n.y() * n.z() / (n.x() * n.x() + n.y() * n.y());
  const Moments m = compute_moments({c});
  const NormalIntegrals& d = s.normal_integrals;
  EXPECT_NEAR(d.xm_minus_ym(0, 0), 0, 1e-16 * 0.03);
  EXPECT_NEAR(d.xm_minus_ym(0, 1), -ky * m(0, 0), 1e-16);
  EXPECT_NEAR(d.xm_minus_ym(1, 0), -kx * m(0, 0), 1e-16);
  EXPECT_NEAR(d.xm_minus_ym(1, 1), -ky * m(1, 0) - kx * m(0, 1), 1e-17);
  EXPECT_NEAR(d.xm_minus_ym(2, 0), -2 * kx * m(1, 0), 1e-17);
  EXPECT_NEAR(d.xm_minus_ym(0, 2), -2 * ky * m(0, 1), 1e-17);
  EXPECT_EQ(d.xm_minus_ym(5, 0), 0);  // beyond order 4
  EXPECT_EQ(s.tangent_segments, 0);
}

// Segments are integrated in pairs, an odd contour's last one alone: rotating where each contour
// starts re-pairs every segment, and must change nothing beyond rounding. Two contours of 7 and 5
// segments (a heptagon with a pentagonal hole), every segment on its own face.
TEST(Moments, IntegralsDoNotDependOnWhereContoursStart) {
  auto ring = [](int n, double radius, double turn, bool hole) {
    Contour c;
    for (int k = 0; k < n; ++k) {
      const double t = (hole ? -1 : 1) * 2 * std::numbers::pi * k / n + turn;
      c.points.emplace_back(0.004 + radius * std::cos(t), 0.05 + 0.8 * radius * std::sin(t));
      c.normals.emplace_back(std::cos(t + 0.3), std::sin(t + 0.3), 0.2 + 0.1 * k);
    }
    return c;
  };
  const Section base = {ring(7, 0.02, 0.1, false), ring(5, 0.006, 0.4, true)};
  const SectionIntegrals reference = integrate_section(base);
  ASSERT_GT(reference.moments(0, 0), 0);
  for (int shift_outer = 0; shift_outer < 7; ++shift_outer) {
    for (int shift_hole = 0; shift_hole < 5; shift_hole += 2) {
      Section rotated = base;
      for (auto [c, shift] : {std::pair{0, shift_outer}, std::pair{1, shift_hole}}) {
        std::rotate(rotated[c].points.begin(), rotated[c].points.begin() + shift,
                    rotated[c].points.end());
        std::rotate(rotated[c].normals.begin(), rotated[c].normals.begin() + shift,
                    rotated[c].normals.end());
      }
      const SectionIntegrals s = integrate_section(rotated);
      for (int k = 0; k < kMomentCount; ++k)
        EXPECT_NEAR(s.moments.m[k], reference.moments.m[k], 1e-14 * std::abs(reference.moments.m[k]))
            << kMomentNames[k] << " shifts " << shift_outer << ", " << shift_hole;
      for (int i = 0; i <= 4; ++i)
        for (int j = 0; i + j <= 4; ++j) {
          const double expected = reference.normal_integrals.xm_minus_ym(i, j);
          EXPECT_NEAR(s.normal_integrals.xm_minus_ym(i, j), expected,
                      1e-13 * std::abs(expected) + 1e-24)
              << i << j;
        }
    }
  }
  // And the area and centroid agree with the closed-form shoelace sums.
  const Eigen::Vector3d shoelace = area_moments(base);
  EXPECT_NEAR(reference.moments(0, 0), shoelace[0], 1e-15 * shoelace[0]);
  EXPECT_NEAR(reference.moments(1, 0), shoelace[1], 1e-14 * std::abs(shoelace[1]));
  EXPECT_NEAR(reference.moments(0, 1), shoelace[2], 1e-14 * std::abs(shoelace[2]));
}

TEST(Moments, TangentSegmentsAreCountedNotDividedThrough) {
  Contour c = rectangle(-0.01, 0.04, 0.02, 0.06);
  c.normals = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {1e-12, 0, -1}};
  const SectionIntegrals s = integrate_section({c});
  EXPECT_EQ(s.tangent_segments, 2);
  EXPECT_EQ(s.segment_count, 4);
  for (const auto& row : s.normal_integrals.difference)
    for (double v : row) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(s.moments(0, 0), 0.03 * 0.02, 1e-17);  // moments are unaffected
}

}  // namespace
}  // namespace usvs::servo
