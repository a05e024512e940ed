// The control law of eq. 55-56: v_c = -lambda L_hat^+ (s - s*), with L^+ = L^T (L L^T)^-1 for
// fewer than six features (the inverse for six). v_c is the probe's body twist (probe frame).
// Locally asymptotically stable when L_s L_hat^+ > 0.
#pragma once

#include <limits>
#include <string>

#include "servo/features.h"
#include "servo/interaction.h"
#include "servo/se3.h"

namespace usvs::servo {

// Which estimate of the interaction matrix drives the law.
enum class InteractionChoice {
  current,  // L_hat = L(s(t)): the model-based mode of scenarios A and B
  desired,  // L_hat = L(s*), computed once at the target
  mean,     // L_hat = (L(s(t)) + L(s*)) / 2
};
bool parse_interaction_choice(const std::string& text, InteractionChoice& choice);
const char* interaction_choice_name(InteractionChoice choice);

// Combines the current and desired estimates per `choice`.
Matrix6d choose_interaction(InteractionChoice choice, const Matrix6d& L_current,
                            const Matrix6d& L_desired);
// The same for the redundant invariants' rows (features.h).
RedundantInteraction choose_interaction(InteractionChoice choice, const RedundantInteraction& L_current,
                                        const RedundantInteraction& L_desired);

struct ControlCommand {
  Vector6d velocity = Vector6d::Zero();  // v_c, probe frame [m/s, rad/s]
  bool limited = false;                  // scaled down by the speed limits
  // Extreme singular values of the selected rows of L_hat with rotation columns divided by
  // `rotation_length` (see scale_rotation_columns), and their ratio.
  double min_singular_value = 0;
  double max_singular_value = 0;
  double condition_number = 0;
  bool singular = false;  // min_singular_value below the threshold: velocity left at zero
};

struct ControlLawParameters {
  double gain = 0.7;                   // lambda [1/iteration-period units: 1/s]
  FeatureMask features = FeatureMask(kAllFeatures);
  double rotation_length = 0.02;       // m, for the singular values
  double singular_threshold = 1e-7;    // smallest admissible scaled singular value
  // A probe holder's speed limits (infinite: none, the paper's law). A command beyond either is
  // scaled down as a whole, so its direction, and so the decrease of the error it aims at, is kept.
  double max_translation_speed = std::numeric_limits<double>::infinity();  // m/s
  double max_rotation_speed = std::numeric_limits<double>::infinity();     // rad/s
};

// The twist v scaled by min(1, v_max / |v|, w_max / |w|): the largest multiple of v, up to v
// itself, within both speed limits.
Vector6d limit_twist(const Vector6d& v, double max_translation_speed, double max_rotation_speed);

// v_c = -lambda L_hat^+ e on the rows of `features`; `error` = feature_error(s, s*).
ControlCommand velocity_command(const Matrix6d& L_hat, const FeatureVector& error,
                                const ControlLawParameters& parameters);

// Redundant rows under the six features (servo.redundant_features): their L, their error and
// which drive, and the weights that make every row's unit comparable in the least squares (W; the
// episode's: the six's as normalized_error, lengths over sqrt(a*), phi over max(|phi*|, 1), and the
// redundant invariants' as relative errors, 1 / max(|s_r*|, 1e-3); the square law does not depend
// on them).
struct RedundantRows {
  RedundantInteraction L = RedundantInteraction::Zero();
  RedundantVector error = RedundantVector::Zero();
  RedundantMask mask;
  FeatureVector feature_weights = FeatureVector::Ones();
  RedundantVector weights = RedundantVector::Ones();
};

// v_c = -lambda A^+ W e for the stacked rows A = W [L_s; L_r] (6 + k by 6): the least-squares
// inverse of the redundant law (Chaumette & Hutchinson 2006, "Visual servo control I", eq. 4 with
// more features than degrees of freedom), (A^T A)^-1 A^T with the rotation columns scaled. The
// singular test and the reported singular values are those of the stacked rows unweighted,
// [L_s; L_r] with the rotation columns scaled as in velocity_command, so the threshold compares
// the same units with and without redundant rows. Needs all six features (scene.cc refuses
// fewer). Without rows (mask empty) it is velocity_command.
ControlCommand redundant_velocity_command(const Matrix6d& L_hat, const FeatureVector& error, const RedundantRows& rows,
                                          const ControlLawParameters& parameters);

// v_c = -lambda A^+ W e for any stack of rows L (n by 6, n >= 6) with errors e and weights W:
// the least-squares law of redundant_velocity_command for rows of any origin (the image planes
// of a multi-plane probe, each plane's rows in the probe's twist). The singular test is on L
// unweighted with the rotation columns scaled, as there.
ControlCommand stacked_velocity_command(const Eigen::MatrixXd& L, const Eigen::VectorXd& error,
                                        const Eigen::VectorXd& weights, const ControlLawParameters& parameters);

// Singular values (descending) of the rows of `mask` of L with rotation columns scaled.
// The paper's minimum-norm solution of L v = e over the selected rows, v = L^T (L L^T)^-1 e
// (L^-1 e for six features); unselected rows of L and e are ignored. The selected rows must
// have full rank (velocity_command checks it through the singular values first).
Vector6d minimum_norm_solution(const Matrix6d& L, const FeatureMask& mask, const FeatureVector& e);

Eigen::VectorXd scaled_singular_values(const Matrix6d& L, const FeatureMask& mask,
                                       double rotation_length);

}  // namespace usvs::servo
