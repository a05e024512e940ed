#include "servo/floor_to_int.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace usvs::servo {
namespace {

TEST(FloorToInt, IsTheFloorAtIntegersTheirNeighboursAndZeroes) {
  for (int n = -1000; n <= 1000; ++n) {
    const double d = n;
    const float f = static_cast<float>(n);
    EXPECT_EQ(floor_to_int(d), n);
    EXPECT_EQ(floor_to_int(f), n);
    EXPECT_EQ(floor_to_int(std::nextafter(d, -1e9)), n - 1) << n;
    EXPECT_EQ(floor_to_int(std::nextafter(d, 1e9)), n) << n;
    EXPECT_EQ(floor_to_int(std::nextafter(f, -1e9f)), n - 1) << n;
    EXPECT_EQ(floor_to_int(std::nextafter(f, 1e9f)), n) << n;
  }
  EXPECT_EQ(floor_to_int(-0.0), 0);
  EXPECT_EQ(floor_to_int(-0.0f), 0);
  EXPECT_EQ(floor_to_int(-1e-300), -1);
  EXPECT_EQ(floor_to_int(-std::numeric_limits<float>::denorm_min()), -1);
  EXPECT_EQ(floor_to_int(2147483000.5), 2147483000);
  EXPECT_EQ(floor_to_int(-2147483000.5), -2147483001);
}

TEST(FloorToInt, AgreesWithStdFloorOnRandomValuesOfEveryScale) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-20, 30), sign(-1, 1);
  for (int i = 0; i < 200000; ++i) {
    const double x = (sign(rng) < 0 ? -1 : 1) * std::exp2(exponent(rng));
    const float xf = static_cast<float>(x);
    ASSERT_EQ(floor_to_int(x), static_cast<int>(std::floor(x))) << x;
    ASSERT_EQ(floor_to_int(xf), static_cast<int>(std::floor(xf))) << xf;
  }
}

}  // namespace
}  // namespace usvs::servo
