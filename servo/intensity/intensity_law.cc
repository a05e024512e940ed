#include "servo/intensity/intensity_law.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace usvs::servo {

void IntensityLaw::set_target(Eigen::VectorXd I_desired, Eigen::MatrixXd L_desired) {
  if (L_desired.rows() != I_desired.size() || L_desired.cols() != 6)
    throw std::invalid_argument("IntensityLaw::set_target: " + std::to_string(I_desired.size()) + " intensities, L of " +
                                std::to_string(L_desired.rows()) + " x " + std::to_string(L_desired.cols()));
  I_desired_ = std::move(I_desired);
  L_desired_ = std::move(L_desired);
  Eigen::MatrixXd scaled = L_desired_;
  scaled.rightCols<3>() /= parameters_.rotation_length;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(Matrix6d(scaled.transpose() * scaled), Eigen::EigenvaluesOnly);
  desired_singular_values_ = eigen.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
  command_ = {};
  step_.setZero();
  error_rms_ = 0;
}

void IntensityLaw::observe(const Eigen::VectorXd& I, const Eigen::MatrixXd* L_current) {
  if (I.size() != I_desired_.size())
    throw std::invalid_argument("IntensityLaw::observe: " + std::to_string(I.size()) + " intensities, the target has " +
                                std::to_string(I_desired_.size()));
  if (needs_current_interaction() && (!L_current || L_current->rows() != I.size()))
    throw std::invalid_argument("IntensityLaw::observe: the current and mean choices need the image's own L");
  const Eigen::VectorXd error = I - I_desired_;
  error_rms_ = error.size() > 0 ? std::sqrt(error.squaredNorm() / static_cast<double>(error.size())) : 0;
  const Eigen::VectorXd weights = Eigen::VectorXd::Ones(error.size());
  switch (choice_) {
    case InteractionChoice::desired: command_ = stacked_velocity_command(L_desired_, error, weights, parameters_); break;
    case InteractionChoice::current: command_ = stacked_velocity_command(*L_current, error, weights, parameters_); break;
    case InteractionChoice::mean:
      command_ = stacked_velocity_command(0.5 * (L_desired_ + *L_current), error, weights, parameters_);
      break;
  }
  // The command is -lambda step, unless the speed limits scaled it (then the step is large, far
  // from any convergence tolerance, and its scaled value is as good a measure).
  step_ = command_.singular ? Vector6d::Constant(std::numeric_limits<double>::quiet_NaN()) : Vector6d(-command_.velocity / parameters_.gain);
}

}  // namespace usvs::servo
