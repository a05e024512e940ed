#include "servo/intensity/intensity_features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "servo/se3.h"

namespace usvs::servo {
namespace {

constexpr int kRows = 60, kCols = 80;
constexpr double kPixel = 5e-4;

// A smooth tissue intensity V(q) in the object frame: a blob over a ramp, changing over
// centimetres in every direction (a smoothed image's scale).
double tissue(const Eigen::Vector3d& q) {
  const Eigen::Vector3d c(0.004, 0.012, 0.001);
  return 80 + 900 * q.x() - 600 * q.z() + 100 * std::exp(-(q - c).squaredNorm() / (2 * 0.008 * 0.008));
}

// The image of the plane z = 0 of the probe at X_OS, sampled at the pixel centres.
IntensityField image_at(const Eigen::Isometry3d& X_OS) {
  IntensityField f;
  f.pixel_size = kPixel;
  f.x0 = -0.5 * kCols * kPixel, f.y0 = 0;
  f.values.resize(kRows, kCols);
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c)
      f.values(r, c) = static_cast<float>(
          tissue(X_OS * Eigen::Vector3d(f.x0 + (c + 0.5) * kPixel, f.y0 + (r + 0.5) * kPixel, 0)));
  return f;
}

TEST(IntensityFeatures, SmoothingKeepsALinearRampAwayFromTheBorder) {
  // A Gaussian of any width maps a linear function to itself (its first moment is zero).
  GrayImage image;
  image.pixels.resize(40, 50);
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 50; ++c) image.pixels(r, c) = static_cast<std::uint8_t>(20 + 2 * c + 3 * r);
  const IntensityField f = smoothed_intensity(image, 2.0);
  for (int r = 7; r < 33; ++r)
    for (int c = 7; c < 43; ++c) EXPECT_NEAR(f.values(r, c), 20 + 2 * c + 3 * r, 1e-3) << r << ", " << c;
  // A single bright pixel spreads into the Gaussian's weights, which sum to one.
  image.pixels.setZero();
  image.pixels(20, 25) = 200;
  const IntensityField spot = smoothed_intensity(image, 1.5);
  EXPECT_NEAR(spot.values.sum(), 200, 1e-3);
  EXPECT_NEAR(spot.values(20, 26) / spot.values(20, 25), std::exp(-0.5 / (1.5 * 1.5)), 1e-3);
}

TEST(IntensityFeatures, GridKeepsOnlyPixelsWhoseFootprintIsInView) {
  ViewMask view = ViewMask::Constant(kRows, kCols, true);
  view.block(20, 30, 5, 5).setConstant(false);  // a hole
  const IntensitySampling sampling{.blur_pixels = 1.0, .stride = 1};
  const IntensityGrid grid(view, sampling);
  const int reach = 3 + 1;  // 3 sigma and the gradient's neighbour
  ASSERT_GT(grid.size(), 0);
  for (int k = 0; k < grid.size(); ++k) {
    const int r = grid.pixels()[k] / kCols, c = grid.pixels()[k] % kCols;
    EXPECT_TRUE(view.block(r - reach, c - reach, 2 * reach + 1, 2 * reach + 1).all()) << r << ", " << c;
  }
  // Every pixel with its footprint in view is kept: the full frame minus the border and the
  // hole's grown square.
  const int grown = 5 + 2 * reach;
  EXPECT_EQ(grid.size(), (kRows - 2 * reach) * (kCols - 2 * reach) - grown * grown);
  // A stride keeps every other row and column of those.
  EXPECT_LT(IntensityGrid(view, {.blur_pixels = 1.0, .stride = 2}).size(), grid.size() / 3);
}

TEST(IntensityFeatures, InteractionMatchesFiniteDifferencesOfTheImage) {
  const Eigen::Isometry3d X = pose_from_vector((Vector6d() << 0.001, -0.002, 0.003, 0.1, -0.05, 0.2).finished());
  const double d = 2e-4;
  const IntensityGrid grid(ViewMask::Constant(kRows, kCols, true), {.blur_pixels = 0, .stride = 3});
  const Eigen::MatrixXd L = grid.interaction(image_at(X), image_at(X * Eigen::Translation3d(0, 0, -d)),
                                             image_at(X * Eigen::Translation3d(0, 0, d)), d);
  // Each column against the image's change under a small body twist: X exp(+-eps e_j).
  const double eps = 1e-5;
  for (int j = 0; j < 6; ++j) {
    const Vector6d e = Vector6d::Unit(j);
    const Eigen::VectorXd dI = (grid.intensities(image_at(X * twist_exp(e, eps))) -
                                grid.intensities(image_at(X * twist_exp(e, -eps)))) /
                               (2 * eps);
    const double scale = dI.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0) << j;
    // Central differences of a smooth field on a 0.5 mm grid: within a few per cent.
    EXPECT_LT((L.col(j) - dI).cwiseAbs().maxCoeff(), 0.03 * scale) << "column " << j;
  }
}

TEST(IntensityFeatures, RefusesImagesOfAnotherSize) {
  const IntensityGrid grid(ViewMask::Constant(kRows, kCols, true), {.blur_pixels = 0, .stride = 4});
  IntensityField small;
  small.values.resize(10, 10);
  EXPECT_THROW(grid.intensities(small), std::invalid_argument);
  const IntensityField f = image_at(Eigen::Isometry3d::Identity());
  EXPECT_THROW(grid.interaction(f, f, f, 0), std::invalid_argument);
}

}  // namespace
}  // namespace usvs::servo
