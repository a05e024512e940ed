#include "sim/imaging/scatterer_field.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace usvs::sim {
namespace {

ScattererField field_of(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  return ScattererField(seed, rng);
}

float real_at(const ScattererField& field, float x, float y, float z) {
  float re, im;
  field.sample(&x, &y, &z, 1, &re, &im);
  return re;
}

// Between two lattice points along an axis the field is the straight line between their values;
// on a face of a cell, bilinear (the trilinear interpolation's restriction).
TEST(ScattererField, TrilinearBetweenLatticePoints) {
  const ScattererField field = field_of(7);
  for (const float t : {0.25f, 0.5f, 0.875f}) {
    const float a = real_at(field, 3, -2, 5), b = real_at(field, 4, -2, 5);
    EXPECT_NEAR(real_at(field, 3 + t, -2, 5), (1 - t) * a + t * b, 1e-6);
    const float c = real_at(field, 3, -1, 5), d = real_at(field, 4, -1, 5);
    EXPECT_NEAR(real_at(field, 3 + t, -2 + t, 5), (1 - t) * ((1 - t) * a + t * b) + t * ((1 - t) * c + t * d), 1e-6);
  }
}

// The lattice values are standard normal parts, the same for the same seed, independent of the
// batch a point is sampled in, and another seed gives another field.
TEST(ScattererField, LatticeValuesAreStandardNormalAndSeeded) {
  const ScattererField field = field_of(11), same = field_of(11), other = field_of(12);
  constexpr int kPoints = ScattererField::kBatch;
  double sum = 0, sum_sq = 0, sum_im_sq = 0, agree_other = 0;
  int n = 0;
  for (int row = 0; row < 200; ++row) {
    float x[kPoints], y[kPoints], z[kPoints], re[kPoints], im[kPoints], re2[kPoints], im2[kPoints];
    for (int t = 0; t < kPoints; ++t) x[t] = static_cast<float>(t - 32), y[t] = static_cast<float>(row), z[t] = -7;
    field.sample(x, y, z, kPoints, re, im);
    same.sample(x, y, z, kPoints, re2, im2);
    for (int t = 0; t < kPoints; ++t) {
      ASSERT_EQ(re[t], re2[t]);
      ASSERT_EQ(im[t], im2[t]);
      EXPECT_EQ(re[t], real_at(field, x[t], y[t], z[t]));
      sum += re[t], sum_sq += double(re[t]) * re[t], sum_im_sq += double(im[t]) * im[t], ++n;
      agree_other += re[t] == real_at(other, x[t], y[t], z[t]);
    }
  }
  // 12,800 lattice points drawing from 8192 table values: mean within ~3 standard errors.
  EXPECT_NEAR(sum / n, 0, 0.05);
  EXPECT_NEAR(sum_sq / n, 1, 0.08);
  EXPECT_NEAR(sum_im_sq / n, 1, 0.08);
  EXPECT_LT(agree_other / n, 0.01);
}

}  // namespace
}  // namespace usvs::sim
