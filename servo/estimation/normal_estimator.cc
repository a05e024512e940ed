#include "servo/estimation/normal_estimator.h"

#include <algorithm>
#include <cmath>

namespace usvs::servo {

NormalEstimator::NormalEstimator(int angle_count, const NormalEstimatorSettings& settings)
    : settings_(settings), rls_(angle_count, CurveRls(settings.rls)), window_(angle_count),
      last_depth_(angle_count, 0.0) {}

void NormalEstimator::set_initial_frame(const Eigen::Isometry3d& X_BI) {
  X_IB_ = X_BI.inverse();
  has_initial_frame_ = true;
}

Eigen::Isometry3d NormalEstimator::image_to_initial(const Eigen::Isometry3d& X_BS) const {
  return X_IB_ * X_BS;
}

Eigen::Vector3d NormalEstimator::to_initial(const Eigen::Vector2d& p_S, const Eigen::Isometry3d& X_IS) {
  // The image point (x, y, 0): only the first two columns of the rotation act on it.
  return X_IS.linear().leftCols<2>() * p_S + X_IS.translation();
}

void NormalEstimator::observe(const PolarContour& contour, const Eigen::Isometry3d& X_BS) {
  if (!has_initial_frame_) set_initial_frame(X_BS);
  const Eigen::Isometry3d X_IS = image_to_initial(X_BS);
  for (int k = 0; k < angle_count(); ++k) {
    if (!contour.samples[k].valid) continue;
    auto& w = window_[k];
    w.push_back(to_initial(contour.samples[k].point, X_IS));
    if (static_cast<int>(w.size()) > settings_.window) w.pop_front();
  }
}

int NormalEstimator::initialize() {
  int fitted = 0;
  for (int k = 0; k < angle_count(); ++k) {
    const std::vector<Eigen::Vector3d> points(window_[k].begin(), window_[k].end());
    CurveParameters theta = CurveParameters::Zero();
    if (fit_curve(points, theta, settings_.batch_prior ? 1.0 / settings_.rls.f0 : 0.0)) {
      ++fitted;
    } else if (!points.empty()) {
      // A straight line along iz through the last point: no slope information yet.
      theta[4] = points.back().x();
      theta[5] = points.back().y();
    }
    rls_[k].reset(theta);
    last_depth_[k] = points.empty() ? 0.0 : points.back().z();
    window_[k].clear();
  }
  initialized_ = true;
  ++revision_;
  return fitted;
}

void NormalEstimator::update(const PolarContour& contour, const Eigen::Isometry3d& X_BS) {
  if (!settings_.recursive) return;
  const Eigen::Isometry3d X_IS = image_to_initial(X_BS);
  bool changed = false;
  for (int k = 0; k < angle_count(); ++k) {
    if (!contour.samples[k].valid) continue;
    const Eigen::Vector3d p = to_initial(contour.samples[k].point, X_IS);
    if (std::abs(p.z() - last_depth_[k]) < settings_.min_depth_step) continue;
    rls_[k].update(p);
    last_depth_[k] = p.z();
    changed = true;
  }
  revision_ += changed;
}

std::vector<Eigen::Vector3d> NormalEstimator::normals(const PolarContour& contour,
                                                      const Eigen::Isometry3d& X_BS) const {
  std::vector<Eigen::Vector3d> out(angle_count(), Eigen::Vector3d::Zero());
  const Eigen::Isometry3d X_IS = image_to_initial(X_BS);
  // Rotation from {Ri} to the current probe frame.
  const Eigen::Matrix3d R_SI = X_IS.linear().transpose();
  for (int k = 0; k < angle_count(); ++k) {
    if (!contour.samples[k].valid) continue;
    const double iz = to_initial(contour.samples[k].point, X_IS).z();
    const Eigen::Vector3d d_t = R_SI * rls_[k].tangent(iz);
    out[k] = normal_from_tangents(polar_tangent(contour, k), d_t);
  }
  return out;
}

double normal_cosine(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::min(1.0, std::abs(a.dot(b)) / (a.norm() * b.norm()));
}

double normal_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(normal_cosine(a, b));
}

}  // namespace usvs::servo
