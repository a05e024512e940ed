#include "sim/render/edge_antialias.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace usvs::sim {
namespace {

TEST(EdgeAntialias, LeavesFlatRegionsAloneAndAStraightEdgeAlmostSo) {
  RgbImage image(32, 16, {40, 80, 120});
  for (int y = 0; y < 16; ++y)
    for (int x = 16; x < 32; ++x) image.set(x, y, {240, 230, 220});  // a vertical edge at x = 16
  const RgbImage before = image;
  antialias_edges(image);
  int changed = 0;
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 32; ++x) {
      const int delta = std::abs(image.at(x, y).r - before.at(x, y).r);
      // The pixels beside a straight edge stand a third out of their ring: a 2.5 % blend
      // (5 of the 200 levels of the step); everything else is untouched.
      if (x == 15 || x == 16) {
        EXPECT_LE(delta, 6) << x << "," << y;
      } else {
        EXPECT_EQ(delta, 0) << x << "," << y;
      }
      changed += delta > 0;
    }
  }
  EXPECT_GT(changed, 0);
}

TEST(EdgeAntialias, BlendsAnIsolatedPixelByThreeEighthsTowardsItsNeighbour) {
  // The sharpest sub-pixel feature: a white dot on black stands fully out of its ring, so it is
  // blended by the maximum 3/8 towards the black neighbour: 255 * 5/8 = 159.4.
  RgbImage image(9, 9, {0, 0, 0});
  image.set(4, 4, {255, 255, 255});
  antialias_edges(image);
  EXPECT_EQ(image.at(4, 4).r, 159);
  EXPECT_EQ(image.at(4, 4).g, 159);
  EXPECT_EQ(image.at(3, 4).r, 0);  // the dark neighbours keep their value: it is their ring that stands out,
  EXPECT_EQ(image.at(0, 0).r, 0);  // and the flat black away from it is untouched
}

TEST(EdgeAntialias, SoftensAStaircaseButNotBelowTheContrastThreshold) {
  // A diagonal staircase (the aliased edge of a slanted line): some pixels along it must take
  // values between the two sides.
  RgbImage stairs(24, 24, {20, 20, 20});
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x)
      if (x > 2 * y / 3) stairs.set(x, y, {220, 220, 220});
  antialias_edges(stairs);
  int intermediate = 0;
  for (int y = 1; y < 23; ++y)
    for (int x = 1; x < 23; ++x) intermediate += stairs.at(x, y).r > 20 && stairs.at(x, y).r < 220;
  EXPECT_GT(intermediate, 5);

  // The same staircase at a contrast of 8/255 (below 1/24 of full luminance) stays as it is.
  RgbImage faint(24, 24, {100, 100, 100});
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x)
      if (x > 2 * y / 3) faint.set(x, y, {108, 108, 108});
  const RgbImage before = faint;
  antialias_edges(faint);
  EXPECT_EQ(faint.pixels, before.pixels);
}

}  // namespace
}  // namespace usvs::sim
