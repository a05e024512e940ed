// Rigid poses and body twists, in the conventions of shared/method.md.
//  - A probe pose X_OS is the probe (sensor) frame {Rs} expressed in the object frame {O}:
//    p_O = R p_S + t.  As six numbers: (tx ty tz rx ry rz), t in metres, r = theta*u in radians.
//  - A body twist v = (vx vy vz wx wy wz) is expressed in the probe frame; the pose evolves as
//    X(t+dt) = X(t) * exp([v] dt).
#pragma once

#include <Eigen/Geometry>

namespace usvs::servo {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// (tx ty tz rx ry rz) -> pose.
Eigen::Isometry3d pose_from_vector(const Vector6d& tr);
// pose -> (tx ty tz rx ry rz), with |r| in [0, pi].
Vector6d pose_to_vector(const Eigen::Isometry3d& X);

// Rotation vector theta*u -> rotation matrix (exact, Rodrigues).
Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& r);
// Rotation matrix -> rotation vector theta*u, theta in [0, pi].
Eigen::Vector3d rotation_to_vector(const Eigen::Matrix3d& R);

// exp([v] dt) for a body twist v (closed form on SE(3)): the relative motion over dt.
Eigen::Isometry3d twist_exp(const Vector6d& v, double dt);
// The body twist v with twist_exp(v, 1) = X (inverse of twist_exp).
Vector6d twist_log(const Eigen::Isometry3d& X);

// The adjoint of X_PS (frame S in frame P): the body twist of a frame P rigidly attached to S,
// V_P = Ad(X_PS) V_S, with v_P = R v_S + t x (R w_S), w_P = R w_S for X_PS = (R, t). A feature
// of P's image with L_P (s_dot = L_P V_P) has L_P Ad(X_PS) in S's twist (a multi-plane probe).
Matrix6d adjoint(const Eigen::Isometry3d& X_PS);

// Pose error of a reached pose against a target, both in the same frame: the translation
// distance in metres and the theta-u angle of R_target^T R_reached in radians.
struct PoseError {
  Eigen::Vector3d translation;  // t_reached - t_target, object frame [m]
  Eigen::Vector3d rotation;     // theta*u of R_target^T R_reached [rad]
  double position_norm() const { return translation.norm(); }
  double rotation_norm() const { return rotation.norm(); }
};
PoseError pose_error(const Eigen::Isometry3d& reached, const Eigen::Isometry3d& target);

}  // namespace usvs::servo
