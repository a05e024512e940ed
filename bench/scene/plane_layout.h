// The image planes of a multi-plane probe's layout (probe.planes: single, biplane, triplane), as
// poses in the probe frame; the loop images and servos on them (bench/loop/probe_planes.h).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace usvs::bench {

// The planes a layout adds to the probe's own, as poses in the probe frame: none for "single",
// and none for a name that is no layout (the caller refuses it).
std::vector<Eigen::Isometry3d> probe_plane_layout(const std::string& layout);

}  // namespace usvs::bench
