#include "servo/features.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "servo/feature_registry.h"

namespace usvs::servo {
namespace {

// a - b for axis orientations (defined modulo pi), in (-pi/2, pi/2].
double orientation_difference(double a, double b) {
  double d = std::remainder(a - b, std::numbers::pi);
  if (d <= -std::numbers::pi / 2) d += std::numbers::pi;
  return d;
}

}  // namespace

RedundantFeatures compute_redundant_features(const Moments& moments) {
  static const std::vector<const FeatureDefinition*> list = builtin_features().list("redundant");
  RedundantFeatures out;
  if (!(moments.m[0] > 0) || !moments.m.allFinite()) return out;
  const FeatureValues values = evaluate_features(list, moments);
  out.s = values.s;
  out.ds_dm = values.ds_dm;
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

const std::array<const char*, kFeatureCount>& feature_names(const FeatureSet& set) {
  return set.orientation == Orientation::angle ? kFeatureNames : kEccentricityVectorNames;
}

bool parse_feature_mask(const std::string& text, const FeatureSet& set, FeatureMask& mask, std::string& bad_name) {
  if (text == "all") {
    mask = FeatureMask(kAllFeatures);
    return true;
  }
  if (!parse_names(text, feature_names(set), mask, bad_name)) return false;
  return mask.any() || (bad_name = text, false);
}

std::string format_feature_mask(const FeatureMask& mask, const FeatureSet& set) {
  return format_names(mask, feature_names(set));
}

bool Features::defined(const FeatureMask& mask) const {
  for (int k = 0; k < kFeatureCount; ++k)
    if (mask[k] && !defined(k)) return false;
  return true;
}

std::string Features::undefined_explanation(const FeatureMask& mask, const FeatureSet& set) const {
  for (int k = 0; k < kFeatureCount; ++k)
    if (mask[k] && !defined(k)) return std::string(feature_names(set)[k]) + ": " + undefined_reason[k];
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

bool parse_orientation(const std::string& text, Orientation& out) {
  if (text == "angle") return out = Orientation::angle, true;
  if (text == "eccentricity_vector") return out = Orientation::eccentricity_vector, true;
  return false;
}

const char* orientation_name(Orientation orientation) {
  return orientation == Orientation::angle ? "angle" : "eccentricity_vector";
}

Features compute_features(const Moments& moments, const FeatureSet& set) {
  // The registry's four lists of six, one per shape invariants x orientation form.
  static const std::vector<const FeatureDefinition*> lists[2][2] = {
      {builtin_features().list("paper"), builtin_features().list("eccentricity_vector")},
      {builtin_features().list("bounded"), builtin_features().list("eccentricity_vector_bounded")}};
  const FeatureValues values = evaluate_features(
      lists[set.invariants == ShapeInvariants::bounded][set.orientation == Orientation::eccentricity_vector], moments);
  Features out;
  out.s = values.s;
  out.ds_dm = values.ds_dm;
  for (int k = 0; k < kFeatureCount; ++k) out.undefined_reason[k] = values.undefined[k];
  return out;
}

FeatureVector feature_error(const FeatureVector& s, const FeatureVector& s_desired, const FeatureSet& set) {
  FeatureVector e = s - s_desired;
  if (set.wraps_orientation()) e[kAlpha] = orientation_difference(s[kAlpha], s_desired[kAlpha]);
  return e;
}

void FeatureMean::add(const FeatureVector& s) {
  if (count_ == 0) alpha_reference_ = s[kAlpha];
  ++count_;
  sum_ += s;
  if (!wraps_orientation_) return;
  const double doubled = 2 * orientation_difference(s[kAlpha], alpha_reference_);
  sin_sum_ += std::sin(doubled);
  cos_sum_ += std::cos(doubled);
}

FeatureVector FeatureMean::mean() const {
  if (count_ == 0) return FeatureVector::Zero();
  FeatureVector m = sum_ / count_;
  if (wraps_orientation_)
    m[kAlpha] = orientation_difference(alpha_reference_ + 0.5 * std::atan2(sin_sum_, cos_sum_), 0.0);
  return m;
}

FeatureVector normalized_feature_error(const FeatureVector& error, const FeatureVector& s_desired) {
  static const std::vector<const FeatureDefinition*> paper = builtin_features().list("paper");
  FeatureVector n = error;
  const double size = s_desired[kSqrtA] > 0 ? s_desired[kSqrtA] : 1.0;
  for (int k = 0; k < kFeatureCount; ++k) {
    switch (paper[k]->scale) {
      case FeatureScale::length: n[k] /= size; break;
      case FeatureScale::angle: break;
      case FeatureScale::invariant: n[k] /= std::max(std::abs(s_desired[k]), 1.0); break;
      case FeatureScale::relative: n[k] /= std::max(std::abs(s_desired[k]), 1e-3); break;
    }
  }
  return n;
}

}  // namespace usvs::servo
