#include "sim/imaging/section_components.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace usvs::sim {
namespace {

// A counter-clockwise circle of radius r around c (probe frame), as one component on face `face`.
void add_circle(PlaneSection& section, const Eigen::Vector2d& c, double r, int face) {
  servo::Contour contour;
  for (int k = 0; k < 64; ++k) {
    const double t = 2 * std::numbers::pi * k / 64;
    contour.points.push_back(c + r * Eigen::Vector2d(std::cos(t), std::sin(t)));
    contour.normals.push_back(Eigen::Vector3d(std::cos(t), std::sin(t), 0));
  }
  section.contours.push_back(contour);
  section.faces.push_back(std::vector<int>(64, face));
}

const ProbeGeometry kProbe{.width = 0.08, .depth = 0.12};

TEST(SectionComponents, TheImageShowsTheComponentsThatMeetTheView) {
  PlaneSection section;
  add_circle(section, {0, 0.06}, 0.01, 0);    // inside
  add_circle(section, {0.045, 0.06}, 0.01, 1);  // across the right edge
  add_circle(section, {0.2, 0.06}, 0.01, 2);    // 16 cm to the side: not in the image
  add_circle(section, {0, -0.03}, 0.01, 3);     // above the transducer face
  add_circle(section, {0, 0.06}, 0.5, 4);       // around the whole view: every pixel is inside
  const PlaneSection shown = components_in_view(section, kProbe);
  ASSERT_EQ(shown.contours.size(), 3u);
  EXPECT_EQ(shown.faces[0][0], 0);
  EXPECT_EQ(shown.faces[1][0], 1);
  EXPECT_EQ(shown.faces[2][0], 4);
  EXPECT_FALSE(contour_meets_view(section.contours[2], kProbe));
}

TEST(SectionComponents, CentresAreTheCentresOfArea) {
  PlaneSection section;
  add_circle(section, {0.01, 0.05}, 0.004, 0);
  add_circle(section, {-0.02, 0.03}, 0.002, 1);
  const std::vector<Eigen::Vector2d> centres = component_centres(section.contours);
  ASSERT_EQ(centres.size(), 2u);
  EXPECT_NEAR((centres[0] - Eigen::Vector2d(0.01, 0.05)).norm(), 0, 1e-12);
  EXPECT_NEAR((centres[1] - Eigen::Vector2d(-0.02, 0.03)).norm(), 0, 1e-12);
}

TEST(SectionComponents, ATrackerKeepsTheComponentNearestThePreviousOne) {
  PlaneSection section;
  add_circle(section, {-0.02, 0.05}, 0.005, 0);
  add_circle(section, {0.02, 0.05}, 0.008, 1);
  add_circle(section, {0.0, 0.09}, 0.004, 2);
  const PlaneSection kept = nearest_components(section, {{0.018, 0.052}});
  ASSERT_EQ(kept.contours.size(), 1u);
  EXPECT_EQ(kept.faces[0][0], 1);
  // Two followed components keep two; nothing followed keeps everything.
  EXPECT_EQ(nearest_components(section, {{-0.019, 0.05}, {0.001, 0.088}}).contours.size(), 2u);
  EXPECT_EQ(nearest_components(section, {}).contours.size(), 3u);
  // Two followed components nearest one contour (they merged) keep it once.
  EXPECT_EQ(nearest_components(section, {{0.019, 0.05}, {0.021, 0.05}}).contours.size(), 1u);
}

}  // namespace
}  // namespace usvs::sim
