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

// Segments are integrated two at a time, one per SIMD lane (SSE2 or NEON: two doubles). Each lane
// does the scalar arithmetic of its own segment, so the result does not depend on the lane
// width; lane sums are added at the end.
using Lanes = Eigen::Array2d;
using MonomialLanes = std::array<Lanes, kMonomialCount>;

// G = integral over the segment a -> a + d of the monomials, per unit of the parameter t in
// [0, 1]: sum_q w_q mono(a + t_q d). Every integrand of eq. 24-26 along a segment is one of
// these times a constant of the segment (dx, dy, K), so one G per segment serves all of them.
// Inlined into its one caller so that G stays in registers.
[[gnu::always_inline]] inline MonomialLanes segment_monomials(const Lanes& ax, const Lanes& ay,
                                                              const Lanes& dx, const Lanes& dy) {
  MonomialLanes g;
  g.fill(Lanes::Zero());
  g[0] = Lanes::Ones();  // the weights sum to 1
  for (int q = 0; q < 3; ++q) {
    const Lanes x = ax + kNodes[q] * dx, y = ay + kNodes[q] * dy;
    const double w = kWeights[q];
    // Each monomial of degree n + 1 is one product with one of degree n.
    const Lanes p10 = w * x, p01 = w * y;
    const Lanes p20 = p10 * x, p11 = p10 * y, p02 = p01 * y;
    const Lanes p30 = p20 * x, p21 = p20 * y, p12 = p11 * y, p03 = p02 * y;
    g[1] += p10, g[2] += p01;
    g[3] += p20, g[4] += p11, g[5] += p02;
    g[6] += p30, g[7] += p21, g[8] += p12, g[9] += p03;
    g[10] += p30 * x, g[11] += p30 * y, g[12] += p21 * y, g[13] += p12 * y, g[14] += p03 * y;
  }
  return g;
}

// The two closed contour integrals every section quantity comes from, as monomial vectors:
//   area[k]   = closed integral of mono_k dy                 (moments, eq. 24)
//   normal[k] = closed integral of mono_k (Ky dx - Kx dy)    (xm - ym, eq. 25-26)
// kNormals = false skips the normal integrals (moments only).
template <bool kNormals>
class ContourIntegrals {
 public:
  ContourIntegrals() {
    area_.fill(Lanes::Zero());
    normal_.fill(Lanes::Zero());
  }

  // Adds every segment of `contour`, whose normals[k] give (Kx, Ky) through `k_of`. Segments go
  // in pairs; a contour's odd last segment is paired with a zero-length one, whose weights (dy
  // and Ky dx - Kx dy) are zero.
  template <class KOf>
  void add_contour(const Contour& contour, KOf&& k_of) {
    const auto& p = contour.points;
    const size_t n = p.size();
    for (size_t k = 0; k < n; k += 2) {
      const size_t k1 = k + 1 < n ? k + 1 : k;
      const Eigen::Vector2d& a0 = p[k];
      const Eigen::Vector2d& b0 = p[k + 1 == n ? 0 : k + 1];
      const Eigen::Vector2d& a1 = p[k1];
      const Eigen::Vector2d& b1 = k + 1 < n ? p[k + 2 >= n ? k + 2 - n : k + 2] : a1;
      // Built from registers (not stored lane by lane) so that no load waits on two stores.
      const Lanes ax(a0.x(), a1.x()), ay(a0.y(), a1.y());
      const Lanes dx(b0.x() - a0.x(), b1.x() - a1.x()), dy(b0.y() - a0.y(), b1.y() - a1.y());
      const MonomialLanes g = segment_monomials(ax, ay, dx, dy);
      for (int i = 0; i < kMonomialCount; ++i) area_[i] += dy * g[i];
      if constexpr (kNormals) {
        const Eigen::Vector2d K0 = k_of(k), K1 = k + 1 < n ? k_of(k1) : Eigen::Vector2d::Zero();
        const Lanes weight = Lanes(K0.y(), K1.y()) * dx - Lanes(K0.x(), K1.x()) * dy;
        for (int i = 0; i < kMonomialCount; ++i) normal_[i] += weight * g[i];
      }
    }
  }

  // Sums over every added segment.
  MonomialVector area() const { return total(area_); }
  MonomialVector normal() const { return total(normal_); }

 private:
  static MonomialVector total(const MonomialLanes& lanes) {
    MonomialVector out;
    for (int i = 0; i < kMonomialCount; ++i) out[i] = lanes[i][0] + lanes[i][1];
    return out;
  }

  MonomialLanes area_, normal_;
};

// Eq. 24: m_ij = 1 / (i + 1) closed integral of x^(i+1) y^j dy, for i + j <= 3.
Moments moments_from(const MonomialVector& area) {
  Moments out;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j)
      out.m[moment_index(i, j)] = area[moment_index(i + 1, j)] / (i + 1);
  return out;
}

// A border segment a -> b into the fixed-edge integrals: 3-point Gauss-Legendre in the segment's
// parameter, exact for the degree-4 monomials.
void add_fixed_edge(const Eigen::Vector2d& a, const Eigen::Vector2d& b, FixedEdgeIntegrals& out) {
  out.any = true;
  const Eigen::Vector2d d = b - a;
  for (int q = 0; q < 3; ++q) {
    const Eigen::Vector2d p = a + kNodes[q] * d;
    double x_power = 1;
    for (int i = 0; i <= 4; ++i, x_power *= p.x()) {
      double monomial = x_power;
      for (int j = 0; i + j <= 4; ++j, monomial *= p.y()) {
        out.dy[i][j] += kWeights[q] * monomial * d.y();
        out.dx[i][j] += kWeights[q] * monomial * d.x();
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
  ContourIntegrals<false> sums;
  for (const Contour& c : section) sums.add_contour(c, [](size_t) { return Eigen::Vector2d::Zero(); });
  return moments_from(sums.area());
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
  ContourIntegrals<true> sums;
  for (const Contour& c : section) {
    out.segment_count += static_cast<int>(c.points.size());
    // (Kx, Ky) of eq. 19-20, constant along a segment because it lies on one face; zero on a
    // tangent segment, where K is unbounded: it is left out of the normal integrals.
    sums.add_contour(c, [&](size_t k) -> Eigen::Vector2d {
      if (c.border_segment(k)) {  // on the image's border: does not move with the tissue
        add_fixed_edge(c.points[k], c.points[k + 1 == c.points.size() ? 0 : k + 1], out.fixed_edges);
        return Eigen::Vector2d::Zero();
      }
      const Eigen::Vector3d& f = c.normals[k];
      const double in_plane = f.x() * f.x() + f.y() * f.y();
      if (!(in_plane > kTangentRatio * f.squaredNorm())) {
        ++out.tangent_segments;
        return Eigen::Vector2d::Zero();
      }
      return Eigen::Vector2d(f.x(), f.y()) * (f.z() / in_plane);
    });
  }
  out.moments = moments_from(sums.area());
  const MonomialVector normal = sums.normal();
  for (int i = 0; i <= 4; ++i)
    for (int j = 0; i + j <= 4; ++j)
      out.normal_integrals.difference[i][j] = normal[moment_index(i, j)];
  return out;
}

}  // namespace usvs::servo
