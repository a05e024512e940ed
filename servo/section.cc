#include "servo/section.h"

namespace usvs::servo {

double signed_area(const Contour& contour) {
  const auto& p = contour.points;
  const size_t n = p.size();
  double twice_area = 0;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& a = p[k];
    const Eigen::Vector2d& b = p[(k + 1) % n];
    twice_area += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice_area;
}

}  // namespace usvs::servo
