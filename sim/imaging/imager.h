// The probe's imaging: its field of view and the binary cross-section image it would show.
#pragma once

#include "servo/binary_image.h"
#include "servo/section.h"

namespace usvs::sim {

// The sector the probe sees, a rectangle of the image plane (probe frame, metres):
// x in [-width/2, width/2] (lateral), y in [0, depth] (depth, from the transducer face).
// A 2-5 MHz abdominal probe sees roughly 8 x 12 cm at ~0.3 mm per pixel.
struct ProbeGeometry {
  double width = 0.08;
  double depth = 0.12;
  double pixel_size = 3e-4;
  bool contains(const Eigen::Vector2d& p) const {
    return p.x() >= -0.5 * width && p.x() <= 0.5 * width && p.y() >= 0 && p.y() <= depth;
  }
};

// The intervals [x_begin, x_end) of the scanlines y = (q + 0.5) spacing, q in [0, lines), that lie
// inside the section (non-zero winding number), in line then x order. A segment crosses the
// lines with y_low <= y < y_high (half-open, so a vertex shared by two segments counts once).
// rasterize fills the pixel centres in them; the B-mode tissue map (bmode.h) integrates each
// pixel's covered length from them.
struct ScanlineSpan {
  int line;
  double x_begin, x_end;
};
std::vector<ScanlineSpan> inside_spans(const servo::Section& section, double spacing, int lines);

// True when the segment ab meets the field of view (Liang-Barsky clipping).
bool segment_meets_view(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const ProbeGeometry& probe);

// True when every contour point of the section lies inside the field of view.
bool section_in_view(const servo::Section& section, const ProbeGeometry& probe);

// Rasterises the section (non-zero winding rule, pixel centres) into the field of view; the part
// outside the field of view is clipped away.
servo::BinaryImage rasterize(const servo::Section& section, const ProbeGeometry& probe);

}  // namespace usvs::sim
