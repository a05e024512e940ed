#include "sim/imaging/imager.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace usvs::sim {

bool segment_meets_view(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const ProbeGeometry& probe) {
  // The parameter interval [t_low, t_high] of a + t (b - a) inside every half-plane of the
  // rectangle, narrowed one side at a time; the segment meets it iff the interval stays non-empty.
  const Eigen::Vector2d d = b - a;
  double t_low = 0, t_high = 1;
  const auto clip = [&](double p, double q) {  // keeps the t with p t <= q
    if (p == 0) return q >= 0;
    const double t = q / p;
    if (p < 0) t_low = std::max(t_low, t);
    else t_high = std::min(t_high, t);
    return t_low <= t_high;
  };
  return clip(-d.x(), a.x() + 0.5 * probe.width) && clip(d.x(), 0.5 * probe.width - a.x()) && clip(-d.y(), a.y()) &&
         clip(d.y(), probe.depth - a.y());
}

bool section_in_view(const servo::Section& section, const ProbeGeometry& probe) {
  for (const auto& c : section)
    for (const auto& p : c.points)
      if (!probe.contains(p)) return false;
  return true;
}

std::vector<ScanlineSpan> inside_spans(const servo::Section& section, double spacing, int lines) {
  // Every segment's crossings of the lines it spans, with the direction it crosses them (+1
  // upward in y, -1 downward) for the winding number, sorted by line then x.
  struct Crossing {
    int line;
    int winding;
    double x;
  };
  std::vector<Crossing> crossings;
  for (const auto& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = c.points[k];
      const Eigen::Vector2d& b = c.points[(k + 1) % n];
      if (a.y() == b.y()) continue;
      const double y_low = std::min(a.y(), b.y()), y_high = std::max(a.y(), b.y());
      const int q_begin = std::max(0, static_cast<int>(std::ceil(y_low / spacing - 0.5)));
      const int q_end = std::min(lines, static_cast<int>(std::ceil(y_high / spacing - 0.5)));
      for (int q = q_begin; q < q_end; ++q) {
        const double t = ((q + 0.5) * spacing - a.y()) / (b.y() - a.y());
        crossings.push_back({q, b.y() > a.y() ? 1 : -1, a.x() + t * (b.x() - a.x())});
      }
    }
  }
  std::sort(crossings.begin(), crossings.end(),
            [](const Crossing& p, const Crossing& o) { return p.line != o.line ? p.line < o.line : p.x < o.x; });
  std::vector<ScanlineSpan> spans;
  int winding = 0;
  for (size_t k = 0; k + 1 < crossings.size(); ++k) {
    winding += crossings[k].winding;
    if (crossings[k + 1].line != crossings[k].line) {
      winding = 0;  // each line's crossings close their own windings
      continue;
    }
    if (winding != 0) spans.push_back({crossings[k].line, crossings[k].x, crossings[k + 1].x});
  }
  return spans;
}

servo::BinaryImage rasterize(const servo::Section& section, const ProbeGeometry& probe) {
  servo::BinaryImage image;
  image.pixel_size = probe.pixel_size;
  image.x0 = -0.5 * probe.width;
  image.y0 = 0;
  const int rows = static_cast<int>(std::lround(probe.depth / probe.pixel_size));
  const int cols = static_cast<int>(std::lround(probe.width / probe.pixel_size));
  image.pixels.setZero(rows, cols);

  const double h = probe.pixel_size;
  for (const ScanlineSpan& span : inside_spans(section, h, rows)) {
    // Fill pixel centres x_c = x0 + (c + 0.5) h in [x_begin, x_end).
    const int c_begin = std::max(0, static_cast<int>(std::ceil((span.x_begin - image.x0) / h - 0.5)));
    const int c_end = std::min(cols, static_cast<int>(std::ceil((span.x_end - image.x0) / h - 0.5)));
    for (int col = c_begin; col < c_end; ++col) image.pixels(span.line, col) = 1;
  }
  return image;
}

}  // namespace usvs::sim
