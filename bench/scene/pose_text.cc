#include "bench/scene/pose_text.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "servo/se3.h"
#include "sim/core/input_error.h"

namespace usvs::bench {

Eigen::Isometry3d parse_pose(const std::string& text, const std::string& source, const std::string& field) {
  std::string spaced = text;
  for (char& c : spaced)
    if (c == ',') c = ' ';
  std::istringstream in(spaced);
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      throw InputError(source, field, "'" + text + "'", "six finite numbers 'tx ty tz rx ry rz' (m, rad)");
    }
    values.push_back(v);
  }
  if (values.size() != 6)
    throw InputError(source, field, "'" + text + "'", "six finite numbers 'tx ty tz rx ry rz' (m, rad)");
  return servo::pose_from_vector(Eigen::Map<const servo::Vector6d>(values.data()));
}

std::string format_pose(const Eigen::Isometry3d& X) {
  const servo::Vector6d v = servo::pose_to_vector(X);
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, "%.9g %.9g %.9g %.9g %.9g %.9g", v[0], v[1], v[2], v[3], v[4], v[5]);
  return buffer;
}

}  // namespace usvs::bench
