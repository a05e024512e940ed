#include "sim/imaging/section_components.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <limits>

#include "servo/moments.h"

namespace usvs::sim {
namespace {

// Winding number of the closed polygon around p, non-zero inside.
int winding_number(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& p) {
  int winding = 0;
  const size_t n = points.size();
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& a = points[k];
    const Eigen::Vector2d& b = points[(k + 1) % n];
    const double side = (b.x() - a.x()) * (p.y() - a.y()) - (p.x() - a.x()) * (b.y() - a.y());
    if (a.y() <= p.y() && b.y() > p.y() && side > 0) ++winding;
    if (a.y() > p.y() && b.y() <= p.y() && side < 0) --winding;
  }
  return winding;
}

}  // namespace

bool contour_meets_view(const servo::Contour& contour, const ProbeGeometry& probe) {
  const size_t n = contour.points.size();
  for (size_t k = 0; k < n; ++k)
    if (segment_meets_view(contour.points[k], contour.points[(k + 1) % n], probe)) return true;
  // No edge in the view: the view lies wholly inside the contour or wholly outside it.
  return n >= 3 && winding_number(contour.points, Eigen::Vector2d(0, 0.5 * probe.depth)) != 0;
}

PlaneSection components_in_view(PlaneSection section, const ProbeGeometry& probe) {
  PlaneSection kept;
  for (size_t c = 0; c < section.contours.size(); ++c) {
    if (!contour_meets_view(section.contours[c], probe)) continue;
    kept.contours.push_back(std::move(section.contours[c]));
    kept.faces.push_back(std::move(section.faces[c]));
  }
  return kept;
}

servo::Section clip_to_view(const servo::Section& section, const ProbeGeometry& probe) {
  // The view as four half-planes a.x <= b (x <= w/2, -x <= w/2, y <= depth, -y <= 0).
  const std::array<std::pair<Eigen::Vector2d, double>, 4> sides = {{{{1, 0}, 0.5 * probe.width},
                                                                      {{-1, 0}, 0.5 * probe.width},
                                                                      {{0, 1}, probe.depth},
                                                                      {{0, -1}, 0.0}}};
  servo::Section out;
  for (const servo::Contour& contour : section) {
    bool inside = true;
    for (const auto& p : contour.points) inside = inside && probe.contains(p);
    if (inside) {
      out.push_back(contour);
      continue;
    }
    // points[k] starts the edge of normal normals[k]; each side keeps the edges' inside parts and
    // closes every exit-entry gap with a piece of itself (on the border, normal zero).
    servo::Contour clipped = contour;
    clipped.on_border.assign(clipped.points.size(), 0);
    for (const auto& [a, b] : sides) {
      servo::Contour next;
      const size_t n = clipped.points.size();
      const auto add = [&](const Eigen::Vector2d& p, const Eigen::Vector3d& normal, char border) {
        next.points.push_back(p), next.normals.push_back(normal), next.on_border.push_back(border);
      };
      for (size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d& P = clipped.points[k];
        const Eigen::Vector2d& Q = clipped.points[(k + 1) % n];
        const double hp = a.dot(P) - b, hq = a.dot(Q) - b;  // <= 0: inside
        const auto crossing = [&] { return Eigen::Vector2d(P + (hp / (hp - hq)) * (Q - P)); };
        if (hp <= 0) {
          add(P, clipped.normals[k], clipped.on_border[k]);
          if (hq > 0) add(crossing(), Eigen::Vector3d::Zero(), 1);
        } else if (hq <= 0) {
          add(crossing(), clipped.normals[k], clipped.on_border[k]);
        }
      }
      clipped = std::move(next);
      if (clipped.points.size() < 3) break;
    }
    if (clipped.points.size() >= 3 && std::abs(servo::signed_area(clipped)) > 0) out.push_back(std::move(clipped));
  }
  return out;
}

std::vector<Eigen::Vector2d> component_centres(const servo::Section& section) {
  std::vector<Eigen::Vector2d> centres;
  for (const servo::Contour& contour : section) {
    const Eigen::Vector3d m = servo::area_moments(servo::Section{contour});  // m00, m10, m01
    if (std::abs(m[0]) > 0) {
      centres.emplace_back(m[1] / m[0], m[2] / m[0]);
      continue;
    }
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : contour.points) mean += p;
    centres.push_back(contour.points.empty() ? mean : Eigen::Vector2d(mean / contour.points.size()));
  }
  return centres;
}

PlaneSection nearest_components(PlaneSection section, const std::vector<Eigen::Vector2d>& followed) {
  if (followed.empty() || section.contours.size() <= 1) return section;
  const std::vector<Eigen::Vector2d> centres = component_centres(section.contours);
  std::vector<char> chosen(centres.size(), 0);
  for (const Eigen::Vector2d& centre : followed) {
    size_t best = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (size_t c = 0; c < centres.size(); ++c) {
      const double d = (centres[c] - centre).squaredNorm();
      if (d < best_distance) best = c, best_distance = d;
    }
    chosen[best] = 1;
  }
  PlaneSection kept;
  for (size_t c = 0; c < centres.size(); ++c) {
    if (!chosen[c]) continue;
    kept.contours.push_back(std::move(section.contours[c]));
    kept.faces.push_back(std::move(section.faces[c]));
  }
  return kept;
}

}  // namespace usvs::sim
