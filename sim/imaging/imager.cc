#include "sim/imaging/imager.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace usvs::sim {

bool section_in_view(const servo::Section& section, const ProbeGeometry& probe) {
  for (const auto& c : section)
    for (const auto& p : c.points)
      if (!probe.contains(p)) return false;
  return true;
}

servo::BinaryImage rasterize(const servo::Section& section, const ProbeGeometry& probe) {
  servo::BinaryImage image;
  image.pixel_size = probe.pixel_size;
  image.x0 = -0.5 * probe.width;
  image.y0 = 0;
  const int rows = static_cast<int>(std::lround(probe.depth / probe.pixel_size));
  const int cols = static_cast<int>(std::lround(probe.width / probe.pixel_size));
  image.pixels.setZero(rows, cols);

  // Edge table: every segment registers with the rows whose centre line it crosses, with the
  // direction it crosses it (+1 upward in y, -1 downward) for the winding number.
  struct Crossing {
    double x;
    int winding;
  };
  std::vector<std::vector<Crossing>> row_crossings(rows);
  const double h = probe.pixel_size;
  for (const auto& c : section) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = c.points[k];
      const Eigen::Vector2d& b = c.points[(k + 1) % n];
      if (a.y() == b.y()) continue;
      const double y_low = std::min(a.y(), b.y()), y_high = std::max(a.y(), b.y());
      // Rows whose centre y_r = (r + 0.5) h satisfies y_low <= y_r < y_high (half-open, so a
      // vertex shared by two segments is counted once).
      const int r_begin = std::max(0, static_cast<int>(std::ceil(y_low / h - 0.5)));
      const int r_end = std::min(rows, static_cast<int>(std::ceil(y_high / h - 0.5)));
      for (int r = r_begin; r < r_end; ++r) {
        const double y = (r + 0.5) * h;
        const double t = (y - a.y()) / (b.y() - a.y());
        row_crossings[r].push_back({a.x() + t * (b.x() - a.x()), b.y() > a.y() ? 1 : -1});
      }
    }
  }
  for (int r = 0; r < rows; ++r) {
    auto& xs = row_crossings[r];
    std::sort(xs.begin(), xs.end(), [](const Crossing& p, const Crossing& q) { return p.x < q.x; });
    int winding = 0;
    for (size_t k = 0; k + 1 < xs.size(); ++k) {
      winding += xs[k].winding;
      if (winding == 0) continue;
      // Fill pixel centres x_c = x0 + (c + 0.5) h in [xs[k], xs[k+1]).
      const int c_begin = std::max(0, static_cast<int>(std::ceil((xs[k].x - image.x0) / h - 0.5)));
      const int c_end =
          std::min(cols, static_cast<int>(std::ceil((xs[k + 1].x - image.x0) / h - 0.5)));
      for (int col = c_begin; col < c_end; ++col) image.pixels(r, col) = 1;
    }
  }
  return image;
}

}  // namespace usvs::sim
