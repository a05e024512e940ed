#include "servo/features.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <unsupported/Eigen/AutoDiff>

namespace usvs::servo {
namespace {

// a - b for axis orientations (defined modulo pi), in (-pi/2, pi/2].
double orientation_difference(double a, double b) {
  double d = std::remainder(a - b, std::numbers::pi);
  if (d <= -std::numbers::pi / 2) d += std::numbers::pi;
  return d;
}

// Relative thresholds under which I2 and I4 count as zero; both invariants are ratios of
// quantities of the same dimension, so the thresholds are scale-free.
constexpr double kInvariantEpsilon = 1e-12;

// The central moments mu20 .. mu03 of raw moments m (kMomentNames order) and the centre.
template <class T>
struct CentralMoments {
  T xg, yg, mu20, mu11, mu02, mu30, mu21, mu12, mu03;
};
template <class T>
CentralMoments<T> central_moments(const std::array<T, kMomentCount>& m) {
  CentralMoments<T> c;
  c.xg = m[1] / m[0];
  c.yg = m[2] / m[0];
  c.mu20 = m[3] - c.xg * m[1];
  c.mu11 = m[4] - c.xg * m[2];
  c.mu02 = m[5] - c.yg * m[2];
  c.mu30 = m[6] - 3.0 * c.xg * m[3] + 2.0 * c.xg * c.xg * m[1];
  c.mu21 = m[7] - 2.0 * c.xg * m[4] - c.yg * m[3] + 2.0 * c.xg * c.xg * m[2];
  c.mu12 = m[8] - 2.0 * c.yg * m[4] - c.xg * m[5] + 2.0 * c.yg * c.yg * m[1];
  c.mu03 = m[9] - 3.0 * c.yg * m[5] + 2.0 * c.yg * c.yg * m[2];
  return c;
}

template <class T>
struct FeatureTerms {
  T xg, yg, alpha, sqrt_a, phi1, phi2;
  T I2, I4;                // denominators of phi1 and phi2
  T I2_scale, I4_scale;    // same-dimension magnitudes that make their zero test relative
};

// s(m): the one definition of the features (eq. 39, 50-51), for double and for AutoDiff scalars.
template <class T>
FeatureTerms<T> feature_terms(const std::array<T, kMomentCount>& m, ShapeInvariants invariants) {
  using std::atan2;
  using std::sqrt;
  const T& m00 = m[0];
  FeatureTerms<T> f;
  const CentralMoments<T> c = central_moments(m);
  f.xg = c.xg;
  f.yg = c.yg;
  const T &mu20 = c.mu20, &mu11 = c.mu11, &mu02 = c.mu02;
  const T &mu30 = c.mu30, &mu21 = c.mu21, &mu12 = c.mu12, &mu03 = c.mu03;
  f.alpha = 0.5 * atan2(2.0 * mu11, mu20 - mu02);
  f.sqrt_a = sqrt(m00);
  const T I1 = mu11 * mu11 - mu20 * mu02;
  f.I2 = 4.0 * mu11 * mu11 + (mu20 - mu02) * (mu20 - mu02);
  const T I3 = (mu30 - 3.0 * mu12) * (mu30 - 3.0 * mu12) + (3.0 * mu21 - mu03) * (3.0 * mu21 - mu03);
  f.I4 = (mu30 + mu12) * (mu30 + mu12) + (mu21 + mu03) * (mu21 + mu03);
  f.I2_scale = (mu20 + mu02) * (mu20 + mu02);
  if (invariants == ShapeInvariants::paper) {
    f.phi1 = I1 / f.I2;
    f.phi2 = I3 / f.I4;
  } else {
    using std::pow;
    f.phi1 = f.I2 / f.I2_scale;
    f.phi2 = I3 / pow(mu20 + mu02, 2.5);
  }
  f.I4_scale = f.I2_scale * m00;
  return f;
}

// The redundant invariants of features.h, for double and AutoDiff scalars.
template <class T>
std::array<T, kRedundantCount> redundant_terms(const std::array<T, kMomentCount>& m) {
  using std::pow;
  const CentralMoments<T> c = central_moments(m);
  const T size = c.mu20 + c.mu02;
  const T u = c.mu30 + c.mu12, w = c.mu21 + c.mu03;
  const T p = c.mu30 - 3.0 * c.mu12, q = 3.0 * c.mu21 - c.mu03;
  return {(u * u + w * w) / pow(size, 2.5),
          ((c.mu20 - c.mu02) * (u * u - w * w) + 4.0 * c.mu11 * u * w) / pow(size, 3.5),
          (p * u * (u * u - 3.0 * w * w) + q * w * (3.0 * u * u - w * w)) / pow(size, 5.0)};
}

}  // namespace

RedundantFeatures compute_redundant_features(const Moments& moments) {
  using Derivative = Eigen::Matrix<double, kMomentCount, 1>;
  using Dual = Eigen::AutoDiffScalar<Derivative>;
  RedundantFeatures out;
  if (!(moments.m[0] > 0) || !moments.m.allFinite()) return out;
  std::array<Dual, kMomentCount> m;
  for (int k = 0; k < kMomentCount; ++k) m[k] = Dual(moments.m[k], kMomentCount, k);
  const std::array<Dual, kRedundantCount> r = redundant_terms(m);
  for (int k = 0; k < kRedundantCount; ++k) {
    out.s[k] = r[k].value();
    out.ds_dm.row(k) = r[k].derivatives().transpose();
  }
  out.defined = out.s.allFinite() && out.ds_dm.allFinite();
  return out;
}

namespace {

// A comma-separated list of `names` into a mask; false on an unknown name (set in bad_name).
template <std::size_t N>
bool parse_names(const std::string& text, const std::array<const char*, N>& names, std::bitset<N>& mask,
                 std::string& bad_name) {
  mask.reset();
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    bool found = false;
    for (std::size_t k = 0; k < N; ++k)
      if (name == names[k]) mask.set(k), found = true;
    if (!found) return bad_name = name, false;
  }
  return true;
}

template <std::size_t N>
std::string format_names(const std::bitset<N>& mask, const std::array<const char*, N>& names) {
  std::string out;
  for (std::size_t k = 0; k < N; ++k)
    if (mask[k]) out += (out.empty() ? "" : ",") + std::string(names[k]);
  return out;
}

}  // namespace

bool parse_redundant_mask(const std::string& text, RedundantMask& mask, std::string& bad_name) {
  return parse_names(text, kRedundantNames, mask, bad_name);
}

std::string format_redundant_mask(const RedundantMask& mask) { return format_names(mask, kRedundantNames); }

bool parse_feature_mask(const std::string& text, FeatureMask& mask, std::string& bad_name) {
  if (text == "all") {
    mask = FeatureMask(kAllFeatures);
    return true;
  }
  if (!parse_names(text, kFeatureNames, mask, bad_name)) return false;
  return mask.any() || (bad_name = text, false);
}

std::string format_feature_mask(const FeatureMask& mask) { return format_names(mask, kFeatureNames); }

bool Features::defined(const FeatureMask& mask) const {
  for (int k = 0; k < kFeatureCount; ++k)
    if (mask[k] && !defined(k)) return false;
  return true;
}

std::string Features::undefined_explanation(const FeatureMask& mask) const {
  for (int k = 0; k < kFeatureCount; ++k)
    if (mask[k] && !defined(k)) return std::string(kFeatureNames[k]) + ": " + undefined_reason[k];
  return "";
}

bool parse_shape_invariants(const std::string& text, ShapeInvariants& out) {
  if (text == "paper") return out = ShapeInvariants::paper, true;
  if (text == "bounded") return out = ShapeInvariants::bounded, true;
  return false;
}

const char* shape_invariants_name(ShapeInvariants invariants) {
  return invariants == ShapeInvariants::paper ? "paper" : "bounded";
}

Features compute_features(const Moments& moments, ShapeInvariants invariants) {
  using Derivative = Eigen::Matrix<double, kMomentCount, 1>;
  using Dual = Eigen::AutoDiffScalar<Derivative>;
  Features out;
  if (!(moments.m[0] > 0) || !moments.m.allFinite()) {
    out.undefined_reason.fill("empty section (m00 <= 0)");
    return out;
  }
  std::array<Dual, kMomentCount> m;
  for (int k = 0; k < kMomentCount; ++k) m[k] = Dual(moments.m[k], kMomentCount, k);
  const FeatureTerms<Dual> f = feature_terms(m, invariants);

  const std::array<const Dual*, kFeatureCount> values = {&f.xg,     &f.yg,   &f.alpha,
                                                         &f.sqrt_a, &f.phi1, &f.phi2};
  const bool circular = !(f.I2.value() > kInvariantEpsilon * f.I2_scale.value());
  const bool symmetric = !(f.I4.value() > kInvariantEpsilon * f.I4_scale.value());
  const bool paper = invariants == ShapeInvariants::paper;
  if (circular) {
    out.undefined_reason[kAlpha] = "circular second moments (I2 = 0): no main orientation";
    if (paper) out.undefined_reason[kPhi1] = "circular second moments (I2 = 0)";
  }
  if (symmetric && paper) out.undefined_reason[kPhi2] = "centrally symmetric third moments (I4 = 0)";
  for (int k = 0; k < kFeatureCount; ++k) {
    if (!out.defined(k)) continue;
    out.s[k] = values[k]->value();
    out.ds_dm.row(k) = values[k]->derivatives().transpose();
  }
  return out;
}

FeatureVector feature_error(const FeatureVector& s, const FeatureVector& s_desired) {
  FeatureVector e = s - s_desired;
  e[kAlpha] = orientation_difference(s[kAlpha], s_desired[kAlpha]);
  return e;
}

void FeatureMean::add(const FeatureVector& s) {
  if (count_ == 0) alpha_reference_ = s[kAlpha];
  ++count_;
  sum_ += s;
  const double doubled = 2 * orientation_difference(s[kAlpha], alpha_reference_);
  sin_sum_ += std::sin(doubled);
  cos_sum_ += std::cos(doubled);
}

FeatureVector FeatureMean::mean() const {
  if (count_ == 0) return FeatureVector::Zero();
  FeatureVector m = sum_ / count_;
  m[kAlpha] = orientation_difference(alpha_reference_ + 0.5 * std::atan2(sin_sum_, cos_sum_), 0.0);
  return m;
}

FeatureVector normalized_feature_error(const FeatureVector& error, const FeatureVector& s_desired) {
  FeatureVector n = error;
  const double size = s_desired[kSqrtA] > 0 ? s_desired[kSqrtA] : 1.0;
  for (int k : {kXg, kYg, kSqrtA}) n[k] /= size;
  for (int k : {kPhi1, kPhi2}) n[k] /= std::max(std::abs(s_desired[k]), 1.0);
  return n;
}

}  // namespace usvs::servo
