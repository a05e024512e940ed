// A cross-section as the servo sees it: closed contours in the image plane (probe frame, metres)
// with the surface normal along each contour segment.
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

namespace usvs::servo {

// One closed polygon: segment k runs from points[k] to points[(k+1) % n]. Outer boundaries run
// counter-clockwise, holes clockwise, so that Green's theorem over all contours gives the area
// of the section (eq. 23-24). normals[k] is the object's surface normal on segment k, in the
// probe frame (any length and sign: K of eq. 19 depends on its direction only).
struct Contour {
  std::vector<Eigen::Vector2d> points;
  std::vector<Eigen::Vector3d> normals;
  // on_border[k]: segment k lies on the image's border, where a section partly outside the field
  // of view was clipped; it bounds the region the image shows but does not move with the tissue,
  // so it enters the moments and not their rates (moments.h, FixedEdgeIntegrals). Empty: none.
  std::vector<char> on_border;
  bool border_segment(size_t k) const { return !on_border.empty() && on_border[k]; }
};

using Section = std::vector<Contour>;

// A one-contour section that takes the contour over (Section{contour} would copy it: the elements
// of an initializer list are const).
inline Section section_of(Contour contour) {
  Section section;
  section.push_back(std::move(contour));
  return section;
}

// Signed area of one contour (positive when counter-clockwise).
double signed_area(const Contour& contour);

}  // namespace usvs::servo
