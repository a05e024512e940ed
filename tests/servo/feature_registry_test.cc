#include "servo/feature_registry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "servo/features.h"

namespace usvs::servo {
namespace {

// Raw moments of a sheared, off-centre ellipse-like section (any m00 > 0 with mu20 mu02 > mu11^2).
Moments some_moments() {
  Moments m;
  m.m << 2e-4, 1e-6, 9e-6, 4e-8, 6e-9, 5.3e-7, 3e-10, 1e-10, 2e-10, 2.6e-8;
  return m;
}

// The toy of the header: one function on dual numbers, one add() line.
MomentDual elongation(const DualMoments& c) {
  using std::sqrt;
  const MomentDual trace = c.mu20 + c.mu02;
  const MomentDual root = sqrt((c.mu20 - c.mu02) * (c.mu20 - c.mu02) + 4.0 * c.mu11 * c.mu11);
  return (trace + root) / (trace - root);  // l1 / l2, the eigenvalues' ratio
}

TEST(FeatureRegistry, AToyFeatureIsOneFunctionAndOneLineWithAnExactMomentJacobian) {
  FeatureRegistry registry = builtin_features();
  registry.add({"elongation", "l1 / l2 of the second-moment matrix", &elongation, nullptr, FeatureScale::invariant});
  registry.add_list("toy", {"xg", "elongation"});
  const Moments m = some_moments();
  const FeatureValues v = evaluate_features(registry.list("toy"), m);
  ASSERT_TRUE(v.defined());
  ASSERT_EQ(v.s.size(), 2);
  EXPECT_DOUBLE_EQ(v.s[0], m.m[1] / m.m[0]);
  // l1 / l2 from the central moments in closed form.
  const CentralMoments c = central_moments(m);
  const double root = std::sqrt((c.mu20 - c.mu02) * (c.mu20 - c.mu02) + 4 * c.mu11 * c.mu11);
  EXPECT_NEAR(v.s[1], (c.mu20 + c.mu02 + root) / (c.mu20 + c.mu02 - root), 1e-9 * v.s[1]);
  // d(elongation)/dm against central finite differences.
  for (int k = 0; k < kMomentCount; ++k) {
    const double h = 1e-6 * std::abs(m.m[k]) + 1e-18;
    Moments plus = m, minus = m;
    plus.m[k] += h, minus.m[k] -= h;
    const double numeric = (evaluate_features(registry.list("toy"), plus).s[1] -
                            evaluate_features(registry.list("toy"), minus).s[1]) / (2 * h);
    EXPECT_NEAR(v.ds_dm(1, k), numeric, 1e-5 * std::abs(numeric) + 1e-9 * v.ds_dm.row(1).norm()) << kMomentNames[k];
  }
}

TEST(FeatureRegistry, BuiltinListsAreThePapersSixTheBoundedPairAndTheRedundantInvariants) {
  const FeatureRegistry& r = builtin_features();
  std::vector<std::string> paper;
  for (const FeatureDefinition* d : r.list("paper")) paper.push_back(d->name);
  EXPECT_EQ(paper, std::vector<std::string>(kFeatureNames.begin(), kFeatureNames.end()));
  EXPECT_EQ(r.list("bounded")[4]->name, "phi1_bounded");
  EXPECT_EQ(r.list("redundant").size(), static_cast<size_t>(kRedundantCount));
  // A list by feature names, in the order given.
  const std::vector<const FeatureDefinition*> two = r.list("sqrt_a,xg");
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0]->name, "sqrt_a");
  // compute_features is the paper's list.
  const Moments m = some_moments();
  const FeatureValues v = evaluate_features(r.list("paper"), m);
  const Features f = compute_features(m);
  for (int k = 0; k < kFeatureCount; ++k) EXPECT_EQ(v.s[k], f.s[k]);
}

TEST(FeatureRegistry, NamesAreCheckedAndDegenerateSectionsSaidWhy) {
  FeatureRegistry r = builtin_features();
  EXPECT_THROW(r.add({"xg", "again", &elongation}), std::invalid_argument);
  EXPECT_THROW(r.add({"nothing", "no value", nullptr}), std::invalid_argument);
  EXPECT_THROW(r.add_list("bad", {"xg", "nosuch"}), std::invalid_argument);
  EXPECT_THROW(r.list("xg,nosuch"), std::invalid_argument);
  // A disc: circular second moments; alpha and the paper's phi1 undefined, the bounded phi1 not.
  Moments disc;
  disc.m << 1e-4, 0, 0, 1e-9, 0, 1e-9, 0, 0, 0, 0;
  const FeatureValues paper = evaluate_features(r.list("paper"), disc);
  EXPECT_NE(paper.undefined[kAlpha], nullptr);
  EXPECT_NE(paper.undefined[kPhi1], nullptr);
  EXPECT_EQ(paper.undefined[kXg], nullptr);
  EXPECT_EQ(evaluate_features(r.list("bounded"), disc).undefined[kPhi1], nullptr);
  const FeatureValues empty = evaluate_features(r.list("paper"), Moments{});
  EXPECT_STREQ(empty.undefined[0], "empty section (m00 <= 0)");
}

}  // namespace
}  // namespace usvs::servo
