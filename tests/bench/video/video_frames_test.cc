#include "bench/video/video_frames.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "sim/imaging/imager.h"

namespace usvs::bench {
namespace {

using sim::PixelRect;
using sim::Rgb;
using sim::RgbImage;

bool inside(const PixelRect& inner, const PixelRect& outer) {
  return inner.x >= outer.x && inner.y >= outer.y && inner.right() <= outer.right() && inner.bottom() <= outer.bottom();
}

bool overlap(const PixelRect& a, const PixelRect& b) {
  return a.x < b.right() && b.x < a.right() && a.y < b.bottom() && b.y < a.bottom();
}

// A counter-clockwise square of side `side` centred on (cx, cy), image-plane metres.
servo::Contour square(double cx, double cy, double side, int points_per_side = 10) {
  servo::Contour c;
  const double h = 0.5 * side;
  const Eigen::Vector2d corners[4] = {{cx - h, cy - h}, {cx + h, cy - h}, {cx + h, cy + h}, {cx - h, cy + h}};
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < points_per_side; ++i)
      c.points.push_back(corners[k] + (corners[(k + 1) % 4] - corners[k]) * i / points_per_side);
  c.normals.assign(c.points.size(), Eigen::Vector3d::UnitX());
  return c;
}

Rgb pixel_at(const RgbImage& frame, const Eigen::Vector2d& p) {
  return frame.at(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

TEST(VideoFrames, LayoutTilesTheFrame) {
  const sim::ProbeGeometry probe;  // 8 x 12 cm
  for (const auto& [w, h] : {std::pair{1280, 720}, std::pair{320, 180}, std::pair{640, 480}, std::pair{160, 120}}) {
    const FrameLayout L = frame_layout(w, h, probe);
    const PixelRect frame{0, 0, w, h};
    EXPECT_TRUE(inside(L.view, frame));
    EXPECT_TRUE(inside(L.ultrasound_panel, frame));
    EXPECT_TRUE(inside(L.chart, frame));
    EXPECT_TRUE(inside(L.ultrasound_image, L.ultrasound_panel)) << w << "x" << h;
    EXPECT_FALSE(overlap(L.view, L.ultrasound_panel));
    EXPECT_FALSE(overlap(L.view, L.chart));
    EXPECT_FALSE(overlap(L.ultrasound_panel, L.chart));
    EXPECT_EQ(L.view.width + L.ultrasound_panel.width, w);
    EXPECT_EQ(L.view.height + L.chart.height, h);
    EXPECT_EQ(L.chart.width, w);
    // The image keeps the field of view's aspect ratio.
    EXPECT_NEAR(static_cast<double>(L.ultrasound_image.width) / L.ultrasound_image.height, probe.width / probe.depth,
                2.0 / L.ultrasound_image.height);
    EXPECT_GT(L.view.width, w / 2);
  }
  // Several planes: one column each, side by side in the panel, each image inside its column and
  // of the field of view's aspect; the 3-D view keeps more than half the width.
  for (int planes : {2, 3})
    for (const auto& [w, h] : {std::pair{1280, 720}, std::pair{640, 360}, std::pair{160, 120}}) {
      const FrameLayout L = frame_layout(w, h, probe, planes);
      ASSERT_EQ(static_cast<int>(L.plane_images.size()), planes);
      ASSERT_EQ(static_cast<int>(L.plane_panels.size()), planes);
      EXPECT_EQ(L.view.width + L.ultrasound_panel.width, w);
      EXPECT_GT(L.view.width, w / 2) << planes << " planes, " << w << "x" << h;
      for (int k = 0; k < planes; ++k) {
        EXPECT_TRUE(inside(L.plane_panels[k], L.ultrasound_panel)) << k;
        EXPECT_TRUE(inside(L.plane_images[k], L.plane_panels[k])) << k << ": " << w << "x" << h;
        if (k > 0) EXPECT_FALSE(overlap(L.plane_panels[k - 1], L.plane_panels[k]));
        EXPECT_EQ(L.plane_images[k].width, L.plane_images[0].width);
        EXPECT_NEAR(static_cast<double>(L.plane_images[k].width) / L.plane_images[k].height, probe.width / probe.depth,
                    2.0 / L.plane_images[k].height);
      }
      const FrameLayout first = plane_layout(L, 0);
      EXPECT_EQ(first.ultrasound_image.x, L.ultrasound_image.x);
    }
  EXPECT_THROW(frame_layout(100, 100, probe), std::invalid_argument);
  const FrameLayout hd = frame_layout(1280, 720, probe);
  EXPECT_EQ(hd.text_scale, 2);
  EXPECT_EQ(hd.line_thickness, 2);
}

TEST(VideoFrames, ImagePlaneMapsOntoTheUltrasoundImage) {
  const sim::ProbeGeometry probe;
  const FrameLayout L = frame_layout(640, 360, probe);
  const PixelRect& r = L.ultrasound_image;
  const Eigen::Vector2d top_left = image_plane_to_pixel(L, probe, {-0.5 * probe.width, 0});
  const Eigen::Vector2d bottom_right = image_plane_to_pixel(L, probe, {0.5 * probe.width, probe.depth});
  EXPECT_DOUBLE_EQ(top_left.x(), r.x - 0.5);
  EXPECT_DOUBLE_EQ(top_left.y(), r.y - 0.5);
  EXPECT_DOUBLE_EQ(bottom_right.x(), r.right() - 0.5);
  EXPECT_DOUBLE_EQ(bottom_right.y(), r.bottom() - 0.5);
}

TEST(VideoFrames, UltrasoundPanelShowsSectionAndContours) {
  const sim::ProbeGeometry probe;
  const FrameLayout L = frame_layout(640, 360, probe);
  const servo::Section current = {square(0.0, 0.05, 0.03)};
  const servo::Section desired = {square(0.01, 0.06, 0.03)};
  RgbImage frame(640, 360);
  draw_ultrasound_panel(frame, L, probe, sim::rasterize(current, probe), current, desired);
  for (const Eigen::Vector2d& p : current[0].points) {
    EXPECT_EQ(pixel_at(frame, image_plane_to_pixel(L, probe, p)), kCurrentContourColor);
  }
  int red = 0;
  for (const Eigen::Vector2d& p : desired[0].points) {
    // Away from the current square (which is drawn over the desired one).
    const bool near_current = std::abs(p.x() - 0.0) < 0.0155 + 0.001 && std::abs(p.y() - 0.05) < 0.0155 + 0.001;
    if (near_current) continue;
    EXPECT_EQ(pixel_at(frame, image_plane_to_pixel(L, probe, p)), kDesiredContourColor);
    ++red;
  }
  EXPECT_GT(red, 10);
  EXPECT_EQ(pixel_at(frame, image_plane_to_pixel(L, probe, {-0.01, 0.04})), kSectionFillColor);  // inside
  EXPECT_EQ(pixel_at(frame, image_plane_to_pixel(L, probe, {-0.03, 0.1})), kImageBackgroundColor);  // outside
}

TEST(VideoFrames, ContourLegendFitsTheUltrasoundPanelAtEverySize) {
  // At 960x540 the legend once ran past the frame's edge ("desirec").
  const sim::ProbeGeometry probe;
  for (const auto& [w, h] : {std::pair{640, 360}, {960, 540}, {1280, 720}, {1920, 1080}}) {
    const FrameLayout L = frame_layout(w, h, probe);
    RgbImage frame(w, h);
    const servo::Section section = {square(0.0, 0.05, 0.03)};
    draw_ultrasound_panel(frame, L, probe, sim::rasterize(section, probe), section, section);
    const PixelRect& panel = L.ultrasound_panel;
    const int top = L.ultrasound_image.bottom() + 1, bottom = std::min(h, panel.bottom());
    int rightmost_text = -1;
    for (int y = top; y < bottom; ++y)
      for (int x = panel.x; x < panel.right(); ++x)
        if (frame.at(x, y) == kTextColor) rightmost_text = std::max(rightmost_text, x);
    ASSERT_GE(rightmost_text, 0) << w << "x" << h << ": no legend drawn";
    EXPECT_LT(rightmost_text, panel.right() - 2) << w << "x" << h << ": the legend reaches the panel's edge";
  }
}

TEST(VideoFrames, ContoursOutsideTheFieldOfViewAreClippedToIt) {
  const sim::ProbeGeometry probe;
  const FrameLayout L = frame_layout(640, 360, probe);
  const servo::Section wide = {square(0.0, 0.05, 0.5)};  // far larger than the image
  RgbImage frame(640, 360);
  draw_ultrasound_panel(frame, L, probe, sim::rasterize(wide, probe), wide, {});
  for (int y = 0; y < 360; ++y) {
    for (int x = 0; x < 640; ++x) {
      if (!L.ultrasound_panel.contains(x, y)) {
        ASSERT_EQ(frame.at(x, y), (Rgb{0, 0, 0})) << x << "," << y;
      }
    }
  }
}

TEST(VideoFrames, ChartShowsThePastBrightTheFutureDimAndACursor) {
  std::vector<TraceRow> trace;
  for (int i = 0; i < 50; ++i) {
    TraceRow r;
    r.iteration = i;
    r.phase = i < 10 ? "move_away" : "servo";
    r.time = 0.04 * i;
    r.error.setConstant(std::exp(-0.1 * i));
    r.error[servo::kYg] = -2 * std::exp(-0.1 * i);  // normalized by its own maximum
    trace.push_back(r);
  }
  const FrameLayout L = frame_layout(640, 360, sim::ProbeGeometry{});
  servo::FeatureMask features;
  features.set(servo::kXg).set(servo::kYg);
  const FeatureErrorChart chart(trace, features, L, servo::FeatureSet{});
  EXPECT_DOUBLE_EQ(chart.scale(servo::kXg), 1.0);
  EXPECT_DOUBLE_EQ(chart.scale(servo::kYg), 2.0);
  RgbImage frame(640, 360);
  chart.draw(frame, 30);
  const int cursor = chart.cursor_x(30);
  EXPECT_GT(cursor, chart.cursor_x(29));
  EXPECT_EQ(frame.at(cursor, L.chart.y + L.chart.height / 2), (Rgb{255, 255, 255}));
  // xg at row 5 (normalized 0.61) is drawn in its colour; at row 45 dimmed.
  EXPECT_EQ(pixel_at(frame, chart.point(servo::kXg, 5)), feature_color(servo::kXg));
  const Rgb later = pixel_at(frame, chart.point(servo::kXg, 45));
  EXPECT_NE(later, feature_color(servo::kXg));
  EXPECT_LT(later.r + later.g + later.b, feature_color(servo::kXg).r + feature_color(servo::kXg).g + feature_color(servo::kXg).b);
  // yg starts at -1 after normalization: the bottom of the plot.
  EXPECT_GT(chart.point(servo::kYg, 0).y(), chart.point(servo::kXg, 0).y());
  EXPECT_THROW(FeatureErrorChart({}, features, L, servo::FeatureSet{}), std::invalid_argument);
}

// A further plane's errors are drawn too, normalized by their own largest magnitude, paler than
// the probe plane's: with the probe plane's errors at 0 and plane 2's constant, plane 2's xg runs
// along the top of the plot in its own colour.
TEST(VideoFrames, ChartDrawsEveryPlanesErrors) {
  std::vector<TraceRow> trace;
  for (int i = 0; i < 40; ++i) {
    TraceRow r;
    r.iteration = i;
    r.phase = "servo";
    r.time = 0.04 * i;
    r.error.setZero();
    r.plane_errors.push_back(servo::FeatureVector::Constant(0.5));
    r.plane_errors.back()[servo::kYg] = -0.25 * std::exp(-0.1 * i);
    trace.push_back(r);
  }
  const FrameLayout L = frame_layout(640, 360, sim::ProbeGeometry{});
  servo::FeatureMask features;
  features.set(servo::kXg).set(servo::kYg);
  const FeatureErrorChart chart(trace, features, L, servo::FeatureSet{});
  RgbImage frame(640, 360);
  chart.draw(frame, 39);
  const Rgb pale = FeatureErrorChart::curve_color(servo::kXg, 2);
  EXPECT_NE(pale, feature_color(servo::kXg));
  EXPECT_EQ(pixel_at(frame, chart.point(servo::kXg, 20, 2)), pale);
  EXPECT_LT(chart.point(servo::kXg, 20, 2).y(), chart.point(servo::kXg, 20).y());  // 1 above 0
  // Each normalized by its own maximum: plane 2's xg at +1 and its yg's start at -1, symmetric
  // about the probe plane's 0 (by the probe plane's maximum, 1 here, they would sit at +0.5 and -0.25).
  EXPECT_NEAR(chart.point(servo::kXg, 20, 2).y() + chart.point(servo::kYg, 0, 2).y(), 2 * chart.point(servo::kXg, 20).y(), 1e-9);
  EXPECT_THROW(chart.point(servo::kXg, 20, 3), std::out_of_range);
  // yg of plane 2 starts at -1 (its own maximum) and decays towards 0.
  EXPECT_GT(chart.point(servo::kYg, 0, 2).y(), chart.point(servo::kYg, 39, 2).y());
  EXPECT_EQ(pixel_at(frame, chart.point(servo::kYg, 0, 2)), FeatureErrorChart::curve_color(servo::kYg, 2));
}

TEST(VideoFrames, CaptionIsDrawnOnTheView) {
  const FrameLayout L = frame_layout(640, 360, sim::ProbeGeometry{});
  RgbImage frame(640, 360, {100, 100, 100});
  draw_caption(frame, L, {"t = 1.00 s", "iteration 25"});
  int text = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 100; ++x) text += frame.at(x, y) == kTextColor;
  EXPECT_GT(text, 30);
  EXPECT_EQ(frame.at(600, 300), (Rgb{100, 100, 100}));
}

}  // namespace
}  // namespace usvs::bench
