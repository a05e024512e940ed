// Which components of a plane's section the image shows, and which of them the servo follows
// (sensing.components, issue 34). A real image shows every component inside its field of view at
// once and nothing outside it; the plane's cut (slicer.h) is everything on the infinite plane.
//   components_in_view   the cut as the image shows it: contours that never enter the field of
//                        view are dropped (they are not in the image)
//   nearest_components   a tracker's choice: per previously followed component, the contour whose
//                        centre of area is nearest its centre (as a snake following one region)
#pragma once

#include <Eigen/Core>
#include <vector>

#include "servo/section.h"
#include "sim/imaging/imager.h"
#include "sim/imaging/slicer.h"

namespace usvs::sim {

// True when the closed contour shows in the field of view: a segment meets it, or it surrounds it.
bool contour_meets_view(const servo::Contour& contour, const ProbeGeometry& probe);

// The section without the contours that do not meet the field of view.
PlaneSection components_in_view(PlaneSection section, const ProbeGeometry& probe);

// The part of the section inside the field of view, as the image shows it: each contour clipped
// to the view's rectangle (Sutherland-Hodgman against its four sides), the clipped pieces of the
// border marked (servo::Contour::on_border: they bound the region but do not move with the
// tissue, so L leaves them out) with a zero normal. A contour wholly inside is unchanged; one wholly outside, or
// clipped to less than a triangle, is dropped.
servo::Section clip_to_view(const servo::Section& section, const ProbeGeometry& probe);

// Centres of area of each contour (probe frame; a degenerate contour's vertex mean).
std::vector<Eigen::Vector2d> component_centres(const servo::Section& section);

// Per centre of `followed`, the contour of `section` nearest it (each kept once, in section
// order); `section` itself when `followed` is empty.
PlaneSection nearest_components(PlaneSection section, const std::vector<Eigen::Vector2d>& followed);

}  // namespace usvs::sim
