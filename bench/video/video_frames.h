// The 2-D parts of a video frame, drawn straight into the RGB buffer: where each panel goes, the
// ultrasound panel (the section filled, its contour in green and the desired contour in red, as
// in the paper's figures), the strip chart of the normalized feature errors with a cursor, and
// the caption. Frame layout (W x H):
//
//   +------------------------------------+--------------+
//   | 3-D view (MuJoCo)     caption      |  ultrasound  |
//   |                                    |  image panel |
//   +------------------------------------+--------------+
//   | strip chart: e_k / max|e_k| over time, cursor at the current row    |
//   +-------------------------------------------------------------------+
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "bench/loop/episode.h"
#include "servo/binary_image.h"
#include "servo/gray_image.h"
#include "servo/features.h"
#include "servo/section.h"
#include "sim/render/frame_canvas.h"
#include "sim/imaging/imager.h"

namespace usvs::bench {

// The colours of the figures.
inline constexpr sim::Rgb kCurrentContourColor{40, 230, 60};   // green
inline constexpr sim::Rgb kDesiredContourColor{235, 40, 40};   // red
inline constexpr sim::Rgb kSectionFillColor{150, 150, 150};
inline constexpr sim::Rgb kImageBackgroundColor{16, 16, 18};
inline constexpr sim::Rgb kPanelColor{30, 31, 36};
inline constexpr sim::Rgb kTextColor{230, 230, 235};
// The strip chart's colour of feature slot k (xg yg alpha sqrt_a phi1 phi2, or the eccentricity
// vector's names in the slots of alpha and phi1).
sim::Rgb feature_color(int k);

struct FrameLayout {
  int width = 0, height = 0;
  int text_scale = 1;            // of the built-in font
  int line_thickness = 1;        // of the contours and curves, pixels
  sim::PixelRect view;           // the 3-D view
  sim::PixelRect ultrasound_panel;
  sim::PixelRect ultrasound_image;  // the probe's field of view, inside the panel
  sim::PixelRect chart;
  // A multi-plane probe (probe.planes): one column of the panel per plane, side by side, each
  // with its image; the first is the probe's own plane (ultrasound_panel and ultrasound_image
  // are the whole panel and the first image). One plane: the panel and its image.
  std::vector<sim::PixelRect> plane_panels, plane_images;
};

// The layout of a width x height frame for a probe of this field of view (its aspect ratio sets
// the ultrasound image's) imaging `planes` planes. Throws std::invalid_argument for a frame under
// 160 x 120.
FrameLayout frame_layout(int width, int height, const sim::ProbeGeometry& probe, int planes = 1);
// The layout that draws plane `index`'s column of `layout` as draw_ultrasound_panel's panel.
FrameLayout plane_layout(const FrameLayout& layout, int index);

// Image-plane point (probe frame, metres: x lateral, y depth) to frame pixel coordinates (pixel
// centres at integers) in the layout's ultrasound image: x = -width/2 at its left edge, y = 0
// (the transducer) at its top.
Eigen::Vector2d image_plane_to_pixel(const FrameLayout& layout, const sim::ProbeGeometry& probe,
                                     const Eigen::Vector2d& p);

// The ultrasound panel: `image` (sim::rasterize of the current section) scaled into the
// layout's ultrasound image, the desired contours in red, then the current ones in green, a 1 cm
// scale bar and the legend. With `bmode` (sensing.source bmode) the grey B-mode image is shown
// instead of the binary one, `current` being the snake's contour (none: no snake ran, and the
// legend names the desired contour alone).
// `title`, when given, replaces the panel's own ("ultrasound image", "B-mode image").
void draw_ultrasound_panel(sim::RgbImage& frame, const FrameLayout& layout,
                           const sim::ProbeGeometry& probe, const servo::BinaryImage& image,
                           const servo::Section& current, const servo::Section& desired,
                           const servo::GrayImage* bmode = nullptr, const std::string& title = "");

// Each driving feature's error over the whole trace, divided by its largest magnitude, against
// time; the move-away phase shaded. A multi-plane probe's further planes (TraceRow::plane_errors)
// add their driving features' errors, each normalized by its own largest magnitude, in paler
// shades of the feature's colour under the probe plane's. Drawn once (bright and dim copies);
// draw() shows the part up to the cursor bright and the rest dim.
class FeatureErrorChart {
 public:
  // `set` names the features in the legend (servo::feature_names).
  FeatureErrorChart(const std::vector<TraceRow>& trace, const servo::FeatureMask& features,
                    const FrameLayout& layout, const servo::FeatureSet& set);
  // Draws the chart with the cursor at trace row `row` into the layout's chart rectangle.
  void draw(sim::RgbImage& frame, int row) const;
  // The frame column of the cursor at `row`.
  int cursor_x(int row) const;
  // The frame pixel of feature k's normalized error at `row` (plane 1: the probe's own; 2, 3, ...:
  // its further planes; std::out_of_range beyond the trace's planes).
  Eigen::Vector2d point(int k, int row, int plane = 1) const;
  // The colour of plane `plane`'s curve of feature k (plane 1: feature_color(k)).
  static sim::Rgb curve_color(int k, int plane);
  double scale(int k) const { return scale_[k]; }  // max |e_k| over the trace (1 when all zero)

 private:
  sim::PixelRect rect_;   // the chart, frame coordinates
  sim::PixelRect plot_;   // the plot area, chart coordinates
  std::vector<double> times_;
  double t0_ = 0, t1_ = 1;
  servo::FeatureVector scale_ = servo::FeatureVector::Ones();
  std::vector<servo::FeatureVector> normalized_;
  std::vector<std::vector<servo::FeatureVector>> plane_normalized_;  // [plane - 2][row]
  sim::RgbImage bright_, dim_;
  int cursor_thickness_ = 1;
  double x_of(double t) const;
  double y_of(double v) const;
};

// Lines of text on a translucent band at the top-left of the 3-D view.
void draw_caption(sim::RgbImage& frame, const FrameLayout& layout, const std::vector<std::string>& lines);

}  // namespace usvs::bench
