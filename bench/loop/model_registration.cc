#include "bench/loop/model_registration.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "bench/loop/sensing.h"

namespace usvs::bench {
namespace {

Eigen::Vector3d uniform_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d d;
  do d = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  while (d.norm() < 1e-9);
  return d.normalized();
}

}  // namespace

ModelPlacement draw_model_placement(const SceneConfig::RegistrationError& error, const Eigen::Vector3d& centre,
                                    std::uint64_t seed) {
  // The seed xor "register" in ASCII: a stream apart from the episode's other draws of that seed.
  std::mt19937_64 rng(seed ^ 0x7265676973746572ull);
  const Eigen::Vector3d translation = error.translation * uniform_direction(rng);
  const Eigen::Vector3d axis = uniform_direction(rng);
  const double scale = 1 + (std::bernoulli_distribution(0.5)(rng) ? error.scale : -error.scale);
  ModelPlacement placement;
  placement.rotation = Eigen::AngleAxisd(error.rotation, axis).toRotationMatrix();
  placement.scale = scale;
  // c + s R (x - c) + t = s R x + (c - s R c + t)
  placement.offset = centre - scale * (placement.rotation * centre) + translation;
  return placement;
}

sim::PlaneSection model_section(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                                const Eigen::Isometry3d& X_OS) {
  // A point p of the plane X' (z = 0) lies on M at q = X' p; the model's point there is
  // s R q + offset = R_OS (s p) + t_OS: the point s p of the image plane X_OS. The normal
  // s R n / |.| = R n, in the plane's frame R_OS^T R n = R'^T n: unchanged.
  Eigen::Isometry3d X_prime = Eigen::Isometry3d::Identity();
  X_prime.linear() = placement.rotation.transpose() * X_OS.linear();
  X_prime.translation() = placement.rotation.transpose() * (X_OS.translation() - placement.offset) / placement.scale;
  sim::PlaneSection section = slicer.slice(X_prime);
  for (servo::Contour& contour : section.contours)
    for (Eigen::Vector2d& p : contour.points) p *= placement.scale;
  return section;
}

servo::SectionMeasurement with_model_interaction(const servo::SectionMeasurement& measured,
                                                 const sim::PlaneSection& model_cut, const SceneConfig& config,
                                                 bool redundant) {
  if (model_cut.empty()) return measured;
  sim::PlaneSection chosen;
  if (config.section_components() == SectionComponents::all) {
    chosen.contours = model_cut.contours;
  } else {
    // The model's component that the image's contour is: the nearest by centre of gravity.
    const Eigen::Vector2d centre(measured.features.s[servo::kXg], measured.features.s[servo::kYg]);
    double best = std::numeric_limits<double>::infinity();
    for (const servo::Contour& contour : model_cut.contours) {
      const servo::Features f = servo::measure_section({contour}, config.shape_invariants).features;
      const double d = (Eigen::Vector2d(f.s[servo::kXg], f.s[servo::kYg]) - centre).norm();
      if (d < best) best = d, chosen.contours = {contour};
    }
  }
  const servo::SectionMeasurement model = measure_exact_cut(chosen, config, redundant);
  servo::SectionMeasurement out = measured;
  out.L = model.L;
  out.L_redundant = model.L_redundant;
  return out;
}

}  // namespace usvs::bench
