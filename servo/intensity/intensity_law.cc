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
  // The least squares without the speed limits: its solution is the step the convergence test
  // reads, which a limited command would understate. The limits then apply to the command.
  ControlLawParameters unlimited = parameters_;
  unlimited.max_translation_speed = unlimited.max_rotation_speed = std::numeric_limits<double>::infinity();
  switch (choice_) {
    case InteractionChoice::desired: command_ = stacked_velocity_command(L_desired_, error, weights, unlimited); break;
    case InteractionChoice::current: command_ = stacked_velocity_command(*L_current, error, weights, unlimited); break;
    case InteractionChoice::mean:
      command_ = stacked_velocity_command(0.5 * (L_desired_ + *L_current), error, weights, unlimited);
      break;
  }
  step_ = command_.singular ? Vector6d::Constant(kUnsettledStep) : Vector6d(-command_.velocity / parameters_.gain);
  const Vector6d v = command_.velocity;
  command_.velocity = limit_twist(v, parameters_.max_translation_speed, parameters_.max_rotation_speed);
  command_.limited = command_.velocity != v;
}

}  // namespace usvs::servo
