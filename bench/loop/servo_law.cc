#include "bench/loop/servo_law.h"

#include <algorithm>
#include <cmath>

#include "servo/se3.h"

namespace usvs::bench {
namespace {

// The floor of the redundant invariants' relative-error weights: an invariant near zero must not
// dominate the least squares.
constexpr double kRedundantWeightFloor = 1e-3;
// The relative change of the estimated period that restarts the compensation's fit.
constexpr double kRestart = 0.15;

}  // namespace

void FeatureFeedforward::reset() {
  fit_.reset();
  period_ = 0;
  X_before_.reset();
}

void FeatureFeedforward::start(double period) {
  period_ = period;
  fit_.emplace(servo::PeriodicEstimatorSettings{
      .period = period,
      .harmonics = config_.compensation_harmonics,
      .forgetting = std::exp(-1.0 / (config_.servo_rate_hz * config_.compensation_memory_s)),
      .prior = 1});
}

std::optional<servo::FeatureVector> FeatureFeedforward::disturbance(const servo::FeatureVector& s,
                                                                    const servo::Matrix6d& L,
                                                                    const Eigen::Isometry3d& odometry) const {
  if (!X_before_) return std::nullopt;
  const double dt = 1.0 / config_.servo_rate_hz;
  const servo::Vector6d u = servo::twist_log(X_before_->inverse() * odometry) / dt;
  return servo::feature_disturbance(s, s_before_, 0.5 * (L + L_before_), u, dt, config_.law.features,
                                    config_.feature_set);
}

void FeatureFeedforward::take(double time, const std::optional<servo::FeatureVector>& d, const servo::FeatureVector& s,
                              const servo::Matrix6d& L, const Eigen::Isometry3d& odometry) {
  const double dt = 1.0 / config_.servo_rate_hz;
  if (d && fit_) fit_->update(time - dt / 2, *d);
  X_before_ = odometry, s_before_ = s, L_before_ = L;
}

servo::FeatureVector FeatureFeedforward::error_term(double time) const {
  if (!fit_) return servo::FeatureVector::Zero();
  const double dt = 1.0 / config_.servo_rate_hz;
  return servo::masked(fit_->predict(time + dt * (0.5 + config_.latency_frames)), config_.law.features) / config_.law.gain;
}

SceneLaw::SceneLaw(const SceneConfig& config) : config_(config), feedforward_(config) {}

void SceneLaw::set_target(const servo::FeatureVector& s_desired, const servo::RedundantVector& s_redundant_desired,
                          const servo::Matrix6d& L_desired, const servo::RedundantInteraction& L_redundant_desired) {
  s_desired_ = s_desired;
  s_redundant_desired_ = s_redundant_desired;
  L_desired_ = L_desired;
  L_redundant_desired_ = L_redundant_desired;
  // The redundant invariants' rows as relative errors, 1 / max(|s_r*|, floor); the six keep
  // normalized_feature_error's weights. With the six's weight (1 / max(|s*|, 1)) the invariants,
  // of order 1e-3..1e-1, barely enter the least squares and change nothing; as relative errors
  // they remove most ambiguous convergences (bench/suites/README.md, "Anatomy nobody tuned").
  redundant_base_ = {};
  redundant_base_.mask = config_.redundant;
  redundant_base_.feature_weights = servo::normalized_feature_error(servo::FeatureVector::Ones(), s_desired);
  for (int k = 0; k < servo::kRedundantCount; ++k)
    redundant_base_.weights[k] = 1.0 / std::max(std::abs(s_redundant_desired[k]), kRedundantWeightFloor);
  images_ = 0;
  L_filtered_.setZero();
  driven_.setZero();
  feedforward_.reset();
  period_estimator_.reset();
  images_since_estimate_ = 0;
  if (!config_.compensation) return;
  if (config_.compensation_period_s > 0) feedforward_.start(config_.compensation_period_s);
  else if (config_.compensation_period_source == SceneConfig::PeriodSource::sensor)
    feedforward_.start(config_.motion.nominal_period());
  else period_estimator_.emplace(servo::PeriodEstimatorSettings{}, 1.0 / config_.servo_rate_hz);
}

const char* SceneLaw::compensation_period_source() const {
  if (!config_.compensation) return "";
  if (config_.compensation_period_s > 0) return "given";
  return config_.compensation_period_source == SceneConfig::PeriodSource::sensor ? "sensor" : "estimated";
}

void SceneLaw::set_desired_interaction(const servo::Matrix6d& L_desired,
                                       const servo::RedundantInteraction& L_redundant_desired) {
  L_desired_ = L_desired;
  L_redundant_desired_ = L_redundant_desired;
}

void SceneLaw::observe(const servo::SectionMeasurement& measurement, const servo::FeatureVector& error, double time,
                       const Eigen::Isometry3d& odometry) {
  if (config_.redundant.any()) redundant_ = measurement.redundant, L_redundant_ = measurement.L_redundant;
  const servo::Matrix6d L_now = servo::choose_interaction(config_.interaction, measurement.L, L_desired_);
  L_filtered_ = images_ == 0 ? L_now : L_filtered_ + (L_now - L_filtered_) / (1.0 + config_.interaction_filter_frames);
  ++images_;
  // Feed-forward: v = -L^+ (lambda e + d_hat) is the law's command for e + d_hat / lambda.
  driven_ = error;
  if (!config_.compensation) return;
  const servo::FeatureVector& s_now = measurement.features.s;
  const std::optional<servo::FeatureVector> d = feedforward_.disturbance(s_now, L_filtered_, odometry);
  if (d && period_estimator_) {
    // Every second, the period from the disturbance so far; one kRestart off the one in use
    // restarts the fit (a breath's own jitter, ~10 % cycle to cycle, moves the estimate less).
    period_estimator_->add(servo::normalized_feature_error(*d, s_desired_));
    if (++images_since_estimate_ >= static_cast<int>(std::lround(config_.servo_rate_hz))) {
      images_since_estimate_ = 0;
      const std::optional<double> period = period_estimator_->period();
      const double in_use = feedforward_.period();
      if (period && (!feedforward_.started() || std::abs(*period - in_use) > kRestart * in_use)) feedforward_.start(*period);
    }
  }
  feedforward_.take(time, d, s_now, L_filtered_, odometry);
  if (feedforward_.started()) driven_ += feedforward_.error_term(time);
}

// The redundant invariants' rows: their L chosen as the six's (current, desired or mean; no
// low-pass), their error to s_r*, and the weights of set_target.
servo::RedundantRows SceneLaw::redundant_rows() const {
  servo::RedundantRows rows = redundant_base_;
  if (!redundant_.defined) rows.mask.reset();
  rows.L = servo::choose_interaction(config_.interaction, L_redundant_, L_redundant_desired_);
  rows.error = redundant_.s - s_redundant_desired_;
  return rows;
}

servo::ControlCommand SceneLaw::command() const {
  if (images_ == 0) return {};
  return config_.redundant.any() ? servo::redundant_velocity_command(L_filtered_, driven_, redundant_rows(), config_.law)
                                 : servo::velocity_command(L_filtered_, driven_, config_.law);
}

servo::Vector6d CommandDelay::push(const servo::Vector6d& v) {
  pending_.push_back(v);
  const servo::Vector6d due = pending_.front();
  pending_.pop_front();
  return due;
}

}  // namespace usvs::bench
