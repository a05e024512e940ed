#include "servo/features.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <numbers>
#include <random>

namespace usvs::servo {
namespace {

Contour polygon(const std::vector<Eigen::Vector2d>& points) {
  Contour c;
  c.points = points;
  c.normals.assign(points.size(), Eigen::Vector3d(1, 0, 0));
  return c;
}

// An irregular star-shaped polygon with no symmetry, around (cx, cy).
std::vector<Eigen::Vector2d> blob(double cx, double cy) {
  std::vector<Eigen::Vector2d> p;
  for (int k = 0; k < 90; ++k) {
    const double g = 2 * std::numbers::pi * k / 90;
    const double r = 0.015 * (1 + 0.3 * std::cos(g) + 0.15 * std::sin(2 * g + 0.4) + 0.1 * std::cos(3 * g));
    p.emplace_back(cx + r * std::cos(g), cy + 0.6 * r * std::sin(g));
  }
  return p;
}

std::vector<Eigen::Vector2d> moved(const std::vector<Eigen::Vector2d>& points, double angle,
                                   const Eigen::Vector2d& shift) {
  const Eigen::Rotation2Dd R(angle);
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : points) out.push_back(R * p + shift);
  return out;
}

// An ellipse of semi-axes (a, b) turned by `angle` about its centre, as a fine polygon.
std::vector<Eigen::Vector2d> ellipse(double a, double b, double angle, const Eigen::Vector2d& centre) {
  std::vector<Eigen::Vector2d> p;
  for (int k = 0; k < 4000; ++k) {
    const double g = 2 * std::numbers::pi * k / 4000;
    p.emplace_back(a * std::cos(g), b * std::sin(g));
  }
  return moved(p, angle, centre);
}

TEST(Features, RotatedRectangleOrientation) {
  for (double theta : {-1.2, -0.3, 0.0, 0.4, 1.1}) {
    std::vector<Eigen::Vector2d> r = {{-0.02, -0.005}, {0.02, -0.005}, {0.02, 0.005}, {-0.02, 0.005}};
    const Features f = compute_features(compute_moments({polygon(moved(r, theta, {0.01, 0.05}))}));
    EXPECT_NEAR(f.s[kAlpha], theta, 1e-12);
    EXPECT_NEAR(f.s[kXg], 0.01, 1e-15);
    EXPECT_NEAR(f.s[kYg], 0.05, 1e-15);
    EXPECT_NEAR(f.s[kSqrtA], std::sqrt(0.04 * 0.01), 1e-15);
    // phi1 = I1 / I2 for a rectangle: -w^2 h^2 / (w^2 - h^2)^2 (areas cancel).
    const double w2 = 0.04 * 0.04, h2 = 0.01 * 0.01;
    EXPECT_NEAR(f.s[kPhi1], -w2 * h2 / ((w2 - h2) * (w2 - h2)), 1e-10);
    // Centrally symmetric: phi2 undefined.
    EXPECT_FALSE(f.defined(kPhi2));
  }
}

TEST(Features, InvariantsUnchangedByInPlaneMotion) {
  const auto base = blob(0.0, 0.06);
  const Features f0 = compute_features(compute_moments({polygon(base)}));
  ASSERT_TRUE(f0.defined(FeatureMask(kAllFeatures)));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3, 3), shift(-0.02, 0.02);
  for (int trial = 0; trial < 10; ++trial) {
    const double a = angle(rng);
    const Eigen::Vector2d t(shift(rng), shift(rng));
    const Features f = compute_features(compute_moments({polygon(moved(base, a, t))}));
    EXPECT_NEAR(f.s[kSqrtA], f0.s[kSqrtA], 1e-14);
    EXPECT_NEAR(f.s[kPhi1], f0.s[kPhi1], 1e-10 * std::abs(f0.s[kPhi1]));
    EXPECT_NEAR(f.s[kPhi2], f0.s[kPhi2], 1e-8 * std::abs(f0.s[kPhi2]));
    // alpha turns with the section, modulo pi.
    FeatureVector expected = f0.s;
    expected[kAlpha] += a;
    EXPECT_NEAR(feature_error(f.s, expected)[kAlpha], 0, 1e-10);
    const Eigen::Vector2d g = Eigen::Rotation2Dd(a) * Eigen::Vector2d(f0.s[kXg], f0.s[kYg]) + t;
    EXPECT_NEAR(f.s[kXg], g.x(), 1e-14);
    EXPECT_NEAR(f.s[kYg], g.y(), 1e-14);
  }
}

TEST(Features, MomentJacobianMatchesCentralDifferences) {
  const Moments m = compute_moments({polygon(blob(0.004, 0.055))});
  const Features f = compute_features(m);
  for (int k = 0; k < kMomentCount; ++k) {
    const double h = 1e-6 * std::abs(m.m[k]) + 1e-30;
    Moments plus = m, minus = m;
    plus.m[k] += h;
    minus.m[k] -= h;
    const FeatureVector fd = (compute_features(plus).s - compute_features(minus).s) / (2 * h);
    for (int r = 0; r < kFeatureCount; ++r) {
      // Relative to the row's largest term |ds/dm_l * m_l|, expressed per unit of m_k.
      const double scale = f.ds_dm.row(r).cwiseAbs().cwiseProduct(m.m.cwiseAbs().transpose()).maxCoeff() / std::abs(m.m[k]);
      EXPECT_NEAR(f.ds_dm(r, k), fd[r], 1e-4 * scale) << kFeatureNames[r] << " / " << kMomentNames[k];
    }
  }
}

TEST(Features, RegularPolygonsAreDegenerate) {
  // An n-fold symmetric section (n >= 3) has isotropic second moments (I2 = 0) and zero
  // (mu30 + mu12, mu21 + mu03), so I4 = 0 too, while I3 survives for n = 3.
  auto regular = [](int n) {
    std::vector<Eigen::Vector2d> p;
    for (int k = 0; k < n; ++k)
      p.emplace_back(0.01 * std::cos(2 * std::numbers::pi * k / n), 0.05 + 0.01 * std::sin(2 * std::numbers::pi * k / n));
    return p;
  };
  const Features hexagon = compute_features(compute_moments({polygon(regular(6))}));
  EXPECT_FALSE(hexagon.defined(kAlpha));
  EXPECT_FALSE(hexagon.defined(kPhi1));
  EXPECT_FALSE(hexagon.defined(kPhi2));
  EXPECT_TRUE(hexagon.defined(kSqrtA));
  EXPECT_EQ(hexagon.ds_dm.row(kPhi1).norm(), 0);
  EXPECT_NE(hexagon.undefined_explanation(FeatureMask(kAllFeatures), FeatureSet{}).find("I2 = 0"), std::string::npos);
  const Features triangle = compute_features(compute_moments({polygon(regular(3))}));
  EXPECT_FALSE(triangle.defined(kPhi1));
  EXPECT_FALSE(triangle.defined(kPhi2));
  const Features irregular = compute_features(compute_moments({polygon(blob(0, 0.05))}));
  EXPECT_TRUE(irregular.defined(FeatureMask(kAllFeatures)));
  // The sphere's subset {xg, yg, sqrt_a} stays defined.
  FeatureMask sphere;
  ASSERT_TRUE([&] { std::string bad; return parse_feature_mask("xg,yg,sqrt_a", FeatureSet{}, sphere, bad); }());
  EXPECT_TRUE(hexagon.defined(sphere));
}

TEST(Features, EmptySectionIsUndefined) {
  const Features f = compute_features(Moments{});
  for (int k = 0; k < kFeatureCount; ++k) EXPECT_FALSE(f.defined(k));
  EXPECT_NE(f.undefined_explanation(FeatureMask(kAllFeatures), FeatureSet{}).find("empty section"), std::string::npos);
}

TEST(Features, AlphaErrorIsTakenModuloPi) {
  FeatureVector s = FeatureVector::Zero(), d = FeatureVector::Zero();
  s[kAlpha] = 1.5;
  d[kAlpha] = -1.5;  // 3.0 apart, i.e. 3 - pi modulo pi
  EXPECT_NEAR(feature_error(s, d)[kAlpha], 3.0 - std::numbers::pi, 1e-15);
  s[kAlpha] = std::numbers::pi / 2;
  d[kAlpha] = 0;
  EXPECT_NEAR(feature_error(s, d)[kAlpha], std::numbers::pi / 2, 1e-15);  // in (-pi/2, pi/2]
}

TEST(Features, MaskParsing) {
  FeatureMask mask;
  std::string bad;
  EXPECT_TRUE(parse_feature_mask("phi1,xg", FeatureSet{}, mask, bad));
  EXPECT_EQ(format_feature_mask(mask, FeatureSet{}), "xg,phi1");
  EXPECT_TRUE(parse_feature_mask("all", FeatureSet{}, mask, bad));
  EXPECT_EQ(mask.count(), 6u);
  EXPECT_FALSE(parse_feature_mask("xg,gamma", FeatureSet{}, mask, bad));
  EXPECT_EQ(bad, "gamma");
}

TEST(FeatureMean, AlphaIsAveragedOnTheCircleModuloPi) {
  // Orientations of 89 and -89 degrees are 2 degrees apart: their mean is 90 (= -90), not 0.
  const double degree = std::numbers::pi / 180;
  FeatureMean mean;
  FeatureVector a = FeatureVector::Zero(), b = FeatureVector::Zero();
  a[kAlpha] = 89 * degree, a[kXg] = 0.01;
  b[kAlpha] = -89 * degree, b[kXg] = 0.03;
  mean.add(a);
  mean.add(b);
  const FeatureVector m = mean.mean();
  EXPECT_NEAR(std::abs(m[kAlpha]), 90 * degree, 1e-12);
  EXPECT_NEAR(m[kXg], 0.02, 1e-15);  // the other features: arithmetic
  // 80, 85 and -85 degrees: the circular mean is 1/2 atan2 of the doubled angles' sums.
  FeatureMean three;
  double sin_sum = 0, cos_sum = 0;
  for (double deg : {80.0, 85.0, -85.0}) {
    FeatureVector s = FeatureVector::Zero();
    s[kAlpha] = deg * degree;
    three.add(s);
    sin_sum += std::sin(2 * deg * degree), cos_sum += std::cos(2 * deg * degree);
  }
  double expected = 0.5 * std::atan2(sin_sum, cos_sum);
  EXPECT_NEAR(feature_error(three.mean(), FeatureVector::Unit(kAlpha) * expected)[kAlpha], 0, 1e-12);
  EXPECT_GT(three.mean()[kAlpha], 80 * degree);  // within (-pi/2, pi/2], near +90 here
}

TEST(FeatureMean, OneSampleIsItsOwnMeanExactly) {
  FeatureVector s;
  s << 0.001, -0.002, 1.2345678901234567, 0.03, -0.57, 14.1;
  FeatureMean mean;
  mean.add(s);
  EXPECT_EQ(mean.mean(), s);
  EXPECT_EQ(FeatureMean().mean(), FeatureVector::Zero());
}

TEST(Features, BoundedInvariantsHaveClosedFormsAndNoPole) {
  // An ellipse of semi-axes (a, b): second-moment eigenvalues proportional to a^2 and b^2, so the
  // bounded phi1 = ((a^2 - b^2) / (a^2 + b^2))^2; its third central moments vanish: phi2 = 0.
  // Sampled as a fine polygon, so to the polygon's accuracy.
  const double a = 0.02, b = 0.012;
  const Features f = compute_features(compute_moments(section_of(polygon(ellipse(a, b, 0.4, {0.01, 0.05})))),
                                      ShapeInvariants::bounded);
  const double expected = std::pow((a * a - b * b) / (a * a + b * b), 2);
  EXPECT_NEAR(f.s[kPhi1], expected, 1e-5);
  EXPECT_NEAR(f.s[kPhi2], 0, 1e-6);
  EXPECT_TRUE(f.defined(kPhi2));  // the paper's phi2 is 0/0 here
  EXPECT_FALSE(compute_features(compute_moments(section_of(polygon(ellipse(a, b, 0.4, {0.01, 0.05})))))
                   .defined(kPhi2));
  // A circle: phi1 = 0 and defined (the paper's phi1 has its pole here); alpha stays undefined.
  const Features circle = compute_features(compute_moments(section_of(polygon(ellipse(a, a, 0, {0, 0.05})))),
                                           ShapeInvariants::bounded);
  EXPECT_TRUE(circle.defined(kPhi1));
  EXPECT_NEAR(circle.s[kPhi1], 0, 1e-9);
  EXPECT_FALSE(circle.defined(kAlpha));
  // Invariant to in-plane motion and to scale, like the paper's.
  const std::vector<Eigen::Vector2d> shape = blob(0.0, 0.05);
  const Features f0 = compute_features(compute_moments(section_of(polygon(shape))), ShapeInvariants::bounded);
  std::vector<Eigen::Vector2d> scaled;
  for (const auto& p : moved(shape, 0.9, {0.004, -0.003})) scaled.push_back(1.7 * p);
  const Features f1 = compute_features(compute_moments(section_of(polygon(scaled))), ShapeInvariants::bounded);
  EXPECT_NEAR(f1.s[kPhi1], f0.s[kPhi1], 1e-9);
  EXPECT_NEAR(f1.s[kPhi2], f0.s[kPhi2], 1e-9 * std::abs(f0.s[kPhi2]) + 1e-12);
  EXPECT_GE(f0.s[kPhi1], 0);
  EXPECT_LE(f0.s[kPhi1], 1);
  ShapeInvariants parsed;
  EXPECT_TRUE(parse_shape_invariants("bounded", parsed));
  EXPECT_EQ(parsed, ShapeInvariants::bounded);
  EXPECT_FALSE(parse_shape_invariants("log", parsed));
}

TEST(EccentricityVector, IsTheEllipsesElongationAtTwiceItsOrientationWithNoPoleAtACircle) {
  // An ellipse of semi-axes (a, b) turned by theta: e = (a^2 - b^2) / (a^2 + b^2), the vector
  // e (cos 2 theta, sin 2 theta) in alpha's and phi1's slots, and e^2 the bounded phi1.
  const FeatureSet vector_set{ShapeInvariants::bounded, Orientation::eccentricity_vector};
  const double a = 0.02, b = 0.012, e = (a * a - b * b) / (a * a + b * b);
  for (double theta : {-1.3, -0.4, 0.0, 0.7, 1.5}) {
    const Moments m = compute_moments(section_of(polygon(ellipse(a, b, theta, {0.01, 0.05}))));
    const Features f = compute_features(m, vector_set);
    EXPECT_NEAR(f.s[kAlpha], e * std::cos(2 * theta), 1e-6) << theta;
    EXPECT_NEAR(f.s[kPhi1], e * std::sin(2 * theta), 1e-6) << theta;
    const Features bounded = compute_features(m, ShapeInvariants::bounded);
    EXPECT_NEAR(f.s[kAlpha] * f.s[kAlpha] + f.s[kPhi1] * f.s[kPhi1], bounded.s[kPhi1], 1e-12);
    // The other slots are the bounded set's, bit for bit.
    for (int k : {kXg, kYg, kSqrtA, kPhi2}) EXPECT_EQ(f.s[k], bounded.s[k]);
  }
  // A circle: alpha is undefined, the vector is defined and zero, its derivative finite.
  const Features circle = compute_features(compute_moments(section_of(polygon(ellipse(a, a, 0, {0, 0.05})))), vector_set);
  EXPECT_TRUE(circle.defined(FeatureMask(kAllFeatures)));
  EXPECT_NEAR(circle.s[kAlpha], 0, 1e-9);
  EXPECT_NEAR(circle.s[kPhi1], 0, 1e-9);
  EXPECT_TRUE(circle.ds_dm.allFinite());
  // Towards a circle alpha's moment Jacobian grows as 1 / e (e 5e-3 -> 5e-5: a hundredfold); the
  // vector's rows keep their size.
  const auto rows_near_circle = [&](double minor) {
    const Moments m = compute_moments(section_of(polygon(ellipse(a, minor, 0.3, {0, 0.05}))));
    return std::array<double, 3>{compute_features(m).ds_dm.row(kAlpha).norm(),
                                 compute_features(m, vector_set).ds_dm.row(kAlpha).norm(),
                                 compute_features(m, vector_set).ds_dm.row(kPhi1).norm()};
  };
  const std::array<double, 3> near = rows_near_circle(0.0199), nearer = rows_near_circle(0.019999);
  EXPECT_GT(nearer[0] / near[0], 50);
  for (int r : {1, 2}) {
    EXPECT_GT(nearer[r] / near[r], 0.5);
    EXPECT_LT(nearer[r] / near[r], 2.0);
  }
  // Its moment Jacobian by central differences.
  const Moments m = compute_moments({polygon(blob(0.004, 0.055))});
  const Features f = compute_features(m, vector_set);
  for (int k = 0; k < kMomentCount; ++k) {
    const double h = 1e-6 * std::abs(m.m[k]) + 1e-30;
    Moments plus = m, minus = m;
    plus.m[k] += h;
    minus.m[k] -= h;
    const FeatureVector fd = (compute_features(plus, vector_set).s - compute_features(minus, vector_set).s) / (2 * h);
    for (int r : {kAlpha, kPhi1}) {
      const double scale = f.ds_dm.row(r).cwiseAbs().cwiseProduct(m.m.cwiseAbs().transpose()).maxCoeff() / std::abs(m.m[k]);
      EXPECT_NEAR(f.ds_dm(r, k), fd[r], 1e-4 * scale) << kEccentricityVectorNames[r] << " / " << kMomentNames[k];
    }
  }
}

TEST(EccentricityVector, ErrorsAndMeansArePlainDifferencesAndAveragesNotModuloPi) {
  const FeatureSet vector_set{ShapeInvariants::bounded, Orientation::eccentricity_vector};
  FeatureVector s = FeatureVector::Zero(), d = FeatureVector::Zero();
  s[kAlpha] = 0.9;
  d[kAlpha] = -0.9;
  EXPECT_DOUBLE_EQ(feature_error(s, d, vector_set)[kAlpha], 1.8);
  EXPECT_NEAR(feature_error(s, d)[kAlpha], 1.8 - std::numbers::pi, 1e-15);  // alpha's: modulo pi
  FeatureMean mean(vector_set);
  mean.add(s);
  mean.add(d);
  EXPECT_DOUBLE_EQ(mean.mean()[kAlpha], 0.0);
  // Names, and masks by them.
  EXPECT_STREQ(feature_names(vector_set)[kAlpha], "ecc_cos");
  EXPECT_STREQ(feature_names(vector_set)[kPhi1], "ecc_sin");
  EXPECT_STREQ(feature_names(ShapeInvariants::bounded)[kAlpha], "alpha");
  FeatureMask mask;
  std::string bad;
  ASSERT_TRUE(parse_feature_mask("xg,yg,ecc_cos,sqrt_a,ecc_sin", vector_set, mask, bad));
  EXPECT_EQ(mask, FeatureMask(0b011111));
  EXPECT_EQ(format_feature_mask(mask, vector_set), "xg,yg,ecc_cos,sqrt_a,ecc_sin");
  EXPECT_FALSE(parse_feature_mask("xg,alpha", vector_set, mask, bad));
  EXPECT_EQ(bad, "alpha");
  EXPECT_FALSE(parse_feature_mask("xg,ecc_cos", FeatureSet{}, mask, bad));
  Orientation parsed;
  EXPECT_TRUE(parse_orientation("eccentricity_vector", parsed));
  EXPECT_EQ(parsed, Orientation::eccentricity_vector);
  EXPECT_STREQ(orientation_name(parsed), "eccentricity_vector");
  EXPECT_FALSE(parse_orientation("polar", parsed));
}

TEST(RedundantFeatures, InvariantToInPlaneMotionAndScaleWithAnExactMomentJacobian) {
  const auto base = blob(0.004, 0.055);
  const RedundantFeatures r0 = compute_redundant_features(compute_moments({polygon(base)}));
  ASSERT_TRUE(r0.defined);
  for (int k = 0; k < kRedundantCount; ++k) EXPECT_GT(std::abs(r0.s[k]), 1e-12) << kRedundantNames[k];  // not vacuous
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-3, 3), shift(-0.02, 0.02), scale(0.5, 2);
  for (int trial = 0; trial < 8; ++trial) {
    const double k_scale = scale(rng);
    std::vector<Eigen::Vector2d> p = moved(base, angle(rng), Eigen::Vector2d(shift(rng), shift(rng)));
    for (auto& q : p) q *= k_scale;
    const RedundantFeatures r = compute_redundant_features(compute_moments({polygon(p)}));
    for (int k = 0; k < kRedundantCount; ++k)
      EXPECT_NEAR(r.s[k], r0.s[k], 1e-8 * std::abs(r0.s[k])) << kRedundantNames[k] << " trial " << trial;
  }
  // ds/dm against central differences, relative to each row's largest term.
  const Moments m = compute_moments({polygon(base)});
  for (int k = 0; k < kMomentCount; ++k) {
    const double h = 1e-6 * std::abs(m.m[k]) + 1e-30;
    Moments plus = m, minus = m;
    plus.m[k] += h;
    minus.m[k] -= h;
    const RedundantVector fd = (compute_redundant_features(plus).s - compute_redundant_features(minus).s) / (2 * h);
    for (int r = 0; r < kRedundantCount; ++r) {
      const double row_scale = r0.ds_dm.row(r).cwiseAbs().cwiseProduct(m.m.cwiseAbs().transpose()).maxCoeff() / std::abs(m.m[k]);
      EXPECT_NEAR(r0.ds_dm(r, k), fd[r], 1e-4 * row_scale) << kRedundantNames[r] << " / " << kMomentNames[k];
    }
  }
  EXPECT_FALSE(compute_redundant_features(Moments{}).defined);
}

TEST(RedundantFeatures, MaskParsing) {
  RedundantMask mask;
  std::string bad;
  EXPECT_TRUE(parse_redundant_mask("", mask, bad));
  EXPECT_TRUE(mask.none());
  EXPECT_TRUE(parse_redundant_mask("phi5,phi3", mask, bad));
  EXPECT_EQ(format_redundant_mask(mask), "phi3,phi5");
  EXPECT_FALSE(parse_redundant_mask("phi3,phi6", mask, bad));
  EXPECT_EQ(bad, "phi6");
}

}  // namespace
}  // namespace usvs::servo

namespace usvs::servo {
namespace {

TEST(Features, NormalizedErrorScalesLengthsBySizeAndInvariantsByTheirTarget) {
  FeatureVector s_desired;
  s_desired << 0.01, -0.02, 0.3, 0.02, 0.5, -4.0;
  FeatureVector e;
  e << 0.001, 0.002, 0.1, -0.004, 0.25, 2.0;
  const FeatureVector n = normalized_feature_error(e, s_desired);
  EXPECT_DOUBLE_EQ(n[kXg], 0.05);     // 1 mm over sqrt(a*) = 20 mm
  EXPECT_DOUBLE_EQ(n[kYg], 0.1);
  EXPECT_DOUBLE_EQ(n[kAlpha], 0.1);   // radians as they are
  EXPECT_DOUBLE_EQ(n[kSqrtA], -0.2);
  EXPECT_DOUBLE_EQ(n[kPhi1], 0.25);   // |phi1*| < 1: over 1
  EXPECT_DOUBLE_EQ(n[kPhi2], 0.5);    // over |phi2*| = 4
  // No target size yet: lengths stay in metres.
  EXPECT_DOUBLE_EQ(normalized_feature_error(e, FeatureVector::Zero())[kXg], 0.001);
}

}  // namespace
}  // namespace usvs::servo
