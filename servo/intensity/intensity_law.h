// The intensity-based law (Nadeau & Krupa, IEEE T-RO 29(4), 2013): the grey levels of the image's
// pixels as features (intensity_features.h), v = -lambda L_hat^+ (I - I*) in the least squares over
// every pixel (control_law.h, stacked_velocity_command), L_hat the target's L(I*) (computed once
// from the target's image and its parallel frames), the current image's L(I), or their mean,
// as for the moments (InteractionChoice).
//
// Its convergence is read from the image alone: the Gauss-Newton step L_hat^+ (I - I*), the pose
// offset the law believes is left, averaged over the last images (the episode's settle window)
// and compared with a length (rotations through the law's rotation_length). I - I* itself never
// vanishes: the electronic noise differs from frame to frame.
#pragma once

#include <Eigen/Core>

#include "servo/control_law.h"

namespace usvs::servo {

class IntensityLaw {
 public:
  // `parameters`: the gain, rotation_length, singular threshold and speed limits (the feature
  // mask is not read: every pixel is a feature).
  IntensityLaw(const ControlLawParameters& parameters, InteractionChoice choice)
      : parameters_(parameters), choice_(choice) {}

  // The target's intensities I* and L(I*).
  void set_target(Eigen::VectorXd I_desired, Eigen::MatrixXd L_desired);
  // One image's intensities; L_current (the image's own L) is read by the current and mean choices.
  void observe(const Eigen::VectorXd& I, const Eigen::MatrixXd* L_current = nullptr);

  // A singular L_hat's step: a metre and a radian in every direction, never within a tolerance,
  // and finite, so that it leaves an averaging window again.
  static constexpr double kUnsettledStep = 1.0;

  // The command at the last observed image (zero before the first).
  const ControlCommand& command() const { return command_; }
  // L_hat^+ (I - I*) [m, rad]: the offset from the target the law sees. The command is -lambda
  // times it, then scaled down to the speed limits; the step is not. kUnsettledStep when L_hat is
  // singular.
  const Vector6d& step() const { return step_; }
  // Root mean square of I - I* over the pixels [grey levels].
  double error_rms() const { return error_rms_; }
  const Eigen::MatrixXd& interaction_desired() const { return L_desired_; }
  // Singular values of L(I*) with the rotation columns divided by rotation_length, descending
  // (as scaled_singular_values gives the moments').
  const Vector6d& desired_singular_values() const { return desired_singular_values_; }
  bool needs_current_interaction() const { return choice_ != InteractionChoice::desired; }
  int features() const { return static_cast<int>(I_desired_.size()); }

 private:
  ControlLawParameters parameters_;
  InteractionChoice choice_;
  Eigen::VectorXd I_desired_;
  Eigen::MatrixXd L_desired_;
  Vector6d desired_singular_values_ = Vector6d::Zero();
  ControlCommand command_;
  Vector6d step_ = Vector6d::Zero();
  double error_rms_ = 0;
};

}  // namespace usvs::servo
