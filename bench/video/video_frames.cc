#include "bench/video/video_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace usvs::bench {
namespace {

using sim::PixelRect;
using sim::Rgb;
using sim::RgbImage;

constexpr Rgb kPlotColor{20, 20, 24};
constexpr Rgb kGridColor{58, 58, 66};
constexpr Rgb kMoveAwayShade{44, 40, 62};
constexpr Rgb kCursorColor{255, 255, 255};
constexpr Rgb kBorderColor{90, 90, 98};

Rgb mix(Rgb a, Rgb b, double t) {
  auto m = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround((1 - t) * x + t * y));
  };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b)};
}

int margin(int text_scale) { return 4 * text_scale; }

// A tick step of 1, 2 or 5 times a power of ten giving at most `max_ticks` intervals.
double tick_step(double span, int max_ticks) {
  const double raw = span / std::max(1, max_ticks);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * power >= raw) return f * power;
  return 10 * power;
}

std::string tick_label(double value, double step) {
  char buffer[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

}  // namespace

Rgb feature_color(int k) {
  // matplotlib's tab10, lightened a little for the dark background.
  static constexpr Rgb colors[servo::kFeatureCount] = {
      {70, 150, 220}, {255, 140, 30}, {80, 200, 80}, {240, 80, 80}, {180, 130, 230}, {200, 140, 110}};
  return colors[std::clamp(k, 0, servo::kFeatureCount - 1)];
}

FrameLayout frame_layout(int width, int height, const sim::ProbeGeometry& probe, int planes) {
  if (width < 160 || height < 120) {
    throw std::invalid_argument("frame_layout: " + std::to_string(width) + "x" + std::to_string(height) +
                                " is smaller than 160x120");
  }
  FrameLayout L;
  L.width = width;
  L.height = height;
  L.text_scale = std::max(1, static_cast<int>(std::lround(height / 360.0)));
  L.line_thickness = std::max(1, static_cast<int>(std::lround(height / 400.0)));
  const int s = L.text_scale, m = margin(s), th = sim::text_height(s);
  const int chart_height = std::max(3 * th + 2 * m, static_cast<int>(std::lround(0.27 * height)));
  const int top_height = height - chart_height;
  const double aspect = probe.width / probe.depth;
  const int n = std::max(1, planes);
  int image_height = std::max(8, top_height - 3 * m - 2 * th);
  int image_width = std::max(8, static_cast<int>(std::lround(image_height * aspect)));
  // The images side by side, one margin apart, within 42 % of the frame's width.
  const int room = static_cast<int>(0.42 * width) - (n - 1) * 2 * m;
  if (n * image_width > room) {
    image_width = std::max(8, room / n);
    image_height = std::max(8, static_cast<int>(std::lround(image_width / aspect)));
  }
  // One plane's panel is at least its title's width; several share the room their images take.
  const int column_width = n == 1 ? std::max(image_width + 2 * m, sim::text_width("ultrasound", s) + 2 * m) : image_width + 2 * m;
  const int panel_width = n * column_width;
  L.ultrasound_panel = {width - panel_width, 0, panel_width, top_height};
  const int image_top = m + th + (top_height - 3 * m - 2 * th - image_height) / 2;
  for (int k = 0; k < n; ++k) {
    const int x = width - panel_width + k * column_width;
    L.plane_panels.push_back({x, 0, column_width, top_height});
    L.plane_images.push_back({x + (column_width - image_width) / 2, image_top, image_width, image_height});
  }
  L.ultrasound_image = L.plane_images.front();
  if (n == 1) L.plane_panels.front() = L.ultrasound_panel;
  L.view = {0, 0, width - panel_width, top_height};
  L.chart = {0, top_height, width, chart_height};
  return L;
}

FrameLayout plane_layout(const FrameLayout& layout, int index) {
  FrameLayout out = layout;
  out.ultrasound_panel = layout.plane_panels.at(index);
  out.ultrasound_image = layout.plane_images.at(index);
  return out;
}

Eigen::Vector2d image_plane_to_pixel(const FrameLayout& layout, const sim::ProbeGeometry& probe,
                                     const Eigen::Vector2d& p) {
  const PixelRect& r = layout.ultrasound_image;
  return {r.x - 0.5 + (p.x() + 0.5 * probe.width) / probe.width * r.width,
          r.y - 0.5 + p.y() / probe.depth * r.height};
}

void draw_ultrasound_panel(RgbImage& frame, const FrameLayout& layout, const sim::ProbeGeometry& probe,
                           const servo::BinaryImage& image, const servo::Section& current,
                           const servo::Section& desired, const servo::GrayImage* bmode, const std::string& title) {
  const int s = layout.text_scale, m = margin(s), th = sim::text_height(s);
  const PixelRect& panel = layout.ultrasound_panel;
  const PixelRect& r = layout.ultrasound_image;
  fill_rect(frame, panel, kPanelColor);
  draw_text(frame, panel.x + m, m, !title.empty() ? title : bmode ? "B-mode image" : "ultrasound image", kTextColor, s);

  // The binary image, resampled at the panel's pixel centres.
  RgbImage view(r.width, r.height, kImageBackgroundColor);
  const auto rows = static_cast<int>(image.pixels.rows()), cols = static_cast<int>(image.pixels.cols());
  std::vector<int> column_of(r.width);
  for (int c = 0; c < r.width; ++c) {
    const double x = ((c + 0.5) / r.width - 0.5) * probe.width;
    column_of[c] = static_cast<int>(std::floor((x - image.x0) / image.pixel_size));
  }
  if (bmode) {
    // The grey levels, bilinear at the panel's pixel centres.
    for (int y = 0; y < r.height; ++y) {
      const double depth = (y + 0.5) / r.height * probe.depth;
      for (int c = 0; c < r.width; ++c) {
        const double x = ((c + 0.5) / r.width - 0.5) * probe.width;
        const auto g = static_cast<std::uint8_t>(std::clamp(bmode->sample(x, depth), 0.0f, 255.0f));
        view.set(c, y, Rgb{g, g, g});
      }
    }
  } else {
    for (int y = 0; y < r.height; ++y) {
      const double depth = (y + 0.5) / r.height * probe.depth;
      const int row = static_cast<int>(std::floor((depth - image.y0) / image.pixel_size));
      if (row < 0 || row >= rows) continue;
      for (int c = 0; c < r.width; ++c) {
        const int col = column_of[c];
        if (col >= 0 && col < cols && image.pixels(row, col)) view.set(c, y, kSectionFillColor);
      }
    }
  }
  auto draw_section = [&](const servo::Section& section, Rgb color) {
    for (const servo::Contour& contour : section) {
      const std::size_t n = contour.points.size();
      for (std::size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d a = image_plane_to_pixel(layout, probe, contour.points[k]);
        const Eigen::Vector2d b = image_plane_to_pixel(layout, probe, contour.points[(k + 1) % n]);
        draw_line(view, a.x() - r.x, a.y() - r.y, b.x() - r.x, b.y() - r.y, color, layout.line_thickness);
      }
    }
  };
  draw_section(desired, kDesiredContourColor);
  draw_section(current, kCurrentContourColor);

  // 1 cm scale bar, bottom left.
  const double cm = 0.01 / probe.width * r.width;
  const int bar_y = r.height - m - 1;
  if (cm < 0.8 * r.width) {
    draw_line(view, m, bar_y, m + cm, bar_y, kTextColor, layout.line_thickness);
    draw_text(view, m, bar_y - th - 1, "1 cm", kTextColor, s);
  }
  blit(frame, view, r.x, r.y);
  draw_rect(frame, {r.x - 1, r.y - 1, r.width + 2, r.height + 2}, kBorderColor);

  // Legend under the image, its dashes shortened (down to one margin) to fit a narrow panel. A
  // B-mode image without a contour (no snake ran on it) has only the desired one.
  const bool current_shown = !(bmode && current.empty());
  const char* current_label = bmode ? "snake" : "current";
  const int legend_y = r.bottom() + m / 2;
  const int mid = legend_y + th / 2;
  const int text_widths = sim::text_width(current_label, s) + sim::text_width("desired", s);
  const int room = panel.width - 2 * m - text_widths - 2 * (m / 2) - m;
  const int dash = std::clamp(room / 2, m, 3 * m);
  int x = panel.x + m;
  if (current_shown) {
    draw_line(frame, x, mid, x + dash, mid, kCurrentContourColor, layout.line_thickness);
    x = draw_text(frame, x + dash + m / 2, legend_y, current_label, kTextColor, s) + m;
  }
  draw_line(frame, x, mid, x + dash, mid, kDesiredContourColor, layout.line_thickness);
  draw_text(frame, x + dash + m / 2, legend_y, "desired", kTextColor, s);
}

FeatureErrorChart::FeatureErrorChart(const std::vector<TraceRow>& trace, const servo::FeatureMask& features,
                                     const FrameLayout& layout, const servo::FeatureSet& set)
    : rect_(layout.chart), cursor_thickness_(layout.line_thickness) {
  if (trace.empty()) throw std::invalid_argument("FeatureErrorChart: an empty trace");
  const int s = layout.text_scale, m = margin(s), th = sim::text_height(s);
  const int left = m + sim::text_width("-1", s) + m;
  const int top = m + th + m / 2;
  const int bottom = rect_.height - m - th - m / 2;
  plot_ = {left, top, std::max(8, rect_.width - left - 2 * m), std::max(8, bottom - top)};

  times_.reserve(trace.size());
  for (const TraceRow& r : trace) times_.push_back(r.time);
  t0_ = times_.front();
  t1_ = times_.back() > t0_ ? times_.back() : t0_ + 1;
  scale_.setZero();
  for (const TraceRow& r : trace)
    for (int k = 0; k < servo::kFeatureCount; ++k)
      if (std::isfinite(r.error[k])) scale_[k] = std::max(scale_[k], std::abs(r.error[k]));
  for (int k = 0; k < servo::kFeatureCount; ++k)
    if (!(scale_[k] > 0)) scale_[k] = 1;
  normalized_.reserve(trace.size());
  for (const TraceRow& r : trace) normalized_.push_back(r.error.cwiseQuotient(scale_));
  // The further planes' errors, each normalized by its own largest magnitude (NaN where a row has
  // none: a failed image).
  std::size_t planes = 0;
  for (const TraceRow& r : trace) planes = std::max(planes, r.plane_errors.size());
  for (std::size_t p = 0; p < planes; ++p) {
    servo::FeatureVector scale = servo::FeatureVector::Zero();
    for (const TraceRow& r : trace)
      if (p < r.plane_errors.size())
        for (int k = 0; k < servo::kFeatureCount; ++k)
          if (std::isfinite(r.plane_errors[p][k])) scale[k] = std::max(scale[k], std::abs(r.plane_errors[p][k]));
    for (int k = 0; k < servo::kFeatureCount; ++k)
      if (!(scale[k] > 0)) scale[k] = 1;
    std::vector<servo::FeatureVector>& curve = plane_normalized_.emplace_back();
    curve.reserve(trace.size());
    for (const TraceRow& r : trace)
      curve.push_back(p < r.plane_errors.size() ? servo::FeatureVector(r.plane_errors[p].cwiseQuotient(scale))
                                                : servo::FeatureVector::Constant(std::numeric_limits<double>::quiet_NaN()));
  }

  // The background both copies share.
  RgbImage base(rect_.width, rect_.height, kPanelColor);
  fill_rect(base, plot_, kPlotColor);
  for (std::size_t i = 0; i < trace.size(); ++i) {
    if (trace[i].phase == "servo") continue;  // shaded: the images before the servo (move-away, planned move)
    const double xa = x_of(times_[i]);
    const double xb = i + 1 < trace.size() ? x_of(times_[i + 1]) : xa + 1;
    fill_rect(base, {static_cast<int>(std::floor(xa)), plot_.y, std::max(1, static_cast<int>(std::ceil(xb - xa))), plot_.height},
              kMoveAwayShade);
  }
  for (double v : {-1.0, 0.0, 1.0}) {
    const int y = static_cast<int>(std::lround(y_of(v)));
    fill_rect(base, {plot_.x, y, plot_.width, 1}, v == 0 ? kBorderColor : kGridColor);
    const std::string label = v == 0 ? "0" : (v > 0 ? "1" : "-1");
    draw_text(base, plot_.x - m / 2 - sim::text_width(label, s), y - th / 2, label, kTextColor, s);
  }
  const double step = tick_step(t1_ - t0_, std::max(2, plot_.width / (2 * sim::text_width("00.0", s))));
  const int label_y = plot_.bottom() + m / 2;
  const std::string unit = "t [s]";
  const int unit_x = plot_.right() - sim::text_width(unit, s);
  draw_text(base, unit_x, label_y, unit, kTextColor, s);
  for (double t = std::ceil(t0_ / step - 1e-9) * step; t <= t1_ + 1e-9 * step; t += step) {
    if (std::abs(t) < 1e-9 * step) t = 0;  // no "-0.0"
    const int x = static_cast<int>(std::lround(x_of(t)));
    fill_rect(base, {x, plot_.y, 1, plot_.height}, kGridColor);
    const std::string label = tick_label(t, step);
    const int label_x = x - sim::text_width(label, s) / 2;
    if (label_x + sim::text_width(label, s) + m <= unit_x) draw_text(base, label_x, label_y, label, kTextColor, s);
  }
  draw_text(base, m, m, planes > 0 ? "feature errors e / max|e| (planes 2+: paler)" : "feature errors e / max|e|",
            kTextColor, s);
  int x = rect_.width - m;
  for (int k = servo::kFeatureCount - 1; k >= 0; --k) {
    if (!features[k]) continue;
    const std::string name = servo::feature_names(set)[k];
    x -= sim::text_width(name, s);
    draw_text(base, x, m, name, feature_color(k), s);
    x -= 2 * m;
  }

  // Two passes: every curve solid, then each curve again only in its own dash slots (slot =
  // column / dash % number of curves). Apart, a curve stays solid in its colour; where curves
  // coincide (the law makes every error decay alike, so normalized errors often do) the line
  // shows their colours in turn instead of only the last one drawn.
  bright_ = base;
  dim_ = base;
  // The further planes' curves first, solid, under the probe plane's.
  for (std::size_t p = 0; p < plane_normalized_.size(); ++p)
    for (int k = 0; k < servo::kFeatureCount; ++k) {
      if (!features[k]) continue;
      const Rgb color = curve_color(k, static_cast<int>(p) + 2), dim = mix(kPlotColor, color, 0.35);
      const std::vector<servo::FeatureVector>& curve = plane_normalized_[p];
      for (std::size_t i = 0; i + 1 < curve.size(); ++i) {
        const double va = curve[i][k], vb = curve[i + 1][k];
        if (!std::isfinite(va) || !std::isfinite(vb)) continue;
        const double xa = x_of(times_[i]), xb = x_of(times_[i + 1]);
        draw_line(bright_, xa, y_of(va), xb, y_of(vb), color, layout.line_thickness);
        draw_line(dim_, xa, y_of(va), xb, y_of(vb), dim, layout.line_thickness);
      }
    }
  std::vector<int> drawn;
  for (int k = 0; k < servo::kFeatureCount; ++k)
    if (features[k]) drawn.push_back(k);
  const double dash = 5.0 * layout.line_thickness;
  const int slots = static_cast<int>(drawn.size());
  for (int pass = 0; pass < 2; ++pass) {
    for (int rank = 0; rank < slots; ++rank) {
      const int k = drawn[rank];
      const Rgb dim = mix(kPlotColor, feature_color(k), 0.35);
      for (std::size_t i = 0; i + 1 < normalized_.size(); ++i) {
        const double va = normalized_[i][k], vb = normalized_[i + 1][k];
        if (!std::isfinite(va) || !std::isfinite(vb)) continue;
        const double xa = x_of(times_[i]), xb = x_of(times_[i + 1]);
        const double ya = y_of(va), yb = y_of(vb);
        // Pieces of the segment between dash boundaries (the whole segment in the first pass).
        double from = xa;
        while (from < xb || (from == xa && xb <= xa)) {
          const double boundary = (std::floor(from / dash) + 1) * dash;
          const double to = pass == 0 ? xb : std::min(xb, boundary);
          const int slot = static_cast<int>(std::floor(from / dash)) % std::max(1, slots);
          if (pass == 0 || slot == rank) {
            auto y_at = [&](double x) { return xb > xa ? ya + (yb - ya) * (x - xa) / (xb - xa) : ya; };
            draw_line(bright_, from, y_at(from), to, y_at(to), feature_color(k), layout.line_thickness);
            draw_line(dim_, from, y_at(from), to, y_at(to), dim, layout.line_thickness);
          }
          if (to <= from) break;
          from = to;
        }
      }
    }
  }
}

double FeatureErrorChart::x_of(double t) const {
  return plot_.x + (t - t0_) / (t1_ - t0_) * (plot_.width - 1);
}

double FeatureErrorChart::y_of(double v) const {
  const double c = std::clamp(v, -1.0, 1.0);
  return plot_.y + 0.5 * (1 - c) * (plot_.height - 1);
}

int FeatureErrorChart::cursor_x(int row) const {
  const int i = std::clamp(row, 0, static_cast<int>(times_.size()) - 1);
  return rect_.x + static_cast<int>(std::lround(x_of(times_[i])));
}

Eigen::Vector2d FeatureErrorChart::point(int k, int row, int plane) const {
  const int i = std::clamp(row, 0, static_cast<int>(times_.size()) - 1);
  const double v = plane <= 1 ? normalized_[i][k] : plane_normalized_.at(plane - 2)[i][k];
  return {rect_.x + x_of(times_[i]), rect_.y + y_of(v)};
}

Rgb FeatureErrorChart::curve_color(int k, int plane) {
  // Each further plane halfway again towards white: plane 2 at 45 %, plane 3 at 70 %.
  return plane <= 1 ? feature_color(k) : mix(feature_color(k), Rgb{255, 255, 255}, 1 - 0.55 * std::pow(0.55, plane - 2));
}

void FeatureErrorChart::draw(RgbImage& frame, int row) const {
  RgbImage chart = dim_;
  const int x = cursor_x(row) - rect_.x;
  copy_columns(chart, bright_, 0, x + 1);
  draw_line(chart, x, plot_.y, x, plot_.bottom() - 1, kCursorColor, cursor_thickness_);
  blit(frame, chart, rect_.x, rect_.y);
}

void draw_caption(RgbImage& frame, const FrameLayout& layout, const std::vector<std::string>& lines) {
  if (lines.empty()) return;
  const int s = layout.text_scale, m = margin(s), th = sim::text_height(s);
  int width = 0;
  for (const std::string& line : lines) width = std::max(width, sim::text_width(line, s));
  const PixelRect band{layout.view.x, layout.view.y, std::min(layout.view.width, width + 2 * m),
                       static_cast<int>(lines.size()) * th + 2 * m};
  blend_rect(frame, band, {0, 0, 0}, 0.55);
  int y = band.y + m;
  for (const std::string& line : lines) {
    draw_text(frame, band.x + m, y, line, kTextColor, s);
    y += th;
  }
}

}  // namespace usvs::bench
