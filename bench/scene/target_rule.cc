#include "bench/scene/target_rule.h"

#include <cmath>
#include <numbers>
#include <random>

#include "bench/scene/plane_layout.h"
#include "bench/scene/seeds.h"
#include "servo/moments.h"

namespace usvs::bench {

std::uint64_t target_seed(std::uint64_t episode_seed) {
  // The seed xor "target" in ASCII: a stream apart from the noise's mt19937_64 of the same seed.
  return splitmix64(episode_seed ^ 0x746172676574ull);
}

std::optional<Eigen::Isometry3d> draw_target(const sim::MeshSlicer& slicer, const Eigen::Vector3d& lower,
                                             const Eigen::Vector3d& upper, const sim::ProbeGeometry& probe,
                                             const Eigen::Isometry3d& home, const TargetRule& rule,
                                             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d centre = 0.5 * (lower + upper), half = 0.5 * (upper - lower);
  const double tilt = rule.tilt_deg * std::numbers::pi / 180;
  const std::vector<Eigen::Isometry3d> other_planes = probe_plane_layout(rule.also_in_view);
  for (int attempt = 0; attempt < rule.attempts; ++attempt) {
    Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
    if (!(axis.norm() > 1e-12)) axis = Eigen::Vector3d::UnitZ();
    const double angle = tilt * unit(rng);
    Eigen::Vector3d point;
    for (int i = 0; i < 3; ++i) point[i] = centre[i] + rule.offset_fraction * half[i] * (2 * unit(rng) - 1);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = home.linear() * Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
    X.translation() = point - X.linear() * Eigen::Vector3d(0, 0.5 * probe.depth, 0);
    const auto shows = [&](const Eigen::Isometry3d& X_plane) {
      const sim::PlaneSection section = slicer.slice(X_plane);
      return section.contours.size() == 1 && sim::section_in_view(section.contours, probe) &&
             servo::area_moments(section.contours)[0] >= 1e-4 * rule.min_area_cm2;
    };
    if (!shows(X)) continue;
    bool every_plane = true;
    for (const Eigen::Isometry3d& X_SP : other_planes) every_plane = every_plane && shows(X * X_SP);
    if (every_plane) return X;
  }
  return std::nullopt;
}

}  // namespace usvs::bench
