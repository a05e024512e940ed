#include "servo/moments.h"

#include <cmath>

namespace usvs::servo {
namespace {

// 3-point Gauss-Legendre on [0, 1]: exact for polynomials of degree <= 5.
constexpr double kGaussOffset = 0.3872983346207417;  // sqrt(3/5) / 2
constexpr std::array<double, 3> kNodes = {0.5 - kGaussOffset, 0.5, 0.5 + kGaussOffset};
constexpr std::array<double, 3> kWeights = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};

// The monomials x^i y^j, i + j <= 4, flat by degree (moment_index order extended to degree 4).
constexpr int kMonomialCount = 15;
using MonomialVector = Eigen::Matrix<double, kMonomialCount, 1>;

// G = integral over the segment a -> b of the monomials, per unit of the parameter t in [0, 1]:
// sum_q w_q mono(a + t_q (b - a)). Every integrand of eq. 24-26 along a segment is one of these
// times a constant of the segment (dx, dy, K), so one G per segment serves all of them.
MonomialVector segment_monomials(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  MonomialVector g = MonomialVector::Zero();
  const Eigen::Vector2d d = b - a;
  for (int q = 0; q < 3; ++q) {
    const double x = a.x() + kNodes[q] * d.x(), y = a.y() + kNodes[q] * d.y();
    const double w = kWeights[q];
    const double wx = w * x, wy = w * y, x2 = x * x, y2 = y * y, xy = x * y;
    // Written out (moment_index order) so that the compiler keeps it in registers.
    g[0] += w;
    g[1] += wx, g[2] += wy;
    g[3] += wx * x, g[4] += wx * y, g[5] += wy * y;
    g[6] += wx * x2, g[7] += wx * xy, g[8] += wx * y2, g[9] += wy * y2;
    g[10] += wx * x * x2, g[11] += wx * x * xy, g[12] += wx * x * y2, g[13] += wx * y * y2,
        g[14] += wy * y * y2;
  }
  return g;
}

// The three closed contour integrals every section quantity comes from, as monomial vectors:
//   area[k]   = closed integral of mono_k dy          (moments, eq. 24)
//   normal_x[k] = closed integral of mono_k Ky dx     (xm, eq. 25-26)
//   normal_y[k] = closed integral of mono_k Kx dy     (ym)
struct ContourIntegrals {
  MonomialVector area = MonomialVector::Zero();
  MonomialVector normal_x = MonomialVector::Zero();
  MonomialVector normal_y = MonomialVector::Zero();
};

// Eq. 24: m_ij = 1 / (i + 1) closed integral of x^(i+1) y^j dy, for i + j <= 3.
Moments moments_from(const MonomialVector& area) {
  Moments out;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j)
      out.m[moment_index(i, j)] = area[moment_index(i + 1, j)] / (i + 1);
  return out;
}

}  // namespace

CentralMoments central_moments(const Moments& mo) {
  const double m00 = mo(0, 0);
  const double xg = mo(1, 0) / m00, yg = mo(0, 1) / m00;
  CentralMoments c;
  c.mu20 = mo(2, 0) - xg * mo(1, 0);
  c.mu11 = mo(1, 1) - xg * mo(0, 1);
  c.mu02 = mo(0, 2) - yg * mo(0, 1);
  c.mu30 = mo(3, 0) - 3 * xg * mo(2, 0) + 2 * xg * xg * mo(1, 0);
  c.mu21 = mo(2, 1) - 2 * xg * mo(1, 1) - yg * mo(2, 0) + 2 * xg * xg * mo(0, 1);
  c.mu12 = mo(1, 2) - 2 * yg * mo(1, 1) - xg * mo(0, 2) + 2 * yg * yg * mo(1, 0);
  c.mu03 = mo(0, 3) - 3 * yg * mo(0, 2) + 2 * yg * yg * mo(0, 1);
  return c;
}

Moments compute_moments(const Section& section) {
  MonomialVector area = MonomialVector::Zero();
  for (const Contour& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = c.points[k];
      const Eigen::Vector2d& b = c.points[k + 1 == n ? 0 : k + 1];
      area += (b.y() - a.y()) * segment_monomials(a, b);
    }
  }
  return moments_from(area);
}

Eigen::Vector3d area_moments(const Section& section) {
  // Green's theorem on straight segments in closed form (the shoelace sums).
  double m00 = 0, m10 = 0, m01 = 0;
  for (const Contour& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = c.points[k];
      const Eigen::Vector2d& b = c.points[k + 1 == n ? 0 : k + 1];
      const double cross = a.x() * b.y() - b.x() * a.y();
      m00 += cross;
      m10 += (a.x() + b.x()) * cross;
      m01 += (a.y() + b.y()) * cross;
    }
  }
  return Eigen::Vector3d(m00 / 2, m10 / 6, m01 / 6);
}

SectionIntegrals integrate_section(const Section& section) {
  // A normal within 1e-9 rad of the image normal: fx^2 + fy^2 < 1e-18 |f|^2.
  constexpr double kTangentRatio = 1e-18;
  SectionIntegrals out;
  ContourIntegrals sums;
  for (const Contour& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = c.points[k];
      const Eigen::Vector2d& b = c.points[k + 1 == n ? 0 : k + 1];
      const Eigen::Vector3d& f = c.normals[k];
      const double dx = b.x() - a.x(), dy = b.y() - a.y();
      const MonomialVector g = segment_monomials(a, b);
      sums.area += dy * g;
      ++out.segment_count;
      const double in_plane = f.x() * f.x() + f.y() * f.y();
      if (!(in_plane > kTangentRatio * f.squaredNorm())) {
        ++out.tangent_segments;  // K unbounded: left out of the normal integrals
        continue;
      }
      // K (eq. 19-20) is constant along the segment: it lies on one face.
      const double kx = f.x() * f.z() / in_plane, ky = f.y() * f.z() / in_plane;
      sums.normal_x += (ky * dx) * g;
      sums.normal_y += (kx * dy) * g;
    }
  }
  out.moments = moments_from(sums.area);
  for (int i = 0; i <= 4; ++i)
    for (int j = 0; i + j <= 4; ++j) {
      out.normal_integrals.xm[i][j] = sums.normal_x[moment_index(i, j)];
      out.normal_integrals.ym[i][j] = sums.normal_y[moment_index(i, j)];
    }
  return out;
}

}  // namespace usvs::servo
