#include "sim/imaging/imager.h"

#include <gtest/gtest.h>

#include <cmath>

#include "servo/features.h"
#include "servo/se3.h"
#include "sim/mesh/mesh_shapes.h"
#include "sim/imaging/slicer.h"

namespace usvs::sim {
namespace {

servo::Section slanted_ellipsoid_section() {
  static const SlicingMesh mesh(make_ellipsoid(0.01, 0.025, 0.04, 5), "ellipsoid");
  const MeshSlicer slicer(mesh);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = servo::rotation_from_vector(Eigen::Vector3d(0.3, 0.2, 0.4));
  // Object centre 6 cm deep, 3 mm lateral, in the probe frame.
  X.translation() = -X.linear() * Eigen::Vector3d(0.003, 0.06, 0.004);
  return slicer.slice(X).contours;
}

TEST(Imager, PixelMomentsConvergeToPolygonMomentsWithPixelSize) {
  const servo::Section section = slanted_ellipsoid_section();
  const servo::Features exact = servo::compute_features(servo::compute_moments(section));
  double worst_area_ratio = 0;
  for (double pixel : {1.2e-3, 6e-4, 3e-4, 1.5e-4}) {
    ProbeGeometry probe;
    probe.pixel_size = pixel;
    const servo::BinaryImage image = rasterize(section, probe);
    const servo::Features f = servo::compute_features(servo::moments_from_pixels(image));
    const double area_error = std::abs(f.s[servo::kSqrtA] - exact.s[servo::kSqrtA]);
    const double centroid_error = std::hypot(f.s[servo::kXg] - exact.s[servo::kXg], f.s[servo::kYg] - exact.s[servo::kYg]);
    // Errors bounded by a fixed fraction of the pixel size: they shrink with it (sampling makes
    // the decrease jagged rather than monotone, so each is held to the bound).
    EXPECT_LT(area_error, 0.05 * pixel) << pixel;
    EXPECT_LT(centroid_error, 0.05 * pixel) << pixel;
    worst_area_ratio = std::max(worst_area_ratio, area_error / pixel);
  }
  EXPECT_GT(worst_area_ratio, 0);  // the raster is not the polygon: some error must show
}

TEST(Imager, FieldOfViewClipsAndReports) {
  const servo::Section section = slanted_ellipsoid_section();
  ProbeGeometry probe;
  EXPECT_TRUE(section_in_view(section, probe));
  probe.depth = 0.065;  // cuts through the section
  EXPECT_FALSE(section_in_view(section, probe));
  const servo::BinaryImage clipped = rasterize(section, probe);
  EXPECT_EQ(clipped.pixels.rows(), std::lround(0.065 / probe.pixel_size));
  ProbeGeometry full;
  EXPECT_LT(clipped.pixels.cast<int>().sum(), rasterize(section, full).pixels.cast<int>().sum());
}

TEST(Imager, HoleIsLeftEmpty) {
  servo::Contour outer, hole;
  outer.points = {{-0.01, 0.02}, {0.01, 0.02}, {0.01, 0.04}, {-0.01, 0.04}};
  hole.points = {{-0.005, 0.025}, {-0.005, 0.035}, {0.005, 0.035}, {0.005, 0.025}};  // clockwise
  ProbeGeometry probe;
  probe.pixel_size = 1e-3;
  const servo::BinaryImage image = rasterize({outer, hole}, probe);
  EXPECT_EQ(image.pixels.cast<int>().sum(), 20 * 20 - 10 * 10);
}

}  // namespace
}  // namespace usvs::sim
