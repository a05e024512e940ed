#include "bench/loop/model_registration.h"

#include <cmath>
#include <numbers>
#include <random>

#include "bench/loop/sensing.h"
#include "sim/imaging/section_components.h"

namespace usvs::bench {

Eigen::Vector3d uniform_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d d;
  do d = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  while (d.norm() < 1e-9);
  return d.normalized();
}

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
                                const Eigen::Isometry3d& X_OS, const sim::ProbeGeometry& probe) {
  // A point p of the plane X' (z = 0) lies on M at q = X' p; the model's point there is
  // s R q + offset = R_OS (s p) + t_OS: the point s p of the image plane X_OS. The normal
  // s R n / |.| = R n, in the plane's frame R_OS^T R n = R'^T n: unchanged.
  Eigen::Isometry3d X_prime = Eigen::Isometry3d::Identity();
  X_prime.linear() = placement.rotation.transpose() * X_OS.linear();
  X_prime.translation() = placement.rotation.transpose() * (X_OS.translation() - placement.offset) / placement.scale;
  sim::PlaneSection section = slicer.slice(X_prime);
  for (servo::Contour& contour : section.contours)
    for (Eigen::Vector2d& p : contour.points) p *= placement.scale;
  return sim::components_in_view(std::move(section), probe);
}

servo::SectionMeasurement with_model_interaction(const servo::SectionMeasurement& measured,
                                                 const sim::PlaneSection& model_cut,
                                                 const sim::PlaneSection& image_cut, const SceneConfig& config,
                                                 bool redundant) {
  servo::SectionMeasurement out = measured;
  const sim::PlaneSection chosen =
      config.section_components() == SectionComponents::all
          ? model_cut
          : sim::nearest_components(model_cut, sim::component_centres(image_cut.contours));
  if (chosen.empty()) {
    out.L.setZero();
    out.L_redundant.setZero();
    return out;
  }
  const servo::SectionMeasurement model = measure_exact_cut(chosen, config, redundant);
  out.L = model.L;
  out.L_redundant = model.L_redundant;
  return out;
}

}  // namespace usvs::bench
