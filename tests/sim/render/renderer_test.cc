#include "sim/render/renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

const std::string kScene = USVS_SOURCE_DIR "/scenes/arm.xml";

const ArmModel& arm() {
  static const ArmModel model(kScene, make_sphere(0.03, 3), ArmConfig{});
  return model;
}

[[maybe_unused]] CameraView on_object(double distance = 0.4) {
  CameraView view;
  view.lookat = arm().object_pose_world().translation();
  view.distance = distance;
  view.azimuth_deg = 150;
  view.elevation_deg = -20;
  return view;
}

// Unit vector from the camera towards the look-at point (MuJoCo's free camera).
Eigen::Vector3d forward(const CameraView& v) {
  const double az = v.azimuth_deg * M_PI / 180, el = v.elevation_deg * M_PI / 180;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

TEST(Renderer, FramedPointsFitTheFieldOfView) {
  const std::vector<Eigen::Vector3d> points = {{0.4, 0.1, 0.1}, {0.6, 0.1, 0.12}, {0.5, -0.05, 0.3}, {0.5, 0.2, 0.05}};
  const double fovy = 45, aspect = 16.0 / 9.0;
  const CameraView v = frame_points(points, fovy, aspect, 150, -20, 1.1, 0.01);
  EXPECT_NEAR(v.lookat.x(), 0.5, 1e-12);
  EXPECT_NEAR(v.lookat.z(), 0.175, 1e-12);
  const Eigen::Vector3d f = forward(v), eye = v.lookat - v.distance * f;
  const Eigen::Vector3d right = f.cross(Eigen::Vector3d::UnitZ()).normalized(), up = right.cross(f);
  const double tan_y = std::tan(0.5 * fovy * M_PI / 180), tan_x = aspect * tan_y;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d d = p - eye;
    const double depth = d.dot(f);
    ASSERT_GT(depth, 0);
    EXPECT_LT(std::abs(d.dot(right)) / depth, tan_x);
    EXPECT_LT(std::abs(d.dot(up)) / depth, tan_y);
  }
  // A lone point is framed at the minimum radius.
  const CameraView lone = frame_points({{1, 2, 3}}, fovy, aspect, 90, -30, 1.0, 0.2);
  EXPECT_NEAR(lone.distance, 0.2 / std::sin(0.5 * fovy * M_PI / 180), 1e-9);
  // Framing is tight: a wider margin moves the camera back.
  EXPECT_GT(frame_points(points, fovy, aspect, 150, -20, 1.5, 0.01).distance, 1.1 * v.distance);
}

TEST(Renderer, OverlayCountsItsGeoms) {
  SceneOverlay o;
  o.quads.resize(2);
  o.spheres.resize(1);
  const std::vector<Eigen::Vector3d> three = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
  o.polylines.resize(3);
  o.polylines[0].points = three;  // open: 2 segments
  o.polylines[1].points = three;  // closed: 3
  o.polylines[1].closed = true;
  o.polylines[2].points = {Eigen::Vector3d::Zero()};  // a point: none
  o.polylines[2].closed = true;
  EXPECT_EQ(o.geom_count(), 2 + 1 + 2 + 3);
}

#ifndef USVS_HAS_OSMESA
TEST(Renderer, WithoutOsmesaFailsWithAClearMessage) {
  EXPECT_FALSE(rendering_available());
  try {
    SceneRenderer renderer(arm(), 64, 48);
    FAIL() << "expected RenderUnavailable";
  } catch (const RenderUnavailable& e) {
    EXPECT_NE(std::string(e.what()).find("OSMesa"), std::string::npos) << e.what();
  }
}
#else

TEST(Renderer, AMovedObjectIsDrawnWhereItWasPut) {
  SceneRenderer renderer(arm(), 96, 64);
  const CameraView view = on_object(0.25);
  const RgbImage at_rest = renderer.render(arm().home_positions(), view);
  // 6 cm along world y (the sphere's radius is 3 cm): the view's centre is no longer the object.
  Eigen::Isometry3d moved = arm().object_pose_world();
  moved.translation().y() += 0.06;
  renderer.set_object_pose(moved);
  const RgbImage away = renderer.render(arm().home_positions(), view);
  EXPECT_NE(away.pixels, at_rest.pixels);
  const Rgb centre = away.at(48, 32);
  EXPECT_FALSE(centre.r > centre.g + 20 && centre.r >= centre.b) << "the object is still in the middle";
  // Back at its pose, the frame is the first one again.
  renderer.set_object_pose(arm().object_pose_world());
  EXPECT_EQ(renderer.render(arm().home_positions(), view).pixels, at_rest.pixels);
}

TEST(Renderer, DrawsTheObjectWhereTheCameraLooks) {
  ASSERT_TRUE(rendering_available());
  SceneRenderer renderer(arm(), 96, 64);
  EXPECT_EQ(renderer.width(), 96);
  EXPECT_EQ(renderer.height(), 64);
  EXPECT_GT(renderer.vertical_fov_deg(), 10);
  const RgbImage image = renderer.render(arm().home_positions(), on_object(0.25));
  ASSERT_EQ(image.width, 96);
  ASSERT_EQ(image.height, 64);
  // The object's material is red (0.85, 0.35, 0.3), purplish through the tank's blue water.
  const Rgb centre = image.at(48, 32);
  EXPECT_GT(centre.r, centre.g + 20) << int(centre.r) << " " << int(centre.g) << " " << int(centre.b);
  EXPECT_GE(centre.r, centre.b);
  // Not one flat colour.
  int distinct = 0;
  for (int x = 0; x < 96; x += 8) distinct += !(image.at(x, 5) == centre);
  EXPECT_GT(distinct, 6);
}

TEST(Renderer, OverlayGeomsAreDrawn) {
  SceneRenderer renderer(arm(), 64, 64, {.shadows = false, .reflections = false, .samples = 0});
  const CameraView view = on_object(0.3);
  SceneOverlay overlay;
  // An opaque blue sphere between the camera and the object hides the object.
  overlay.spheres.push_back({view.lookat - 0.1 * forward(view), 0.02, {0, 0, 1, 1}});
  const RgbImage image = renderer.render(arm().home_positions(), view, overlay);
  const Rgb c = image.at(32, 32);
  EXPECT_GT(c.b, c.r + 40) << int(c.r) << " " << int(c.g) << " " << int(c.b);
  // An opaque green quad across the view.
  SceneOverlay quad;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d f = forward(view);
  pose.linear().col(2) = -f;
  pose.linear().col(0) = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  pose.linear().col(1) = pose.linear().col(2).cross(pose.linear().col(0));
  pose.translation() = view.lookat - 0.05 * f;
  quad.quads.push_back({pose, -0.1, 0.1, -0.1, 0.1, {0, 1, 0, 1}});
  const Rgb g = renderer.render(arm().home_positions(), view, quad).at(32, 32);
  EXPECT_GT(g.g, g.r + 40) << int(g.r) << " " << int(g.g) << " " << int(g.b);
  // A magenta line across the view, in front of the tank, of the renderer's line width.
  SceneOverlay line;
  const Eigen::Vector3d side = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d mid = view.lookat - 0.2 * f;
  line.polylines.push_back({{mid - 0.2 * side, mid + 0.2 * side}, false, {1, 0, 1, 1}});
  auto magenta_rows = [&](double width) {
    SceneRenderer r(arm(), 64, 64, {.shadows = false, .reflections = false, .samples = 0, .line_width_px = width});
    const RgbImage image = r.render(arm().home_positions(), view, line);
    int n = 0;
    for (int y = 0; y < 64; ++y) {
      const Rgb l = image.at(32, y);
      n += l.r > l.g + 100 && l.b > l.g + 100;
    }
    return n;
  };
  const int thin = magenta_rows(3), wide = magenta_rows(12);
  EXPECT_GE(thin, 2);
  EXPECT_LE(thin, 4);
  EXPECT_GE(wide, 10);
  EXPECT_LE(wide, 14);
}

TEST(Renderer, IsDeterministicAndRenderersTakeTurns) {
  SceneRenderer a(arm(), 48, 32, {.samples = 0});
  SceneRenderer b(arm(), 32, 32, {.samples = 0});
  const Eigen::VectorXd q = arm().home_positions();
  const RgbImage first = a.render(q, on_object());
  const RgbImage other = b.render(q, on_object());
  EXPECT_EQ(other.width, 32);
  const RgbImage second = a.render(q, on_object());
  EXPECT_EQ(first.pixels, second.pixels);
  // Another arm configuration changes the picture.
  Eigen::VectorXd moved = q;
  moved[0] += 0.3;
  EXPECT_NE(a.render(moved, on_object(1.5)).pixels, a.render(q, on_object(1.5)).pixels);
}

TEST(Renderer, RejectsBadInput) {
  EXPECT_THROW(SceneRenderer(arm(), 8, 64), std::invalid_argument);
  SceneRenderer renderer(arm(), 32, 32, {.samples = 0});
  EXPECT_THROW(renderer.render(Eigen::VectorXd::Zero(5), on_object()), std::invalid_argument);
  CameraView bad = on_object();
  bad.distance = std::nan("");
  EXPECT_THROW(renderer.render(arm().home_positions(), bad), std::invalid_argument);
}

#endif

}  // namespace
}  // namespace usvs::sim
