#include "servo/control_law.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <limits>
#include <cmath>

#include "servo/interaction.h"

namespace usvs::servo {
namespace {

// The rows of the selected features, the others zeroed: a fixed 6 x 6 whose zero rows add zero
// singular values and leave the minimum-norm solution unchanged, so one fixed-size
// factorization serves every feature subset (dynamic-size ones cost ~16 s of compile time each).
Matrix6d zero_unselected_rows(const Matrix6d& L, const FeatureMask& mask) {
  Matrix6d out = L;
  for (int k = 0; k < kFeatureCount; ++k)
    if (!mask[k]) out.row(k).setZero();
  return out;
}

template <class Rows>
Rows chosen(InteractionChoice choice, const Rows& L_current, const Rows& L_desired) {
  switch (choice) {
    case InteractionChoice::current: return L_current;
    case InteractionChoice::desired: return L_desired;
    case InteractionChoice::mean: return Rows(0.5 * (L_current + L_desired));
  }
  return L_current;
}

// The singular values (max, min) into `out`; false, with out.singular, when the smallest is under
// the threshold (the command stays zero).
bool accept_singular_values(double max_sv, double min_sv, double threshold, ControlCommand& out) {
  out.max_singular_value = max_sv;
  out.min_singular_value = min_sv;
  out.condition_number = min_sv > 0 ? max_sv / min_sv : std::numeric_limits<double>::infinity();
  out.singular = !(min_sv >= threshold);
  return !out.singular;
}

// v = -lambda u within the speed limits.
void command_velocity(const Vector6d& u, const ControlLawParameters& p, ControlCommand& out) {
  const Vector6d v = -p.gain * u;
  out.velocity = limit_twist(v, p.max_translation_speed, p.max_rotation_speed);
  out.limited = out.velocity != v;
}

}  // namespace

bool parse_interaction_choice(const std::string& text, InteractionChoice& choice) {
  if (text == "current") return choice = InteractionChoice::current, true;
  if (text == "desired") return choice = InteractionChoice::desired, true;
  if (text == "mean") return choice = InteractionChoice::mean, true;
  return false;
}

const char* interaction_choice_name(InteractionChoice choice) {
  switch (choice) {
    case InteractionChoice::current: return "current";
    case InteractionChoice::desired: return "desired";
    case InteractionChoice::mean: return "mean";
  }
  return "?";
}

Matrix6d choose_interaction(InteractionChoice choice, const Matrix6d& L_current,
                            const Matrix6d& L_desired) {
  return chosen(choice, L_current, L_desired);
}

RedundantInteraction choose_interaction(InteractionChoice choice, const RedundantInteraction& L_current,
                                        const RedundantInteraction& L_desired) {
  return chosen(choice, L_current, L_desired);
}

Vector6d minimum_norm_solution(const Matrix6d& L, const FeatureMask& mask, const FeatureVector& error) {
  // L L^T is invertible on the selected rows (full rank); a unit diagonal on the unselected
  // rows, whose error is zeroed, makes the 6 x 6 system block-diagonal and solvable in one
  // fixed-size factorization, with y = 0 on those rows.
  const Matrix6d A = zero_unselected_rows(L, mask);
  FeatureVector e = error;
  Matrix6d AAt = A * A.transpose();
  for (int k = 0; k < kFeatureCount; ++k) {
    if (mask[k]) continue;
    e[k] = 0;
    AAt(k, k) = 1;
  }
  return A.transpose() * AAt.ldlt().solve(e);
}

Eigen::VectorXd scaled_singular_values(const Matrix6d& L, const FeatureMask& mask,
                                       double rotation_length) {
  // The singular values of A are the square roots of the eigenvalues of A A^T (a symmetric
  // eigenproblem, about 3x cheaper than a Jacobi SVD at 6 x 6). Squaring costs relative accuracy
  // only below eps * sigma_max^2 / sigma_min, far under any threshold a servo would use.
  const Matrix6d A = zero_unselected_rows(scale_rotation_columns(L, rotation_length), mask);
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(A * A.transpose(), Eigen::EigenvaluesOnly);
  const Eigen::Matrix<double, 6, 1> ascending = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return ascending.reverse().head(static_cast<int>(mask.count()));
}

ControlCommand velocity_command(const Matrix6d& L_hat, const FeatureVector& error,
                                const ControlLawParameters& p) {
  ControlCommand out;
  if (!L_hat.allFinite() || !error.allFinite()) {
    out.singular = true;
    return out;
  }
  const Eigen::VectorXd sv = scaled_singular_values(L_hat, p.features, p.rotation_length);
  if (!accept_singular_values(sv[0], sv[sv.size() - 1], p.singular_threshold, out)) return out;
  // v = -lambda L^+ e: the minimum-norm solution in the plain metric of (m/s, rad/s).
  command_velocity(minimum_norm_solution(L_hat, p.features, error), p, out);
  return out;
}

ControlCommand redundant_velocity_command(const Matrix6d& L_hat, const FeatureVector& error, const RedundantRows& rows,
                                          const ControlLawParameters& p) {
  if (rows.mask.none()) return velocity_command(L_hat, error, p);
  // The stacked rows [L_s; L_r] and errors, unselected rows zero (they add nothing to A^T A nor
  // A^T b), and their weights W.
  constexpr int kRows = kFeatureCount + kRedundantCount;
  Eigen::MatrixXd rows_L = Eigen::MatrixXd::Zero(kRows, 6);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(kRows), w = e;
  for (int k = 0; k < kFeatureCount; ++k)
    if (p.features[k]) rows_L.row(k) = L_hat.row(k), e[k] = error[k], w[k] = rows.feature_weights[k];
  for (int k = 0; k < kRedundantCount; ++k)
    if (rows.mask[k])
      rows_L.row(kFeatureCount + k) = rows.L.row(k), e[kFeatureCount + k] = rows.error[k],
                           w[kFeatureCount + k] = rows.weights[k];
  return stacked_velocity_command(rows_L, e, w, p);
}

ControlCommand stacked_velocity_command(const Eigen::MatrixXd& L, const Eigen::VectorXd& error,
                                        const Eigen::VectorXd& weights, const ControlLawParameters& p) {
  ControlCommand out;
  Eigen::MatrixXd A = weights.asDiagonal() * L;
  const Eigen::VectorXd b = weights.cwiseProduct(error);
  if (!A.allFinite() || !b.allFinite()) {
    out.singular = true;
    return out;
  }
  // The singular test on the rows inverted, unweighted (the threshold then means what it means for
  // the six alone), with the rotation columns scaled.
  Eigen::MatrixXd scaled = L;
  scaled.rightCols<3>() *= 1.0 / p.rotation_length;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(Matrix6d(scaled.transpose() * scaled), Eigen::EigenvaluesOnly);
  const Eigen::Matrix<double, 6, 1> sv = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  if (!accept_singular_values(sv[5], sv[0], p.singular_threshold, out)) return out;
  A.rightCols<3>() *= 1.0 / p.rotation_length;
  Vector6d u = Matrix6d(A.transpose() * A).ldlt().solve(A.transpose() * b);
  u.tail<3>() *= 1.0 / p.rotation_length;  // back from the scaled rotation columns
  command_velocity(u, p, out);
  return out;
}

Vector6d limit_twist(const Vector6d& v, double max_translation_speed, double max_rotation_speed) {
  const double translation = v.head<3>().norm(), rotation = v.tail<3>().norm();
  double scale = 1;
  if (translation > max_translation_speed) scale = std::min(scale, max_translation_speed / translation);
  if (rotation > max_rotation_speed) scale = std::min(scale, max_rotation_speed / rotation);
  return scale < 1 ? Vector6d(scale * v) : v;
}

}  // namespace usvs::servo
