// The scene's control law as an object with stages, one call per servo image:
//   L_hat      the interaction estimate the scene chooses (current L(s), desired L(s*) or their
//              mean), low-passed over servo.interaction_filter_frames images
//   feed-forward  servo.compensation: the periodic feature disturbance of a moving object,
//              estimated by RLS and predicted to the middle of the command's period
//              (servo/motion/motion_compensation.h), added to the error as d_hat / lambda
//   command    v = -lambda L_hat^+ e (eq. 55-56), or the weighted least squares over the six
//              features and servo.redundant_features' invariants; speed limits (control_law.h)
// and, applied to any twist (the law's or an agent's), the latency queue of
// servo.latency_frames images (CommandDelay). Mutable, one per episode; the episode
// (bench/loop/episode.h) feeds it and the env asks it for the scene's twist.
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <optional>

#include "bench/scene/scene.h"
#include "servo/control_law.h"
#include "servo/features.h"
#include "servo/measurement.h"
#include "servo/motion/motion_compensation.h"
#include "servo/motion/period_estimator.h"

namespace usvs::bench {

// servo.compensation on one image plane's features: the feature disturbance since the previous
// image, d_k = (s_k - s_(k-1)) / dt - L u_k (servo::feature_disturbance; L the plane's rows in the
// probe's twist averaged over the two images, u the probe's odometry twist over the period),
// fitted on the Fourier series of the period in use, and its prediction at the middle of the
// interval the next command acts over (plus the latency) as an error term d_hat / lambda. The
// probe's own plane's is SceneLaw's; each further plane of a multi-plane probe has one, on the
// period SceneLaw uses.
class FeatureFeedforward {
 public:
  explicit FeatureFeedforward(const SceneConfig& config) : config_(config) {}
  void reset();               // no previous image, no fit, no period
  void start(double period);  // a new fit on this period
  bool started() const { return fit_.has_value(); }
  double period() const { return period_; }  // 0: none
  // The disturbance since the previous image (nullopt on the first), s and L at this image.
  std::optional<servo::FeatureVector> disturbance(const servo::FeatureVector& s, const servo::Matrix6d& L,
                                                  const Eigen::Isometry3d& odometry) const;
  // The fit takes d (when started and given) at the interval's middle; the image becomes the
  // previous one.
  void take(double time, const std::optional<servo::FeatureVector>& d, const servo::FeatureVector& s,
            const servo::Matrix6d& L, const Eigen::Isometry3d& odometry);
  // d_hat / lambda for the command of the image at `time` (zero without a fit), the law's rows.
  servo::FeatureVector error_term(double time) const;

 private:
  const SceneConfig& config_;
  std::optional<servo::PeriodicDisturbanceEstimator> fit_;
  double period_ = 0;
  std::optional<Eigen::Isometry3d> X_before_;
  servo::FeatureVector s_before_ = servo::FeatureVector::Zero();
  servo::Matrix6d L_before_ = servo::Matrix6d::Zero();
};

class SceneLaw {
 public:
  explicit SceneLaw(const SceneConfig& config);

  // The target: s*, its redundant invariants and the L(s*) the desired and mean choices use.
  // Resets the filter and the compensation (a new episode's first servo image follows).
  void set_target(const servo::FeatureVector& s_desired, const servo::RedundantVector& s_redundant_desired,
                  const servo::Matrix6d& L_desired, const servo::RedundantInteraction& L_redundant_desired);
  // The model-free L(s*) follows the estimator's curves: replaced when they changed.
  void set_desired_interaction(const servo::Matrix6d& L_desired, const servo::RedundantInteraction& L_redundant_desired);

  // One servo image: its measurement, its driving error s - s* (masked), the image's time and the
  // odometry pose (what the robot reports; the compensation's probe twist comes from it, and only
  // the compensation reads it).
  void observe(const servo::SectionMeasurement& measurement, const servo::FeatureVector& error, double time,
               const Eigen::Isometry3d& odometry);
  // The law's command at the last observed image; zero before the first.
  servo::ControlCommand command() const;

  const servo::Matrix6d& L_hat() const { return L_filtered_; }
  const servo::Matrix6d& L_desired() const { return L_desired_; }
  // The error the command acts on: the driving error plus the feed-forward.
  const servo::FeatureVector& driven_error() const { return driven_; }
  // The redundant rows' weights: the six's by normalized_feature_error, the invariants' as
  // relative errors (see redundant_rows).
  const servo::RedundantRows& redundant_weights() const { return redundant_base_; }
  // servo.compensation: the period the feed-forward uses now (0: none yet) and where it came
  // from: "given" (servo.compensation.period_s), "sensor" or "estimated"; "" without compensation.
  double compensation_period() const { return feedforward_.period(); }
  const char* compensation_period_source() const;

 private:
  servo::RedundantRows redundant_rows() const;

  const SceneConfig& config_;
  servo::FeatureVector s_desired_ = servo::FeatureVector::Zero();
  servo::RedundantVector s_redundant_desired_ = servo::RedundantVector::Zero();
  servo::Matrix6d L_desired_ = servo::Matrix6d::Zero();
  servo::RedundantInteraction L_redundant_desired_ = servo::RedundantInteraction::Zero();
  servo::RedundantRows redundant_base_;
  // The last image.
  int images_ = 0;
  servo::RedundantFeatures redundant_;           // the image's invariants and their rows of L
  servo::RedundantInteraction L_redundant_ = servo::RedundantInteraction::Zero();
  servo::Matrix6d L_filtered_ = servo::Matrix6d::Zero();
  servo::FeatureVector driven_ = servo::FeatureVector::Zero();
  // servo.compensation: the probe's own plane's feed-forward.
  FeatureFeedforward feedforward_;
  // period_source estimated: the disturbance's period, re-estimated every second.
  std::optional<servo::PeriodEstimator> period_estimator_;
  int images_since_estimate_ = 0;
};

// Latency: a twist commanded at image k reaches the arm `frames` images later (zeros first).
class CommandDelay {
 public:
  explicit CommandDelay(int frames) : pending_(frames, servo::Vector6d::Zero()) {}
  // Queues v and returns the twist due now.
  servo::Vector6d push(const servo::Vector6d& v);

 private:
  std::deque<servo::Vector6d> pending_;
};

}  // namespace usvs::bench
