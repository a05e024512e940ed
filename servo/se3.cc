#include "servo/se3.h"

#include <cmath>

namespace usvs::servo {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

}  // namespace

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& r) {
  const double theta = r.norm();
  if (theta < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(theta, r / theta).toRotationMatrix();
}

Eigen::Vector3d rotation_to_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Isometry3d pose_from_vector(const Vector6d& tr) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation_from_vector(tr.tail<3>());
  X.translation() = tr.head<3>();
  return X;
}

Vector6d pose_to_vector(const Eigen::Isometry3d& X) {
  Vector6d tr;
  tr << X.translation(), rotation_to_vector(X.linear());
  return tr;
}

Eigen::Isometry3d twist_exp(const Vector6d& v, double dt) {
  const Eigen::Vector3d u = v.head<3>() * dt;
  const Eigen::Vector3d w = v.tail<3>() * dt;
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  // V = I + (1 - cos)/theta^2 W + (theta - sin)/theta^3 W^2, with series below ~1e-4 rad.
  double a, b;
  if (theta < 1e-4) {
    const double t2 = theta * theta;
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    a = (1.0 - std::cos(theta)) / (theta * theta);
    b = (theta - std::sin(theta)) / (theta * theta * theta);
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation_from_vector(w);
  X.translation() = (Eigen::Matrix3d::Identity() + a * W + b * W * W) * u;
  return X;
}

Vector6d twist_log(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d w = rotation_to_vector(X.linear());
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  // V^-1 = I - W/2 + (1/theta^2)(1 - (theta/2) cot(theta/2)) W^2.
  double c;
  if (theta < 1e-4) {
    c = 1.0 / 12.0 + theta * theta / 720.0;
  } else {
    c = (1.0 - 0.5 * theta / std::tan(0.5 * theta)) / (theta * theta);
  }
  Vector6d v;
  v.head<3>() = (Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W) * X.translation();
  v.tail<3>() = w;
  return v;
}

PoseError pose_error(const Eigen::Isometry3d& reached, const Eigen::Isometry3d& target) {
  PoseError e;
  e.translation = reached.translation() - target.translation();
  e.rotation = rotation_to_vector(target.linear().transpose() * reached.linear());
  return e;
}

Matrix6d adjoint(const Eigen::Isometry3d& X_PS) {
  const Eigen::Matrix3d& R = X_PS.linear();
  const Eigen::Vector3d& t = X_PS.translation();
  Eigen::Matrix3d t_cross;
  t_cross << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  Matrix6d Ad = Matrix6d::Zero();
  Ad.topLeftCorner<3, 3>() = R;
  Ad.topRightCorner<3, 3>() = t_cross * R;
  Ad.bottomRightCorner<3, 3>() = R;
  return Ad;
}

}  // namespace usvs::servo
