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

// The field-of-view edge test on hand-made contours (the default linear probe: x in +-4 cm):
// every found point is checked, and a gap of lost rays is bridged by the radius linear in angle
// between the found rays either side, around the ring's seam too.
TEST(BmodeSensing, AContourReachesTheViewsEdgeWhereItOrItsBridgedGapsDo) {
  const sim::ProbeGeometry probe;
  const BmodeSensing sensing(BmodeSensingSettings{}, probe, 1);
  const servo::PolarRays rays(8);  // ray 0 along +x (the image's right edge), ray 4 along -x
  const double margin = 6e-4;
  const auto contour = [&](const std::vector<double>& radius) {  // radius <= 0: a lost ray
    servo::PolarContour c;
    c.centre = Eigen::Vector2d(0.02, 0.05);
    c.samples.resize(8);
    for (int k = 0; k < 8; ++k)
      if (radius[k] > 0) c.samples[k].valid = true, c.samples[k].point = c.centre + radius[k] * rays.direction(k);
    return c;
  };
  EXPECT_FALSE(sensing.reaches_view_edge(contour({0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01}), rays, margin));
  // A found point 0.3 mm from the right edge (x = 39.7 mm): within the 0.6 mm margin.
  EXPECT_TRUE(sensing.reaches_view_edge(contour({0.0197, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01}), rays, margin));
  EXPECT_FALSE(sensing.reaches_view_edge(contour({0.0190, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01}), rays, margin));
  // Ray 0 lost between rays 7 and 1 at 25 mm (across the ring's seam): those two end at x = 38 mm,
  // clear of the edge, but the bridge puts ray 0 at 25 mm along +x, x = 45 mm, beyond it.
  EXPECT_TRUE(sensing.reaches_view_edge(contour({0, 0.025, 0.01, 0.01, 0.01, 0.01, 0.01, 0.025}), rays, margin));
  EXPECT_FALSE(sensing.reaches_view_edge(contour({0.01, 0.025, 0.01, 0.01, 0.01, 0.01, 0.01, 0.025}), rays, margin));
  // The same gap with 10 mm either side stays clear (the lost ray's own radius is unknown).
  EXPECT_FALSE(sensing.reaches_view_edge(contour({0, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01}), rays, margin));
  // One found ray: the ring at its radius; none found: nothing to judge.
  EXPECT_FALSE(sensing.reaches_view_edge(contour({0, 0, 0, 0, 0.01, 0, 0, 0}), rays, margin));
  EXPECT_TRUE(sensing.reaches_view_edge(contour({0, 0, 0, 0, 0.0199, 0, 0, 0}), rays, margin));
  EXPECT_FALSE(sensing.reaches_view_edge(contour({0, 0, 0, 0, 0, 0, 0, 0}), rays, margin));
}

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
