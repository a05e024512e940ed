#include "servo/motion/motion_compensation.h"

#include <cmath>
#include <numbers>

namespace usvs::servo {

FeatureVector feature_disturbance(const FeatureVector& s_now, const FeatureVector& s_before, const Matrix6d& L,
                                  const Vector6d& probe_twist, double dt, const FeatureMask& features,
                                  const FeatureSet& set) {
  FeatureVector d = feature_error(s_now, s_before, set) / dt - L * probe_twist;
  for (int k = 0; k < kFeatureCount; ++k)
    if (!features[k]) d[k] = 0;
  return d;
}

PeriodicDisturbanceEstimator::PeriodicDisturbanceEstimator(const PeriodicEstimatorSettings& settings)
    : settings_(settings) {
  const int m = 2 * settings_.harmonics + 1;
  P_ = settings_.prior * Eigen::MatrixXd::Identity(m, m);
  theta_ = Eigen::MatrixXd::Zero(m, kFeatureCount);
}

Eigen::VectorXd PeriodicDisturbanceEstimator::basis(double t) const {
  Eigen::VectorXd phi(2 * settings_.harmonics + 1);
  phi[0] = 1;
  const double w = 2 * std::numbers::pi / settings_.period;
  for (int h = 1; h <= settings_.harmonics; ++h) {
    phi[2 * h - 1] = std::cos(h * w * t);
    phi[2 * h] = std::sin(h * w * t);
  }
  return phi;
}

void PeriodicDisturbanceEstimator::update(double t, const FeatureVector& d) {
  const Eigen::VectorXd phi = basis(t);
  const Eigen::VectorXd Pphi = P_ * phi;
  const double beta = settings_.forgetting;
  const Eigen::VectorXd gain = Pphi / (beta + phi.dot(Pphi));
  theta_ += gain * (d.transpose() - phi.transpose() * theta_);
  P_ = (P_ - gain * Pphi.transpose()) / beta;
  // Symmetrize against round-off drift over long episodes.
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  ++samples_;
}

FeatureVector PeriodicDisturbanceEstimator::predict(double t) const {
  // Fewer samples than twice the coefficients: the fit would extrapolate its own noise.
  if (samples_ < 2 * theta_.rows()) return FeatureVector::Zero();
  return (basis(t).transpose() * theta_).transpose();
}

}  // namespace usvs::servo
