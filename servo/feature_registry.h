// Moment features by name. A feature is one function of the section's moments written once on
// dual numbers (value and derivative with respect to the ten raw moments, forward-mode AutoDiff),
// so its row of the interaction matrix is L_f = (df/dm) L_m (eq. 25-26 and the chain rule) for
// any feature, with no derivative written by hand. A registry holds the definitions and named
// lists of them:
//   paper      xg, yg, alpha, sqrt_a, phi1, phi2          the six of eq. 39 and 50-51
//   bounded    xg, yg, alpha, sqrt_a, phi1_bounded, phi2_bounded   invariants without a pole
//   eccentricity_vector          xg, yg, ecc_cos, sqrt_a, ecc_sin, phi2           the second moments
//   eccentricity_vector_bounded  xg, yg, ecc_cos, sqrt_a, ecc_sin, phi2_bounded   in Cartesian form
//   redundant  phi3, phi4, phi5                          Hu's remaining third-order invariants
// (features.h says what each is). Adding a feature is one function and one add() line:
//   FeatureRegistry r = builtin_features();
//   r.add({"elongation", "l1 / l2 of the second moments", &elongation, nullptr, FeatureScale::invariant});
// A registry is a value: the built-in one is read-only and shared; a copy takes additions.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "servo/moments.h"

namespace usvs::servo {

// A value with its derivative with respect to the raw moments m00 .. m03 (kMomentNames order).
using MomentDual = Eigen::AutoDiffScalar<Eigen::Matrix<double, kMomentCount, 1>>;

// The raw moments and the centre and central moments of one section as dual numbers: what every
// feature function reads (shared/method.md's mu_ij).
struct DualMoments {
  std::array<MomentDual, kMomentCount> m;
  MomentDual xg, yg, mu20, mu11, mu02, mu30, mu21, mu12, mu03;
};
// Needs m00 > 0.
DualMoments dual_moments(const Moments& moments);

// How a feature's error is made comparable with the others' (normalized_feature_error, the
// convergence test and the least-squares weights):
enum class FeatureScale {
  length,     // over the target's sqrt(a*) (xg, yg, sqrt_a)
  angle,      // radians as they are (alpha)
  invariant,  // over max(|f*|, 1) (phi1, phi2)
  relative,   // over max(|f*|, 1e-3), a relative error (the redundant invariants)
};

struct FeatureDefinition {
  std::string name;
  std::string doc;  // one line: what it is, with its equation
  MomentDual (*value)(const DualMoments&) = nullptr;
  // Why it is undefined at these moments (nullptr: defined); an empty section (m00 <= 0) is
  // undefined for every feature before this is asked.
  const char* (*undefined)(const DualMoments&) = nullptr;
  FeatureScale scale = FeatureScale::invariant;
};

class FeatureRegistry {
 public:
  // Throws std::invalid_argument for a name already taken or a definition without a value.
  void add(FeatureDefinition definition);
  // A named list of registered features; throws std::invalid_argument for an unknown feature.
  void add_list(const std::string& name, const std::vector<std::string>& features);
  const FeatureDefinition* find(const std::string& name) const;  // nullptr when unknown
  std::vector<std::string> names() const;                         // in the order added
  // A list's definitions, by the list's name or as comma-separated feature names; throws
  // std::invalid_argument naming the first unknown one.
  std::vector<const FeatureDefinition*> list(const std::string& name_or_features) const;

 private:
  std::vector<FeatureDefinition> definitions_;
  std::map<std::string, std::vector<std::string>> lists_;
};

// The built-in features and lists above (read-only, built once).
const FeatureRegistry& builtin_features();

// A list's values at one section: s, ds/dm (one row per feature) and each feature's reason for
// being undefined (nullptr when defined; its value and row are then zero).
struct FeatureValues {
  Eigen::VectorXd s;
  Eigen::Matrix<double, Eigen::Dynamic, kMomentCount> ds_dm;
  std::vector<const char*> undefined;
  bool defined() const;
};
FeatureValues evaluate_features(const std::vector<const FeatureDefinition*>& list, const Moments& moments);

}  // namespace usvs::servo
