// Poses as text: "tx ty tz rx ry rz" (metres, rotation vector in radians), as on the command line.
#pragma once

#include <Eigen/Geometry>
#include <string>

namespace usvs::bench {

// Parses six finite numbers separated by spaces or commas. Throws usvs::InputError naming
// `source` and `field` otherwise.
Eigen::Isometry3d parse_pose(const std::string& text, const std::string& source, const std::string& field);
std::string format_pose(const Eigen::Isometry3d& X);

}  // namespace usvs::bench
