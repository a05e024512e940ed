#include "bench/loop/known_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "bench/loop/probe_planes.h"
#include "bench/loop/sensing.h"
#include "servo/control_law.h"
#include "servo/se3.h"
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

// ---- The search on the model. ----

namespace {

// Uniform in the ball of `radius`: a uniform direction at a radius whose cube is uniform.
Eigen::Vector3d uniform_in_ball(std::mt19937_64& rng, double radius) {
  const Eigen::Vector3d direction = uniform_direction(rng);
  return radius * std::cbrt(std::uniform_real_distribution<double>(0.0, 1.0)(rng)) * direction;
}

}  // namespace

std::optional<Eigen::Isometry3d> virtual_servo(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                                               const SceneConfig& config, const std::vector<SearchPlane>& planes,
                                               Eigen::Isometry3d X_OS, int iterations) {
  const servo::FeatureMask& driven = config.law.features;
  std::vector<PlaneRows> rows(planes.size());
  for (int image = 0; image < iterations; ++image) {
    double worst = 0;
    for (size_t p = 0; p < planes.size(); ++p) {
      const sim::PlaneSection cut = model_section(slicer, placement, X_OS * planes[p].X_SP, config.probe);
      if (cut.empty()) return std::nullopt;  // the model's section lost: this run cannot go on
      const servo::SectionMeasurement m = measure_exact_cut(cut, config, false);
      if (!m.features.defined(driven) || m.tangent()) return std::nullopt;
      const servo::FeatureVector error =
          servo::masked(servo::feature_error(m.features.s, planes[p].s_desired, config.feature_set), driven);
      worst = std::max(worst, servo::masked(servo::normalized_feature_error(error, planes[p].s_desired), driven)
                                  .lpNorm<Eigen::Infinity>());
      rows[p] = {servo::choose_interaction(config.interaction, m.L, planes[p].L_desired) *
                     servo::adjoint(planes[p].X_SP.inverse()),
                 error, planes[p].s_desired};
    }
    if (worst < kConvergedError) return X_OS;
    // One plane: the paper's law, as Episode::law_command takes it (SceneLaw); several: stacked.
    const servo::ControlCommand command = rows.size() == 1
                                              ? servo::velocity_command(rows[0].L_hat_S, rows[0].error, config.law)
                                              : stacked_plane_command(config.law, rows);
    if (command.singular) return std::nullopt;
    X_OS = X_OS * servo::twist_exp(command.velocity, kVirtualStep / config.law.gain);
  }
  return std::nullopt;
}

ModelSearchResult search_model(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                               const SceneConfig& config, const std::vector<SearchPlane>& planes,
                               const Eigen::Isometry3d& X_OS_start, std::uint64_t seed) {
  const SceneConfig::ModelSearch& search = config.model_search;
  // The seed xor "search" in ASCII: a stream apart from the episode's other draws of that seed.
  std::mt19937_64 rng(seed ^ 0x736561726368ull);
  ModelSearchResult result;
  double nearest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < search.starts; ++k) {
    servo::Vector6d delta = servo::Vector6d::Zero();
    if (k > 0) delta << uniform_in_ball(rng, search.translation), uniform_in_ball(rng, search.rotation);
    const std::optional<Eigen::Isometry3d> end =
        virtual_servo(slicer, placement, config, planes, X_OS_start * servo::pose_from_vector(delta), search.iterations);
    ++result.runs;
    if (!end) continue;
    ++result.converged;
    const servo::PoseError from_start = servo::pose_error(*end, X_OS_start);
    const double distance = from_start.position_norm() / search.translation + from_start.rotation_norm() / search.rotation;
    if (distance < nearest) nearest = distance, result.pose = *end;
  }
  return result;
}

}  // namespace usvs::bench
