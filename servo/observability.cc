#include "servo/observability.h"

#include <Eigen/SVD>

#include "servo/interaction.h"

namespace usvs::servo {

Observability observability(const Matrix6d& L, const FeatureMask& mask, double rotation_length,
                            double relative_tolerance) {
  Observability o;
  o.rotation_length = rotation_length;
  // Unselected rows zeroed: they add zero singular values and nothing to the row space. Each
  // selected row is made unit: the row space does not change, but the rank decision must not
  // depend on the features' units (a near-circular section makes phi1 and phi2 hundreds, their
  // rows thousands of times longer than those of xg and yg, and would read as rank-deficient).
  Matrix6d A = scale_rotation_columns(L, rotation_length);
  for (int k = 0; k < kFeatureCount; ++k) {
    const double norm = A.row(k).norm();
    if (!mask[k] || !(norm > 0)) A.row(k).setZero();
    else A.row(k) /= norm;
  }
  const Eigen::JacobiSVD<Matrix6d> svd(A, Eigen::ComputeFullV);
  const Vector6d& sigma = svd.singularValues();
  if (!(sigma[0] > 0)) return o;
  for (int k = 0; k < kFeatureCount; ++k)
    if (sigma[k] > relative_tolerance * sigma[0]) ++o.rank;
  const auto V = svd.matrixV().leftCols(o.rank);
  o.projector = V * V.transpose();
  return o;
}

ObservableError observable_part(const Observability& o, const Vector6d& body_twist) {
  Vector6d scaled = body_twist;
  scaled.tail<3>() *= o.rotation_length;
  Vector6d projected = o.projector * scaled;
  projected.tail<3>() /= o.rotation_length;
  ObservableError e;
  e.twist = projected;
  e.position = projected.head<3>().norm();
  e.rotation = projected.tail<3>().norm();
  return e;
}

ObservableError observable_pose_error(const Observability& o, const Eigen::Isometry3d& reached,
                                      const Eigen::Isometry3d& target) {
  return observable_part(o, twist_log(target.inverse() * reached));
}

}  // namespace usvs::servo
