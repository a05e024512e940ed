// The six moment features of eq. 39 and 50-51 and their Jacobian with respect to the raw moments:
//   s = (xg, yg, alpha, sqrt(a), phi1, phi2)
//   xg = m10/m00, yg = m01/m00, a = m00
//   alpha = 1/2 atan2(2 mu11, mu20 - mu02)              main orientation, in (-pi/2, pi/2]
//   phi1 = I1/I2, I1 = mu11^2 - mu20 mu02, I2 = 4 mu11^2 + (mu20 - mu02)^2
//   phi2 = I3/I4, I3 = (mu30 - 3 mu12)^2 + (3 mu21 - mu03)^2, I4 = (mu30 + mu12)^2 + (mu21 + mu03)^2
// Each feature is defined once, by name, on dual numbers in servo/feature_registry.h; ds/dm is
// its forward-mode derivative, so the chain rule L_s = (ds/dm) L_m of the paper is never written
// by hand. compute_features evaluates the registry's "paper" (or "bounded", or either with the
// eccentricity vector: FeatureSet) list into the fixed six-vector the servo loop carries;
// compute_redundant_features its "redundant" list.
//
// Both of the paper's shape invariants have a pole: phi1 where the second moments are circular
// (I2 = 0), phi2 where the third moments are centrally symmetric (I4 = 0). On organs nobody chose
// the sections near a pole are common (phi1 of -48 and phi2 of 330 at drawn targets), and the
// exact L there throws the probe. ShapeInvariants::bounded replaces them by invariants with the
// same invariance to in-plane motion and scale and no pole (denominators > 0 for any section):
//   phi1 = I2 / (mu20 + mu02)^2                 in [0, 1]: ((l1 - l2) / (l1 + l2))^2, an eccentricity
//   phi2 = I3 / (mu20 + mu02)^(5/2)             a third-order invariant normalised by the size
// where l1, l2 are the eigenvalues of the second-moment matrix. The paper's pair stays the
// default of every scene.
//
// The eccentricity vector (servo.orientation "eccentricity_vector", beyond the paper): alpha and
// phi1 describe the second moments in polar form, an orientation and an elongation. Near a
// circular section alpha has a pole (undefined at I2 = 0, its row of L unbounded near it), and a
// small change of shape turns it by tens of degrees. The same shape in Cartesian form,
//   ecc_cos = (mu20 - mu02) / (mu20 + mu02) = e cos 2 alpha
//   ecc_sin = 2 mu11 / (mu20 + mu02)       = e sin 2 alpha,   e = (l1 - l2) / (l1 + l2),
// has no pole (ecc_cos^2 + ecc_sin^2 = e^2 is the bounded phi1); an orientation error weighs as
// much as the section is elongated. In that set they take the slots of alpha and phi1.
//
// Redundant invariants (servo.redundant_features, beyond the paper): three more third-order
// invariants to in-plane motion and scale, the remaining independent ones of Hu's set (Hu 1962,
// "Visual pattern recognition by moment invariants", phi4-phi6; with c = mu20 + mu02,
// u = mu30 + mu12, w = mu21 + mu03, p = mu30 - 3 mu12, q = 3 mu21 - mu03):
//   phi3 = (u^2 + w^2) / c^(5/2)                                     Hu's phi4 (I4)
//   phi4 = ((mu20 - mu02)(u^2 - w^2) + 4 mu11 u w) / c^(7/2)           Hu's phi6
//   phi5 = (p u (u^2 - 3 w^2) + q w (3 u^2 - w^2)) / c^5               Hu's phi5
// Stacked under the six features they make L a 6 + k by 6 matrix, and the law its least-squares
// inverse (control_law.h): another pose with the same six features rarely has the same nine.
#pragma once

#include <Eigen/Core>
#include <array>
#include <bitset>
#include <string>

#include "servo/moments.h"

namespace usvs::servo {

constexpr int kFeatureCount = 6;
enum FeatureIndex : int { kXg = 0, kYg = 1, kAlpha = 2, kSqrtA = 3, kPhi1 = 4, kPhi2 = 5 };
constexpr std::array<const char*, kFeatureCount> kFeatureNames = {"xg",     "yg",   "alpha",
                                                                  "sqrt_a", "phi1", "phi2"};
// The names of the eccentricity vector's set (servo.orientation "eccentricity_vector"): ecc_cos in
// alpha's slot, ecc_sin in phi1's.
constexpr std::array<const char*, kFeatureCount> kEccentricityVectorNames = {"xg",     "yg",      "ecc_cos",
                                                                             "sqrt_a", "ecc_sin", "phi2"};
using FeatureVector = Eigen::Matrix<double, kFeatureCount, 1>;
using FeatureMomentJacobian = Eigen::Matrix<double, kFeatureCount, kMomentCount>;

// Which features drive the servo, in feature order. Paper: sphere {xg, yg, sqrt_a}; ellipsoid
// and elliptic cylinder {xg, yg, alpha, sqrt_a, phi1}; an asymmetric object all six.
using FeatureMask = std::bitset<kFeatureCount>;
constexpr unsigned long kAllFeatures = 0b111111;
// The driving features of `v`, the others zeroed.
inline FeatureVector masked(const FeatureVector& v, const FeatureMask& mask) {
  FeatureVector out = v;
  for (int k = 0; k < kFeatureCount; ++k)
    if (!mask[k]) out[k] = 0;
  return out;
}

struct FeatureSet;  // below: which functions of the moments the slots hold

struct Features {
  FeatureVector s = FeatureVector::Zero();
  // A feature is undefined for a degenerate section; its value and Jacobian row are then zero
  // and `undefined_reason` says why (nullptr when defined).
  std::array<const char*, kFeatureCount> undefined_reason{};
  FeatureMomentJacobian ds_dm = FeatureMomentJacobian::Zero();

  bool defined(int k) const { return undefined_reason[k] == nullptr; }
  // True when every feature of `mask` is defined.
  bool defined(const FeatureMask& mask) const;
  // The first undefined feature of `mask` and its reason, as "phi2: ...", or "" if all defined;
  // named as `set` names its slots.
  std::string undefined_explanation(const FeatureMask& mask, const FeatureSet& set) const;
};

// The redundant invariants and their Jacobian with respect to the raw moments (same dual numbers).
constexpr int kRedundantCount = 3;
constexpr std::array<const char*, kRedundantCount> kRedundantNames = {"phi3", "phi4", "phi5"};
using RedundantVector = Eigen::Matrix<double, kRedundantCount, 1>;
using RedundantMask = std::bitset<kRedundantCount>;
struct RedundantFeatures {
  RedundantVector s = RedundantVector::Zero();
  Eigen::Matrix<double, kRedundantCount, kMomentCount> ds_dm = Eigen::Matrix<double, kRedundantCount, kMomentCount>::Zero();
  bool defined = false;  // false for an empty section (c = mu20 + mu02 > 0 otherwise)
};
RedundantFeatures compute_redundant_features(const Moments& moments);
// Parses "phi3,phi4,phi5" (any subset) or "" (none); false on an unknown name (set in bad_name).
bool parse_redundant_mask(const std::string& text, RedundantMask& mask, std::string& bad_name);
std::string format_redundant_mask(const RedundantMask& mask);

enum class ShapeInvariants { paper, bounded };
bool parse_shape_invariants(const std::string& text, ShapeInvariants& out);
const char* shape_invariants_name(ShapeInvariants invariants);

// How the second moments take slots 2 and 4: alpha and phi1 (the paper's), or the eccentricity
// vector ecc_cos, ecc_sin (above).
enum class Orientation { angle, eccentricity_vector };
bool parse_orientation(const std::string& text, Orientation& out);
const char* orientation_name(Orientation orientation);

// Which functions of the moments the six slots hold: the shape invariants of phi1 and phi2 and
// the form of the second moments. Built from ShapeInvariants alone it is the paper's angle form.
struct FeatureSet {
  ShapeInvariants invariants = ShapeInvariants::paper;
  Orientation orientation = Orientation::angle;
  FeatureSet() = default;
  FeatureSet(ShapeInvariants shape_invariants, Orientation form = Orientation::angle)  // NOLINT: implicit
      : invariants(shape_invariants), orientation(form) {}
  // Slot 2 is an axis orientation defined modulo pi (alpha).
  bool wraps_orientation() const { return orientation == Orientation::angle; }
};
// The slots' names: kFeatureNames, or kEccentricityVectorNames.
const std::array<const char*, kFeatureCount>& feature_names(const FeatureSet& set);
// Parses a list of `set`'s names, e.g. "xg,yg,alpha,sqrt_a,phi1,phi2" (any subset, any order), or
// "all"; returns false on an unknown name and sets `bad_name`. format_feature_mask writes the list.
bool parse_feature_mask(const std::string& text, const FeatureSet& set, FeatureMask& mask, std::string& bad_name);
std::string format_feature_mask(const FeatureMask& mask, const FeatureSet& set);

// Features and ds/dm from the raw moments. Degenerate cases (never divided through):
//   empty section (m00 <= 0): all undefined;  I2 ~ 0 (circular second moments): alpha, and
//   phi1 of the paper; I4 ~ 0 (centrally symmetric third moments): phi2 of the paper. The
//   eccentricity vector is defined for every non-empty section.
Features compute_features(const Moments& moments, const FeatureSet& set = {});

// s - s*, with the alpha component taken modulo pi into (-pi/2, pi/2] (the angle form; the
// eccentricity vector's components are plain differences).
FeatureVector feature_error(const FeatureVector& s, const FeatureVector& s_desired, const FeatureSet& set = {});

// Feature errors made comparable (the convergence test's measure and the least-squares law's
// weights): lengths (xg, yg, sqrt a) over the target's sqrt(a*) (1 when it has none), alpha in
// radians, phi1 and phi2 over max(|phi*|, 1). The eccentricity vector's components, within
// [-1, 1], are taken as they are, which both slots' rules give them.
FeatureVector normalized_feature_error(const FeatureVector& error, const FeatureVector& s_desired);

// The mean of feature vectors (e.g. s* learnt from several noisy images): the arithmetic mean of
// every feature but alpha, and for alpha, an axis orientation defined modulo pi, the circular mean
// of the doubled angle, (1/2) atan2(sum sin 2 alpha, sum cos 2 alpha), in (-pi/2, pi/2]. The
// arithmetic mean of alpha is wrong near +-pi/2: samples at 89 and -89 degrees average to 0, not
// 90. Taken relative to the first sample, so that one sample is its own mean bit for bit. In the
// eccentricity vector's set every slot is averaged arithmetically.
class FeatureMean {
 public:
  explicit FeatureMean(const FeatureSet& set = {}) : wraps_orientation_(set.wraps_orientation()) {}
  void add(const FeatureVector& s);
  int count() const { return count_; }
  FeatureVector mean() const;  // zero when nothing was added

 private:
  int count_ = 0;
  FeatureVector sum_ = FeatureVector::Zero();
  double alpha_reference_ = 0, sin_sum_ = 0, cos_sum_ = 0;
  bool wraps_orientation_ = true;
};

}  // namespace usvs::servo
