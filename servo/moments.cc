#include "servo/moments.h"

#include <cmath>

namespace usvs::servo {
namespace {

// 3-point Gauss-Legendre on [0, 1]: exact for polynomials of degree <= 5.
constexpr double kGaussOffset = 0.3872983346207417;  // sqrt(3/5) / 2
constexpr std::array<double, 3> kNodes = {0.5 - kGaussOffset, 0.5, 0.5 + kGaussOffset};
constexpr std::array<double, 3> kWeights = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};

// Powers x^0..x^5 of a value.
inline std::array<double, 6> powers(double v) {
  std::array<double, 6> p;
  p[0] = 1;
  for (int k = 1; k < 6; ++k) p[k] = p[k - 1] * v;
  return p;
}

// Adds one segment's contribution to the moments (eq. 24: m_ij = 1/(i+1) closed int x^(i+1) y^j dy).
template <bool kWithNormals>
void accumulate_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double kx, double ky,
                        SectionIntegrals& out) {
  const Eigen::Vector2d d = b - a;
  for (int q = 0; q < 3; ++q) {
    const Eigen::Vector2d p = a + kNodes[q] * d;
    const auto xp = powers(p.x());
    const auto yp = powers(p.y());
    const double wdy = kWeights[q] * d.y();
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j)
        out.moments.m[moment_index(i, j)] += wdy * xp[i + 1] * yp[j] / (i + 1);
    if constexpr (kWithNormals) {
      const double wkydx = kWeights[q] * d.x() * ky;
      const double wkxdy = kWeights[q] * d.y() * kx;
      for (int i = 0; i <= 4; ++i)
        for (int j = 0; i + j <= 4; ++j) {
          const double xy = xp[i] * yp[j];
          out.normal_integrals.xm[i][j] += wkydx * xy;
          out.normal_integrals.ym[i][j] += wkxdy * xy;
        }
    }
  }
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
  SectionIntegrals out;
  for (const Contour& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k)
      accumulate_segment<false>(c.points[k], c.points[(k + 1) % n], 0, 0, out);
  }
  return out.moments;
}

SectionIntegrals integrate_section(const Section& section) {
  // A normal within 1e-9 rad of the image normal: fx^2 + fy^2 < 1e-18 |f|^2.
  constexpr double kTangentRatio = 1e-18;
  SectionIntegrals out;
  for (const Contour& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& f = c.normals[k];
      const double in_plane = f.x() * f.x() + f.y() * f.y();
      ++out.segment_count;
      if (!(in_plane > kTangentRatio * f.squaredNorm())) {
        ++out.tangent_segments;
        accumulate_segment<false>(c.points[k], c.points[(k + 1) % n], 0, 0, out);
        continue;
      }
      const double kx = f.x() * f.z() / in_plane;
      const double ky = f.y() * f.z() / in_plane;
      accumulate_segment<true>(c.points[k], c.points[(k + 1) % n], kx, ky, out);
    }
  }
  return out;
}

}  // namespace usvs::servo
