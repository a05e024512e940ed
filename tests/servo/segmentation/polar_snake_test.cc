#include "servo/segmentation/polar_snake.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace usvs::servo {
namespace {

// An ellipse of semi-axes (a, b) centred at c, echogenic (unit intensity blurred by a Gaussian
// edge of width sigma, as speckle's mean intensity is the tissue map blurred by the PSF; with
// multiplicative Rayleigh speckle of the given strength on its amplitude) in an anechoic
// medium, log-compressed as the snake's settings say: a clean, high-SNR B-mode stand-in.
struct Ellipse {
  double a, b;
  Eigen::Vector2d c;
  // The boundary's radius along direction u from the centre.
  double radius(const Eigen::Vector2d& u) const {
    return 1 / std::sqrt(u.x() * u.x() / (a * a) + u.y() * u.y() / (b * b));
  }
};

// The default probe's pixel grid (0.3 mm pixels, 8 cm x 12 cm), every pixel black.
GrayImage blank_image() {
  GrayImage im;
  im.pixel_size = 3e-4;
  im.x0 = -0.04;
  im.y0 = 0;
  im.pixels.setZero(400, 267);
  return im;
}

GrayImage draw(const Ellipse& e, double sigma, double speckle, unsigned seed, const PolarSnakeSettings& s) {
  GrayImage im = blank_image();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(1e-9, 1.0);
  for (int r = 0; r < im.rows(); ++r)
    for (int col = 0; col < im.cols(); ++col) {
      const Eigen::Vector2d p(im.x0 + (col + 0.5) * im.pixel_size, im.y0 + (r + 0.5) * im.pixel_size);
      const Eigen::Vector2d d = p - e.c;
      const double rho = d.norm();
      const double signed_distance = rho - (rho > 0 ? e.radius(d / rho) : 0);  // radial, > 0 outside
      double amp = std::sqrt(0.5 * std::erfc(signed_distance / (std::sqrt(2.0) * sigma)));
      // Rayleigh factor of unit RMS, blended with 1 by `speckle`.
      amp *= (1 - speckle) + speckle * std::sqrt(-std::log(uniform(rng)));
      const double level = amp > 0 ? 255 * (20 * std::log10(amp) - (s.max_db - s.dynamic_range_db)) / s.dynamic_range_db : 0;
      im.pixels(r, col) = static_cast<std::uint8_t>(std::clamp(level, 0.0, 255.0));
    }
  return im;
}

// The largest radial distance of the valid samples from the true ellipse [m].
double worst_error(const SnakeResult& res, const Ellipse& e) {
  double worst = 0;
  for (const PolarSample& p : res.contour.samples) {
    if (!p.valid) continue;
    const Eigen::Vector2d d = p.point - e.c;
    worst = std::max(worst, std::abs(d.norm() - e.radius(d.normalized())));
  }
  return worst;
}

TEST(PolarSnake, FindsACleanContourWithinAPixelFromASeedPoint) {
  const PolarSnakeSettings s;
  const PolarRays rays(360);
  const Ellipse e{0.02, 0.012, {0.003, 0.06}};
  const GrayImage im = draw(e, 4e-4, 0.3, 1, s);
  const SnakeResult res = fit_polar_snake(im, rays, e.c + Eigen::Vector2d(0.002, -0.001), {}, s);
  EXPECT_EQ(res.status, SnakeStatus::ok);
  EXPECT_EQ(res.lost_rays, 0);
  EXPECT_LT(worst_error(res, e), im.pixel_size);
  EXPECT_NEAR(res.area, std::numbers::pi * e.a * e.b, 0.02 * std::numbers::pi * e.a * e.b);
  EXPECT_GE(res.iterations, 2);
}

TEST(PolarSnake, FollowsTheContourFromThePreviousFrame) {
  const PolarSnakeSettings s;
  const PolarRays rays(360);
  const Ellipse e{0.02, 0.012, {0.003, 0.06}};
  const SnakeResult first = fit_polar_snake(draw(e, 4e-4, 0.3, 1, s), rays, e.c, {}, s);
  // The object moved by 0.6 mm and 0.4 mm, the image has new noise.
  Ellipse moved = e;
  moved.c += Eigen::Vector2d(6e-4, -4e-4);
  const GrayImage im = draw(moved, 4e-4, 0.3, 2, s);
  const Eigen::Vector2d centre = e.c + Eigen::Vector2d(1e-4, 0);
  const SnakeResult next = fit_polar_snake(im, rays, centre, radii_from(first.contour, rays, centre), s);
  EXPECT_EQ(next.status, SnakeStatus::ok);
  EXPECT_LT(worst_error(next, moved), im.pixel_size);
}

TEST(PolarSnake, ReportsALostContour) {
  const PolarSnakeSettings s;
  const PolarRays rays(180);
  // Nothing in the image: no edge anywhere.
  GrayImage dark;
  dark.pixels.setZero(400, 267);
  dark.x0 = -0.04;
  EXPECT_EQ(fit_polar_snake(dark, rays, {0, 0.06}, std::vector<double>(180, 0.01), s).status, SnakeStatus::lost);
  // The object is far inside the band searched: its rays find no edge.
  const Ellipse small{0.004, 0.004, {0, 0.06}};
  const SnakeResult res = fit_polar_snake(draw(small, 4e-4, 0.3, 3, s), rays, small.c, std::vector<double>(180, 0.012), s);
  EXPECT_EQ(res.status, SnakeStatus::lost);
}

TEST(PolarSnake, ReportsACollapseAndALeak) {
  PolarSnakeSettings s;
  const PolarRays rays(180);
  // The object is 8 mm where the previous contour said 10: the band follows it in, area -36 %.
  const Ellipse shrunk{0.008, 0.008, {0, 0.06}};
  const SnakeResult in = fit_polar_snake(draw(shrunk, 4e-4, 0.3, 4, s), rays, shrunk.c, std::vector<double>(180, 0.01), s);
  EXPECT_EQ(in.status, SnakeStatus::collapsed);
  EXPECT_LT(worst_error(in, shrunk), 3e-4);
  // 12.5 mm where it was 10: +56 %.
  const Ellipse grown{0.0125, 0.0125, {0, 0.06}};
  const SnakeResult out = fit_polar_snake(draw(grown, 4e-4, 0.3, 5, s), rays, grown.c, std::vector<double>(180, 0.01), s);
  EXPECT_EQ(out.status, SnakeStatus::leaked);
}

// Fully developed speckle (speckle = 1: exponential intensity about the blurred tissue map, every
// pixel independent) on a 12 mm disc, the likelihood locator told the edge's blur sigma (the snake
// adds its bilinear sampling's, variance h^2 / 6). Its rays must be steadier about their mean
// than the step contrast's (the box detector ignores how the speckle's mean falls through the
// blurred edge's tail), and within half a pixel of the edge on average; so must they with the
// specular line in its model (likelihood_line), on an edge that has none: the line's level must
// not take speckle for a line. The bias depends on the blur and the floor the locator is told
// (the display's black is read as an intensity, not censored); the servo does not see it, since
// s* comes from the same locator. Measured: step SD 0.174 mm, bias -0.084; likelihood SD 0.143 mm,
// bias -0.091; with the line SD 0.102 mm, bias -0.111 (its levels solved; the first version's
// 4 fixed-point steps gave 0.089 and -0.088).
TEST(PolarSnake, LikelihoodLocatorIsSteadierThanTheStepOnExponentialSpeckle) {
  const double sigma = 2.5e-4, pixel = 3e-4;
  PolarSnakeSettings step;
  PolarSnakeSettings likelihood = step;
  likelihood.edge_locator = EdgeLocator::likelihood;
  likelihood.axial_blur = likelihood.min_lateral_blur = sigma;
  likelihood.lateral_blur_per_depth = 0;
  PolarSnakeSettings with_line = likelihood;
  with_line.likelihood_line = true;
  const PolarSnakeSettings* locators[3] = {&step, &likelihood, &with_line};
  const PolarRays rays(360);
  const Ellipse e{0.012, 0.012, {0.003, 0.06}};
  double sum[3] = {0, 0, 0}, square[3] = {0, 0, 0};
  int count = 0;
  for (unsigned seed = 0; seed < 8; ++seed) {
    const GrayImage im = draw(e, sigma, 1.0, 40 + seed, step);
    ASSERT_DOUBLE_EQ(im.pixel_size, pixel);
    const std::vector<double> initial(rays.count(), 0.0125);
    for (int m = 0; m < 3; ++m) {
      const SnakeResult res = fit_polar_snake(im, rays, e.c, initial, *locators[m]);
      ASSERT_EQ(res.status, SnakeStatus::ok);
      for (int k = 0; k < rays.count(); ++k) {
        const double error = res.radius[k] - e.a;
        sum[m] += error, square[m] += error * error;
      }
    }
    count += rays.count();
  }
  double bias[3], sd[3];
  for (int m = 0; m < 3; ++m) bias[m] = sum[m] / count, sd[m] = std::sqrt(square[m] / count - bias[m] * bias[m]);
  std::printf("ray error on exponential speckle: step SD %.3f mm, bias %+.3f mm; likelihood SD %.3f mm, bias %+.3f mm; "
              "with the line SD %.3f mm, bias %+.3f mm\n",
              1e3 * sd[0], 1e3 * bias[0], 1e3 * sd[1], 1e3 * bias[1], 1e3 * sd[2], 1e3 * bias[2]);
  for (int m = 1; m < 3; ++m) {
    EXPECT_LT(sd[m], 0.9 * sd[0]) << "locator " << m;
    EXPECT_LT(std::abs(bias[m]), 0.5 * pixel) << "locator " << m;
  }
}

TEST(PolarSnake, RejectsInitialRadiiOfAnotherSize) {
  GrayImage im;
  im.pixels.setZero(10, 10);
  EXPECT_THROW(fit_polar_snake(im, PolarRays(36), {0, 0}, std::vector<double>(35, 0.01), {}), std::invalid_argument);
}

// Tissue in tissue: fully developed speckle (exponential intensity per pixel) of mean mu_in inside
// the ellipse and mu_out outside, the mean blurred across the edge by sigma, log-compressed as the
// snake's settings say.
GrayImage draw_in_tissue(const Ellipse& e, double mu_in, double mu_out, double sigma, unsigned seed,
                         const PolarSnakeSettings& s) {
  GrayImage im = blank_image();
  std::mt19937 rng(seed);
  std::exponential_distribution<double> speckle(1.0);
  for (int r = 0; r < im.rows(); ++r)
    for (int col = 0; col < im.cols(); ++col) {
      const Eigen::Vector2d p(im.x0 + (col + 0.5) * im.pixel_size, im.y0 + (r + 0.5) * im.pixel_size);
      const Eigen::Vector2d d = p - e.c;
      const double rho = d.norm();
      const double signed_distance = rho - (rho > 0 ? e.radius(d / rho) : 0);
      const double inside = 0.5 * std::erfc(signed_distance / (std::sqrt(2.0) * sigma));
      const double intensity = (mu_out + (mu_in - mu_out) * inside) * speckle(rng);
      const double level = 255 * (10 * std::log10(intensity) - (s.max_db - s.dynamic_range_db)) / s.dynamic_range_db;
      im.pixels(r, col) = static_cast<std::uint8_t>(std::clamp(level, 0.0, 255.0));
    }
  return im;
}

// The mean radial distance of the valid samples from the true ellipse [m].
double mean_error(const SnakeResult& res, const Ellipse& e) {
  double sum = 0;
  int count = 0;
  for (const PolarSample& p : res.contour.samples) {
    if (!p.valid) continue;
    const Eigen::Vector2d d = p.point - e.c;
    sum += std::abs(d.norm() - e.radius(d.normalized())), ++count;
  }
  return count ? sum / count : 1.0;
}

TEST(PolarSnake, LearnsTheRegionMeansOfASeed) {
  const PolarSnakeSettings s;
  const Ellipse e{0.02, 0.015, {0.0, 0.06}};
  const GrayImage im = draw_in_tissue(e, 1.0, 2.0, 4e-4, 3, s);
  // A user's seed: a point inside and a rough radius.
  const RegionMeans means = learn_region_means(im, e.c + Eigen::Vector2d(0.001, 0.001), 0.016, s);
  EXPECT_GT(means.inside_pixels, 1000);
  EXPECT_GT(means.outside_pixels, 1000);
  EXPECT_NEAR(means.inside, 1.0, 0.1);
  EXPECT_NEAR(means.outside, 2.0, 0.2);
}

// At 3 dB between two speckle populations (either sign), the threshold model, made for tissue in
// an anechoic medium, finds no edge; the likelihood ratio of the means learned from the seed does.
TEST(PolarSnake, LikelihoodRatioRegionSegmentsTissueInTissueAtThreeDecibels) {
  const PolarRays rays(180);
  const Ellipse e{0.018, 0.013, {0.002, 0.055}};
  for (const double outside : {2.0, 0.5}) {
    PolarSnakeSettings s;
    s.max_radius = 0.035;
    const GrayImage im = draw_in_tissue(e, 1.0, outside, 4e-4, 7, s);
    const Eigen::Vector2d seed = e.c + Eigen::Vector2d(-0.001, 0.0015);
    const SnakeResult threshold = fit_polar_snake(im, rays, seed, {}, s);
    const RegionMeans means = learn_region_means(im, seed, 0.015, s);
    s.region = RegionModel::likelihood_ratio;
    s.inside_intensity = means.inside;
    s.outside_intensity = means.outside;
    const SnakeResult ratio = fit_polar_snake(im, rays, seed, {}, s);
    EXPECT_LT(mean_error(ratio, e), 1e-3) << "outside " << outside;
    EXPECT_NEAR(ratio.area, std::numbers::pi * e.a * e.b, 0.15 * std::numbers::pi * e.a * e.b) << "outside " << outside;
    EXPECT_GT(std::abs(threshold.area - std::numbers::pi * e.a * e.b), 0.3 * std::numbers::pi * e.a * e.b)
        << "outside " << outside;
  }
}

// draw_in_tissue with an acoustic shadow: every pixel with x in [x0, x1] darkened 20 dB (a rib's
// shadow beside the organ, down the whole image).
GrayImage with_shadow(GrayImage im, double x0, double x1) {
  for (int col = 0; col < im.cols(); ++col) {
    const double x = im.x0 + (col + 0.5) * im.pixel_size;
    if (x < x0 || x > x1) continue;
    for (int r = 0; r < im.rows(); ++r) im.pixels(r, col) = static_cast<std::uint8_t>(std::max(0, im.pixels(r, col) - 102));
  }
  return im;
}

TEST(PolarSnake, LikelihoodRatioHoldsBesideAShadowWithShadowDb) {
  // Fat (2x) around an organ (1x), and a shadow 1 mm outside the organ's left edge: the ratio
  // scores the shadow's darkness as organ, learns the outside's mean from a ring half in the
  // shadow, and the ring leaks into it; with shadow_db the shadow is neither population.
  const PolarRays rays(180);
  const Ellipse e{0.018, 0.013, {0.002, 0.055}};
  PolarSnakeSettings s;
  s.max_radius = 0.035;
  const GrayImage im = with_shadow(draw_in_tissue(e, 1.0, 2.0, 4e-4, 7, s), -0.035, -0.017);
  const Eigen::Vector2d seed = e.c + Eigen::Vector2d(-0.001, 0.0015);
  auto fit = [&](double shadow_db) {
    PolarSnakeSettings t = s;
    t.shadow_db = shadow_db;
    const RegionMeans means = learn_region_means(im, seed, 0.015, t);
    t.region = RegionModel::likelihood_ratio;
    t.inside_intensity = means.inside;
    t.outside_intensity = means.outside;
    return std::make_pair(means, fit_polar_snake(im, rays, seed, {}, t));
  };
  const auto [plain_means, plain] = fit(0);
  const auto [robust_means, robust] = fit(10);
  EXPECT_LT(plain_means.outside, 1.6);  // a third of the ring is shadow
  EXPECT_NEAR(robust_means.outside, 2.0, 0.2);
  EXPECT_NEAR(robust_means.inside, 1.0, 0.1);
  const double area = std::numbers::pi * e.a * e.b;
  EXPECT_GT(std::abs(plain.area - area), 0.15 * area);
  EXPECT_NEAR(robust.area, area, 0.1 * area);
  EXPECT_LT(mean_error(robust, e), 1e-3);
}

TEST(PolarSnake, LikelihoodRatioNeedsTwoDifferentMeans) {
  PolarSnakeSettings s;
  s.region = RegionModel::likelihood_ratio;
  s.inside_intensity = s.outside_intensity = 1;
  GrayImage im;
  im.pixels.setZero(10, 10);
  EXPECT_THROW(fit_polar_snake(im, PolarRays(36), {0, 0}, {}, s), std::invalid_argument);
}

}  // namespace
}  // namespace usvs::servo
