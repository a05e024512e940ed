#include "bench/scene/plane_layout.h"

#include <numbers>

namespace usvs::bench {

std::vector<Eigen::Isometry3d> probe_plane_layout(const std::string& layout) {
  const auto about_depth_axis = [](double degrees) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(degrees * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    return X;
  };
  if (layout == "biplane") return {about_depth_axis(90)};
  if (layout == "triplane") return {about_depth_axis(60), about_depth_axis(120)};
  return {};
}

}  // namespace usvs::bench
