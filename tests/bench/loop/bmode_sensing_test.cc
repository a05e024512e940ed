#include "bench/loop/bmode_sensing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "servo/moments.h"
#include "servo/section.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::bench {
namespace {

// A sphere of radius 2 cm and the probe pose that cuts it 5 mm off its centre, 4 cm deep in the
// image: a disc of radius sqrt(20^2 - 5^2) = 19.4 mm.
struct SphereCut {
  sim::SlicingMesh sphere{sim::make_sphere(0.02, 5), "sphere"};
  sim::MeshSlicer slicer{sphere};
  Eigen::Isometry3d X_OS = Eigen::Isometry3d(Eigen::Translation3d(0, -0.04, 0.005));
  servo::Section section = slicer.slice(X_OS).contours;
  double area = std::numbers::pi * (0.02 * 0.02 - 0.005 * 0.005);
};

// A sphere of radius 2 cm cut 5 mm off its centre: a disc of radius sqrt(20^2 - 5^2) = 19.4 mm,
// 4 cm deep in the image. Seeded from the true outline, the snake must end near the truth, with
// either array.
class SnakeOnASphere : public ::testing::TestWithParam<sim::ProbeArray> {};

TEST_P(SnakeOnASphere, FindsItsSection) {
  const SphereCut cut;
  const sim::MeshSlicer& slicer = cut.slicer;
  const Eigen::Isometry3d& X_OS = cut.X_OS;
  const servo::Section& section = cut.section;
  sim::ProbeGeometry probe;
  ASSERT_FALSE(section.empty());
  BmodeSensingSettings settings;
  settings.image.array = GetParam();
  BmodeSensing sensing(settings, probe, 7);
  const servo::PolarRays rays(360);
  SnakeReport report;
  const servo::PolarContour contour = sensing.sense(slicer, X_OS, section, rays, std::nullopt, report);
  EXPECT_EQ(report.status, servo::SnakeStatus::ok);
  EXPECT_LT(report.lost_rays, 36);
  const double true_area = cut.area;
  const double area = servo::area_moments(servo::section_of(contour.polygon()))[0];
  EXPECT_NEAR(area, true_area, 0.08 * true_area);
}

INSTANTIATE_TEST_SUITE_P(BmodeSensing, SnakeOnASphere, ::testing::Values(sim::ProbeArray::linear, sim::ProbeArray::convex),
                         [](const auto& info) { return std::string(sim::probe_array_name(info.param)); });

// A sphere of radius 2 cm in fat (speckle 6 dB brighter than the sphere's), cut 5 mm off its
// centre. Seeded by a point and a rough radius, the likelihood-ratio snake must find the disc; the
// threshold region, made for an anechoic medium, cannot tell the two tissues apart.
TEST(BmodeSensing, ALikelihoodRatioSnakeFromAPointFindsAnOrganInTissue) {
  const SphereCut cut;
  const sim::MeshSlicer& slicer = cut.slicer;
  const Eigen::Isometry3d& X_OS = cut.X_OS;
  const servo::Section& section = cut.section;
  const double true_area = cut.area;
  sim::ProbeGeometry probe;
  BmodeSensingSettings settings;
  settings.image.medium = {2.0, 0.5, 1.38};
  settings.image.tgc_db_cm_mhz = 0.5;
  settings.seed = SnakeSeed::point;
  const servo::PolarRays rays(360);
  const auto area_found = [&](servo::RegionModel region, SnakeReport& report) {
    BmodeSensingSettings s = settings;
    s.snake.region = region;
    BmodeSensing sensing(s, probe, 7);
    const servo::PolarContour contour = sensing.sense(slicer, X_OS, section, rays, std::nullopt, report);
    return std::abs(servo::area_moments(servo::section_of(contour.polygon()))[0]);
  };
  SnakeReport ratio, threshold;
  EXPECT_NEAR(area_found(servo::RegionModel::likelihood_ratio, ratio), true_area, 0.1 * true_area);
  EXPECT_EQ(ratio.status, servo::SnakeStatus::ok);
  EXPECT_LT(ratio.lost_rays, 72);
  const double threshold_area = area_found(servo::RegionModel::threshold, threshold);
  EXPECT_TRUE(threshold.status != servo::SnakeStatus::ok || std::abs(threshold_area - true_area) > 0.3 * true_area)
      << threshold_area << " against " << true_area;
}

}  // namespace
}  // namespace usvs::bench
