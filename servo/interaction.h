// Interaction matrices: s_dot = L v for a body twist v = (vx vy vz wx wy wz) of the probe.
//   moment rows (eq. 25-26):  L_mij = [m_vx m_vy m_vz m_wx m_wy m_wz] with
//     m_vx = -i m_(i-1,j)               m_vy = -j m_(i,j-1)
//     m_vz = xm_ij - ym_ij              m_wx = xm_(i,j+1) - ym_(i,j+1)
//     m_wy = -xm_(i+1,j) + ym_(i+1,j)   m_wz = i m_(i-1,j+1) - j m_(i+1,j-1)
//   feature rows: L_s = (ds/dm) L_m (the chain rule through the moments).
// The in-plane columns (vx, vy, wz) need only moments; the out-of-plane ones (vz, wx, wy) need
// the surface normals through the integrals xm, ym.
#pragma once

#include <Eigen/Core>

#include "servo/features.h"
#include "servo/moments.h"
#include "servo/se3.h"

namespace usvs::servo {

using MomentInteraction = Eigen::Matrix<double, kMomentCount, 6>;
// Rows of L for the redundant invariants (features.h), (d phi/dm) L_m like the six features'.
using RedundantInteraction = Eigen::Matrix<double, kRedundantCount, 6>;

// Rows L_mij for the ten moments m00 .. m03, in kMomentNames order.
MomentInteraction moment_interaction(const SectionIntegrals& integrals);

// L_s (6 x 6, rows in feature order). Rows of undefined features are zero.
Matrix6d feature_interaction(const Features& features, const SectionIntegrals& integrals);

// L with its rotation columns divided by `length` (metres): the rotation rates become the speed
// of a point `length` away, so singular values compare translations and rotations in one unit.
Matrix6d scale_rotation_columns(const Matrix6d& L, double length);

}  // namespace usvs::servo
