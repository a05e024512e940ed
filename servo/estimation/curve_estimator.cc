#include "servo/estimation/curve_estimator.h"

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

namespace {

// phi = (iz^2, iz, 1): the regressor both coordinates share (Phi = phi (x) I2).
Eigen::Vector3d shared_regressor(double iz) { return {iz * iz, iz, 1.0}; }

// Theta's entries (eta_i, tau_i) interleaved, from per-coordinate columns (eta, tau).
CurveParameters interleave(const Eigen::Matrix<double, 3, 2>& by_coordinate) {
  CurveParameters theta;
  for (int i = 0; i < 3; ++i) theta.segment<2>(2 * i) = by_coordinate.row(i).transpose();
  return theta;
}

}  // namespace

bool fit_curve(const std::vector<Eigen::Vector3d>& points, CurveParameters& theta, double prior_precision) {
  // The normal equations (A (x) I2) Theta = sum Phi Y split into A [eta tau] = sum phi Y^T.
  std::set<double> depths;
  Eigen::Matrix3d information = prior_precision * Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 2> rhs = Eigen::Matrix<double, 3, 2>::Zero();
  for (const auto& p : points) {
    depths.insert(p.z());
    const Eigen::Vector3d phi = shared_regressor(p.z());
    information += phi * phi.transpose();
    rhs += phi * p.head<2>().transpose();
  }
  if (depths.size() < 3) return false;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(information);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return false;
  const CurveParameters solution = interleave(ldlt.solve(rhs));
  if (!solution.allFinite()) return false;
  theta = solution;
  return true;
}

CurveRls::CurveRls(const RlsSettings& settings) : settings_(settings) { reset(CurveParameters::Zero()); }

void CurveRls::reset(const CurveParameters& theta0) {
  theta_ = theta0;
  information_ = Eigen::Matrix3d::Identity() / settings_.f0;
}

void CurveRls::update(const Eigen::Vector3d& p) {
  // Eq. 47 on A, then eq. 46: F Phi (Y - Phi^T Theta) = (A^-1 phi) (x) innovation.
  const Eigen::Vector3d phi = shared_regressor(p.z());
  information_ = settings_.beta * information_ + phi * phi.transpose() +
                 (1 - settings_.beta) * settings_.beta0 * Eigen::Matrix3d::Identity();
  const Eigen::Vector2d innovation = p.head<2>() - curve_regressor(p.z()).transpose() * theta_;
  const Eigen::Vector3d gain = information_.ldlt().solve(phi);
  theta_ += interleave(gain * innovation.transpose());
}

Eigen::Vector3d CurveRls::tangent(double iz) const {
  return {2 * theta_[0] * iz + theta_[2], 2 * theta_[1] * iz + theta_[3], 1.0};
}

Eigen::Vector3d normal_from_tangents(const Eigen::Vector3d& in_plane_tangent, const Eigen::Vector3d& curve_tangent) {
  return in_plane_tangent.cross(curve_tangent);
}

}  // namespace usvs::servo
