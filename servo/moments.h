// Image moments of a cross-section (eq. 1) and the contour integrals of its interaction matrix
// (eq. 25-26), both computed exactly on the polygonal contours by Green's theorem (eq. 23-24).
//
// Every integrand is a monomial x^i y^j (i + j <= 4) along a straight segment times a constant
// of the segment, so one 3-point Gauss-Legendre sum of the 15 monomials per segment (exact to
// degree 5) serves the moments and both normal integrals. K (eq. 19) is constant along a
// segment because the segment lies on one mesh face.
#pragma once

#include <Eigen/Core>
#include <array>

#include "servo/section.h"

namespace usvs::servo {

// Index of m_ij (i + j <= 3) in the order m00 m10 m01 m20 m11 m02 m30 m21 m12 m03.
constexpr int kMomentCount = 10;
constexpr int moment_index(int i, int j) {
  const int order = i + j;
  return order * (order + 1) / 2 + j;
}
constexpr std::array<const char*, kMomentCount> kMomentNames = {
    "m00", "m10", "m01", "m20", "m11", "m02", "m30", "m21", "m12", "m03"};

using MomentVector = Eigen::Matrix<double, kMomentCount, 1>;

// Raw moments m_ij, i + j <= 3, in the image frame (metres^(2+i+j)).
struct Moments {
  MomentVector m = MomentVector::Zero();
  double operator()(int i, int j) const {
    return (i < 0 || j < 0 || i + j > 3) ? 0.0 : m[moment_index(i, j)];
  }
};

// Central moments mu_ij, 2 <= i + j <= 3 (shared/method.md).
struct CentralMoments {
  double mu20, mu11, mu02, mu30, mu21, mu12, mu03;
};
CentralMoments central_moments(const Moments& moments);

// The normal-weighted contour integrals of eq. 25-26, i + j <= 4:
//   xm_ij = closed integral of x^i y^j Ky dx,  ym_ij = closed integral of x^i y^j Kx dy,
// with Kx = fx fz / (fx^2 + fy^2), Ky = fy fz / (fx^2 + fy^2) (eq. 19-20). The interaction
// matrix uses them only as differences (m_vz = xm_ij - ym_ij, m_wx = xm_i,j+1 - ym_i,j+1,
// m_wy = ym_i+1,j - xm_i+1,j), so one integral per monomial is kept:
//   xm_ij - ym_ij = closed integral of x^i y^j (Ky dx - Kx dy).
struct NormalIntegrals {
  std::array<std::array<double, 5>, 5> difference{};  // difference[i][j] = xm_ij - ym_ij
  double xm_minus_ym(int i, int j) const {
    return (i < 0 || j < 0 || i + j > 4) ? 0.0 : difference[i][j];
  }
};

// The segments on the image's border (Contour::on_border, section.h): their share of the closed
// integrals that give the in-plane columns of L in closed form (eq. 25-26 assume every segment
// moves with the tissue), dy[i][j] = integral of x^i y^j dy and dx[i][j] = integral of x^i y^j dx
// over them, i + j <= 4 (moment_interaction subtracts what those segments would have moved).
struct FixedEdgeIntegrals {
  bool any = false;
  std::array<std::array<double, 5>, 5> dy{}, dx{};
  double along_y(int i, int j) const { return (i < 0 || j < 0 || i + j > 4) ? 0.0 : dy[i][j]; }
  double along_x(int i, int j) const { return (i < 0 || j < 0 || i + j > 4) ? 0.0 : dx[i][j]; }
};

// The whole sensing integral of a section in one pass over its segments.
struct SectionIntegrals {
  Moments moments;
  NormalIntegrals normal_integrals;
  FixedEdgeIntegrals fixed_edges;
  // Segments whose surface normal lies (within 1e-9 rad) along the image normal: the surface is
  // tangent to the image plane there, K is unbounded and the out-of-plane columns are undefined.
  // Such segments are left out of the normal integrals, never divided through.
  int tangent_segments = 0;
  int segment_count = 0;
};

// Moments only (no normals needed).
Moments compute_moments(const Section& section);

// (m00, m10, m01) alone, by the closed-form shoelace sums: the area and centre of gravity at a
// fraction of compute_moments' cost (what polar sampling needs every image).
Eigen::Vector3d area_moments(const Section& section);
// Moments and the normal integrals (needs Contour::normals on every contour).
SectionIntegrals integrate_section(const Section& section);

}  // namespace usvs::servo
