// Which probe motions the features can see at the target, and the pose error along them.
//
// Near the target, s(X* exp(xi)) - s* = L(s*) xi to first order (the body twist xi of the probe,
// eq. 2 with v = xi), so the features fix the component of the pose error in the row space of the
// driving rows of L(s*) and are blind to its null space. With fewer than six features (scenarios
// A, B: five; D: three) the null space is never empty: the paper's "the pose is not observable".
// Lengths and angles are made comparable by a rotation length rho: in the scaled coordinates
// xi_s = (v, rho w) the rotation columns of L are divided by rho (scale_rotation_columns), and the
// projection is orthogonal in those coordinates.
#pragma once

#include "servo/features.h"
#include "servo/se3.h"

namespace usvs::servo {

struct Observability {
  // Numerical rank of the driving rows of L(s*) (rotation columns scaled, each row made unit): the
  // count of singular values above relative_tolerance times the largest. Six: the pose is
  // observable.
  int rank = 0;
  // Orthogonal projector onto the row space, in scaled twist coordinates (v, rho w).
  Matrix6d projector = Matrix6d::Zero();
  double rotation_length = 0.02;  // rho, m
  bool pose_observable() const { return rank == kFeatureCount; }
};

// The observability of the pose from the rows of `mask` of L (columns vx vy vz wx wy wz).
Observability observability(const Matrix6d& L, const FeatureMask& mask, double rotation_length,
                            double relative_tolerance = 1e-6);

struct ObservableError {
  Vector6d twist = Vector6d::Zero();  // the projected body twist (v, w), unscaled
  double position = 0;                // |v| of the projection, m
  double rotation = 0;                // |w| of the projection, rad
};

// The pose error of `reached` against `target` (both probe poses in the object frame) as the body
// twist xi = log(X*^-1 X) (so X = X* exp(xi)), projected onto the row space of `o`.
ObservableError observable_pose_error(const Observability& o, const Eigen::Isometry3d& reached,
                                      const Eigen::Isometry3d& target);
// The same for a body twist given directly.
ObservableError observable_part(const Observability& o, const Vector6d& body_twist);

}  // namespace usvs::servo
