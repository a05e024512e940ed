#include "servo/feature_registry.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace usvs::servo {
namespace {

// Relative thresholds under which I2 and I4 count as zero; both invariants are ratios of
// quantities of the same dimension, so the thresholds are scale-free.
constexpr double kInvariantEpsilon = 1e-12;

// --- The building blocks of eq. 50-51 (features.h). ---
MomentDual I1(const DualMoments& c) { return c.mu11 * c.mu11 - c.mu20 * c.mu02; }
MomentDual I2(const DualMoments& c) { return 4.0 * c.mu11 * c.mu11 + (c.mu20 - c.mu02) * (c.mu20 - c.mu02); }
MomentDual I3(const DualMoments& c) {
  return (c.mu30 - 3.0 * c.mu12) * (c.mu30 - 3.0 * c.mu12) + (3.0 * c.mu21 - c.mu03) * (3.0 * c.mu21 - c.mu03);
}
MomentDual I4(const DualMoments& c) {
  return (c.mu30 + c.mu12) * (c.mu30 + c.mu12) + (c.mu21 + c.mu03) * (c.mu21 + c.mu03);
}
// (mu20 + mu02)^2: the magnitude of the second moments that makes I2's zero test relative.
MomentDual second_moment_scale(const DualMoments& c) { return (c.mu20 + c.mu02) * (c.mu20 + c.mu02); }

const char* circular(const DualMoments& c) {
  return I2(c).value() > kInvariantEpsilon * second_moment_scale(c).value() ? nullptr
                                                                           : "circular second moments (I2 = 0)";
}
const char* no_orientation(const DualMoments& c) {
  return circular(c) ? "circular second moments (I2 = 0): no main orientation" : nullptr;
}
const char* centrally_symmetric(const DualMoments& c) {
  return I4(c).value() > kInvariantEpsilon * second_moment_scale(c).value() * c.m[0].value()
             ? nullptr
             : "centrally symmetric third moments (I4 = 0)";
}

// --- The built-in features. ---
MomentDual xg(const DualMoments& c) { return c.xg; }
MomentDual yg(const DualMoments& c) { return c.yg; }
MomentDual alpha(const DualMoments& c) {
  using std::atan2;
  return 0.5 * atan2(2.0 * c.mu11, c.mu20 - c.mu02);
}
MomentDual sqrt_a(const DualMoments& c) {
  using std::sqrt;
  return sqrt(c.m[0]);
}
MomentDual phi1(const DualMoments& c) { return I1(c) / I2(c); }
MomentDual phi2(const DualMoments& c) { return I3(c) / I4(c); }
MomentDual phi1_bounded(const DualMoments& c) { return I2(c) / second_moment_scale(c); }
MomentDual phi2_bounded(const DualMoments& c) {
  using std::pow;
  return I3(c) / pow(c.mu20 + c.mu02, 2.5);
}
// The eccentricity vector (features.h): the second moments' shape in Cartesian form.
MomentDual ecc_cos(const DualMoments& c) { return (c.mu20 - c.mu02) / (c.mu20 + c.mu02); }
MomentDual ecc_sin(const DualMoments& c) { return 2.0 * c.mu11 / (c.mu20 + c.mu02); }
// Hu's phi4, phi6 and phi5 with c = mu20 + mu02, u = mu30 + mu12, w = mu21 + mu03,
// p = mu30 - 3 mu12, q = 3 mu21 - mu03.
MomentDual phi3(const DualMoments& c) {
  using std::pow;
  const MomentDual u = c.mu30 + c.mu12, w = c.mu21 + c.mu03;
  return (u * u + w * w) / pow(c.mu20 + c.mu02, 2.5);
}
MomentDual phi4(const DualMoments& c) {
  using std::pow;
  const MomentDual u = c.mu30 + c.mu12, w = c.mu21 + c.mu03;
  return ((c.mu20 - c.mu02) * (u * u - w * w) + 4.0 * c.mu11 * u * w) / pow(c.mu20 + c.mu02, 3.5);
}
MomentDual phi5(const DualMoments& c) {
  using std::pow;
  const MomentDual u = c.mu30 + c.mu12, w = c.mu21 + c.mu03;
  const MomentDual p = c.mu30 - 3.0 * c.mu12, q = 3.0 * c.mu21 - c.mu03;
  return (p * u * (u * u - 3.0 * w * w) + q * w * (3.0 * u * u - w * w)) / pow(c.mu20 + c.mu02, 5.0);
}

FeatureRegistry make_builtin_features() {
  FeatureRegistry r;
  r.add({"xg", "centre of gravity, image x: m10 / m00 (eq. 39)", &xg, nullptr, FeatureScale::length});
  r.add({"yg", "centre of gravity, image y (depth): m01 / m00 (eq. 39)", &yg, nullptr, FeatureScale::length});
  r.add({"alpha", "main orientation: 1/2 atan2(2 mu11, mu20 - mu02), in (-pi/2, pi/2] (eq. 39)", &alpha,
         &no_orientation, FeatureScale::angle});
  r.add({"sqrt_a", "square root of the area: sqrt(m00) (eq. 39)", &sqrt_a, nullptr, FeatureScale::length});
  r.add({"phi1", "I1 / I2, I1 = mu11^2 - mu20 mu02, I2 = 4 mu11^2 + (mu20 - mu02)^2 (eq. 50)", &phi1, &circular,
         FeatureScale::invariant});
  r.add({"phi2", "I3 / I4, third-order invariants (eq. 51)", &phi2, &centrally_symmetric, FeatureScale::invariant});
  r.add({"phi1_bounded", "I2 / (mu20 + mu02)^2 in [0, 1]: an eccentricity, no pole", &phi1_bounded, nullptr,
         FeatureScale::invariant});
  r.add({"phi2_bounded", "I3 / (mu20 + mu02)^(5/2): third-order, normalised by the size, no pole", &phi2_bounded,
         nullptr, FeatureScale::invariant});
  r.add({"ecc_cos", "(mu20 - mu02) / (mu20 + mu02) = e cos 2 alpha: the eccentricity vector's first component, no pole",
         &ecc_cos, nullptr, FeatureScale::invariant});
  r.add({"ecc_sin", "2 mu11 / (mu20 + mu02) = e sin 2 alpha: the eccentricity vector's second component, no pole",
         &ecc_sin, nullptr, FeatureScale::invariant});
  r.add({"phi3", "Hu's phi4: (u^2 + w^2) / c^(5/2)", &phi3, nullptr, FeatureScale::relative});
  r.add({"phi4", "Hu's phi6: ((mu20 - mu02)(u^2 - w^2) + 4 mu11 u w) / c^(7/2)", &phi4, nullptr,
         FeatureScale::relative});
  r.add({"phi5", "Hu's phi5: (p u (u^2 - 3 w^2) + q w (3 u^2 - w^2)) / c^5", &phi5, nullptr,
         FeatureScale::relative});
  r.add_list("paper", {"xg", "yg", "alpha", "sqrt_a", "phi1", "phi2"});
  r.add_list("bounded", {"xg", "yg", "alpha", "sqrt_a", "phi1_bounded", "phi2_bounded"});
  r.add_list("eccentricity_vector", {"xg", "yg", "ecc_cos", "sqrt_a", "ecc_sin", "phi2"});
  r.add_list("eccentricity_vector_bounded", {"xg", "yg", "ecc_cos", "sqrt_a", "ecc_sin", "phi2_bounded"});
  r.add_list("redundant", {"phi3", "phi4", "phi5"});
  return r;
}

}  // namespace

DualMoments dual_moments(const Moments& moments) {
  DualMoments c;
  std::array<MomentDual, kMomentCount>& m = c.m;
  for (int k = 0; k < kMomentCount; ++k) m[k] = MomentDual(moments.m[k], kMomentCount, k);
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

void FeatureRegistry::add(FeatureDefinition definition) {
  if (!definition.value) throw std::invalid_argument("feature " + definition.name + ": no value function");
  if (find(definition.name)) throw std::invalid_argument("feature " + definition.name + " is already registered");
  definitions_.push_back(std::move(definition));
}

void FeatureRegistry::add_list(const std::string& name, const std::vector<std::string>& features) {
  for (const std::string& f : features)
    if (!find(f)) throw std::invalid_argument("feature list " + name + ": unknown feature " + f);
  lists_[name] = features;
}

const FeatureDefinition* FeatureRegistry::find(const std::string& name) const {
  for (const FeatureDefinition& d : definitions_)
    if (d.name == name) return &d;
  return nullptr;
}

std::vector<std::string> FeatureRegistry::names() const {
  std::vector<std::string> out;
  for (const FeatureDefinition& d : definitions_) out.push_back(d.name);
  return out;
}

std::vector<const FeatureDefinition*> FeatureRegistry::list(const std::string& name_or_features) const {
  std::vector<std::string> names;
  if (const auto it = lists_.find(name_or_features); it != lists_.end()) {
    names = it->second;
  } else {
    std::stringstream in(name_or_features);
    for (std::string name; std::getline(in, name, ',');) names.push_back(name);
  }
  std::vector<const FeatureDefinition*> out;
  for (const std::string& name : names) {
    const FeatureDefinition* d = find(name);
    if (!d) throw std::invalid_argument("unknown feature or feature list \"" + name + "\"");
    out.push_back(d);
  }
  return out;
}

const FeatureRegistry& builtin_features() {
  static const FeatureRegistry registry = make_builtin_features();
  return registry;
}

bool FeatureValues::defined() const {
  for (const char* reason : undefined)
    if (reason) return false;
  return true;
}

FeatureValues evaluate_features(const std::vector<const FeatureDefinition*>& list, const Moments& moments) {
  const int n = static_cast<int>(list.size());
  FeatureValues out;
  out.s = Eigen::VectorXd::Zero(n);
  out.ds_dm = Eigen::Matrix<double, Eigen::Dynamic, kMomentCount>::Zero(n, kMomentCount);
  out.undefined.assign(n, nullptr);
  if (!(moments.m[0] > 0) || !moments.m.allFinite()) {
    out.undefined.assign(n, "empty section (m00 <= 0)");
    return out;
  }
  const DualMoments c = dual_moments(moments);
  for (int k = 0; k < n; ++k) {
    if (list[k]->undefined && (out.undefined[k] = list[k]->undefined(c))) continue;
    const MomentDual f = list[k]->value(c);
    out.s[k] = f.value();
    out.ds_dm.row(k) = f.derivatives().transpose();
  }
  return out;
}

}  // namespace usvs::servo
