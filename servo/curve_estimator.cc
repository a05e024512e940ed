#include "servo/curve_estimator.h"

#include <Eigen/Cholesky>
#include <set>

namespace usvs::servo {

Eigen::Matrix<double, 6, 2> curve_regressor(double iz) {
  Eigen::Matrix<double, 6, 2> phi = Eigen::Matrix<double, 6, 2>::Zero();
  phi(0, 0) = phi(1, 1) = iz * iz;
  phi(2, 0) = phi(3, 1) = iz;
  phi(4, 0) = phi(5, 1) = 1;
  return phi;
}

bool fit_curve(const std::vector<Eigen::Vector3d>& points, CurveParameters& theta, double prior_precision) {
  std::set<double> depths;
  Matrix6d normal = prior_precision * Matrix6d::Identity();
  CurveParameters rhs = CurveParameters::Zero();
  for (const auto& p : points) {
    depths.insert(p.z());
    const auto phi = curve_regressor(p.z());
    normal += phi * phi.transpose();
    rhs += phi * p.head<2>();
  }
  if (depths.size() < 3) return false;
  const Eigen::LDLT<Matrix6d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return false;
  theta = ldlt.solve(rhs);
  return theta.allFinite();
}

CurveRls::CurveRls(const RlsSettings& settings) : settings_(settings) { reset(CurveParameters::Zero()); }

void CurveRls::reset(const CurveParameters& theta0) {
  theta_ = theta0;
  F_inverse_ = Matrix6d::Identity() / settings_.f0;
}

void CurveRls::update(const Eigen::Vector3d& p) {
  const auto phi = curve_regressor(p.z());
  F_inverse_ = settings_.beta * F_inverse_ + phi * phi.transpose() +
               (1 - settings_.beta) * settings_.beta0 * Matrix6d::Identity();
  const Eigen::Vector2d innovation = p.head<2>() - phi.transpose() * theta_;
  theta_ += F_inverse_.ldlt().solve(phi * innovation);
}

Eigen::Vector3d CurveRls::tangent(double iz) const {
  return {2 * theta_[0] * iz + theta_[2], 2 * theta_[1] * iz + theta_[3], 1.0};
}

Eigen::Vector3d normal_from_tangents(const Eigen::Vector3d& in_plane_tangent, const Eigen::Vector3d& curve_tangent) {
  return in_plane_tangent.cross(curve_tangent);
}

}  // namespace usvs::servo
