#include "sim/imaging/contour_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace usvs::sim {
namespace {

servo::PolarContour circle(int n) {
  servo::PolarContour p;
  p.samples.resize(n);
  for (int k = 0; k < n; ++k) {
    const double g = 2 * std::numbers::pi * k / n;
    p.samples[k].valid = true;
    p.samples[k].outward = {std::cos(g), std::sin(g)};
    p.samples[k].point = 0.02 * p.samples[k].outward;
  }
  return p;
}

TEST(ContourNoise, WhiteNoiseHasItsSigmaAlongTheNormal) {
  ContourNoise noise({.sigma = 3e-4}, 42, 360);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int frame = 0; frame < 50; ++frame) {
    servo::PolarContour p = circle(360);
    noise.apply(p);
    for (const auto& s : p.samples) {
      const double offset = s.point.norm() - 0.02;  // along the outward normal
      sum += offset, sum2 += offset * offset, ++n;
    }
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(sd, 3e-4, 0.03 * 3e-4);
  EXPECT_NEAR(mean, 0, 3 * 3e-4 / std::sqrt(n));
}

TEST(ContourNoise, JitterIsCorrelatedFromFrameToFrame) {
  ContourNoise noise({.jitter_sigma = 1e-4, .jitter_correlation = 0.9}, 7, 200);
  std::vector<double> previous(200, 0);
  double cross = 0, square = 0;
  for (int frame = 0; frame < 200; ++frame) {
    servo::PolarContour p = circle(200);
    noise.apply(p);
    for (int k = 0; k < 200; ++k) {
      const double j = p.samples[k].point.norm() - 0.02;
      if (frame > 0) cross += j * previous[k], square += previous[k] * previous[k];
      previous[k] = j;
    }
  }
  EXPECT_NEAR(cross / square, 0.9, 0.02);  // the lag-1 autocorrelation
}

TEST(ContourNoise, DropoutsAndDeterminism) {
  ContourNoise a({.sigma = 1e-4, .dropout = 0.1}, 9, 1000), b({.sigma = 1e-4, .dropout = 0.1}, 9, 1000);
  servo::PolarContour pa = circle(1000), pb = circle(1000);
  a.apply(pa);
  b.apply(pb);
  EXPECT_NEAR(pa.valid_count(), 900, 50);
  for (int k = 0; k < 1000; ++k) {
    EXPECT_EQ(pa.samples[k].valid, pb.samples[k].valid);
    EXPECT_EQ(pa.samples[k].point, pb.samples[k].point);  // same seed: bit for bit
  }
  ContourNoise off({}, 9, 1000);
  servo::PolarContour clean = circle(1000);
  off.apply(clean);
  EXPECT_EQ(clean.valid_count(), 1000);
  EXPECT_EQ(clean.samples[5].point, circle(1000).samples[5].point);
}

}  // namespace
}  // namespace usvs::sim
