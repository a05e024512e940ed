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

#include "servo/control_law.h"
#include "servo/features.h"
#include "servo/measurement.h"
#include "servo/section.h"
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
// The same from any stack of driving rows (n x 6, in the probe's twist): the rows of every plane of
// a multi-plane probe, each plane's L Ad-transformed, its unselected rows left out.
Observability observability_of_rows(const Eigen::MatrixXd& rows, double rotation_length, double relative_tolerance = 1e-6);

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

// The RMS of a pose covariance's translation and rotation blocks: sqrt of their traces.
struct PoseSpread {
  double position = 0;  // m
  double rotation = 0;  // rad
};
PoseSpread pose_spread(const Matrix6d& pose_covariance);

// The covariance of the twist xi = -L^+ e that a feature error e of covariance C puts the law's
// equilibrium at: L^+ C L^+T, with L^+ the minimum-norm inverse of the rows of `mask` (the
// control law's, control_law.h; the pseudo-inverse when those rows lose rank).
Matrix6d equilibrium_pose_covariance(const Matrix6d& L, const FeatureMask& mask, const Matrix6d& feature_covariance);

// How far from the target a contour error puts the servo's equilibrium, to first order.
//
// A segmentation error moves the measured boundary by delta(l) along its normal (l: arc length).
// By Green's theorem (eq. 23-24) each moment moves by dm_ij = closed integral of x^i y^j delta dl.
// For delta of zero mean and RMS sigma, independent between pieces of length
// `correlation_length` of the contour (shorter than the contour changes over),
//   Cov(dm_a, dm_b) = sigma^2 correlation_length G_ab,   G_ab = sum over contours of the closed
//   integral of f_a f_b dl  (f_a = x^i y^j of moment a),
// and the features' covariance is (ds/dm) Cov(dm) (ds/dm)^T. The law stops where the measured
// features equal s*, that is where s(X) - s* = -(the error), and s(X* exp(xi)) - s* = L(s*) xi to
// first order (eq. 2), so the pose's body twist at the equilibrium is xi = -L^+ (the error) with
// L^+ the minimum-norm inverse of the driving rows (L^-1 for six features; for fewer the
// unobservable directions get no error). Its covariance is L^+ Cov(s) L^+T. With redundant rows
// (`redundant` with a non-empty mask) the law is the weighted least squares of
// redundant_velocity_command, which stops where A^T W e = 0 for the stacked errors e, A = W L:
// xi = -A^+ W e, with the true L standing for the law's L_hat (exact when they agree).
//
// With speckle fixed in the tissue a B-mode contour's error is a fixed function of the pose, not
// a noise that averages out over frames: the servo settles at one such xi. Both RMS values scale
// with sigma * sqrt(correlation_length).
struct ContourErrorEffect {
  bool defined = false;  // the features of `mask` (and the redundant rows) are defined
  Matrix6d feature_covariance = Matrix6d::Zero();  // Cov(s) of the six, feature units squared
  Matrix6d pose_covariance = Matrix6d::Zero();     // Cov(xi), xi = (v [m], w [rad])
  PoseSpread spread;                                // its RMS position [m] and rotation [rad]
};

// `truth`: measure_section of `section` (its ds/dm and L; with redundant rows, measured with
// them). `redundant`: which redundant rows the law stacks and the weights of both the six and
// them (their L comes from `truth`, their errors are not used), or nullptr for the six alone.
ContourErrorEffect contour_error_effect(const Section& section, const SectionMeasurement& truth, const FeatureMask& mask,
                                        double sigma, double correlation_length,
                                        const RedundantRows* redundant = nullptr);

}  // namespace usvs::servo
