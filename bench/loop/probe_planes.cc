#include "bench/loop/probe_planes.h"

#include "bench/scene/seeds.h"
#include "servo/se3.h"

namespace usvs::bench {

ImagePlane::ImagePlane(const Eigen::Isometry3d& X_SP, std::unique_ptr<Sensor> sensor, const servo::FeatureSet& set)
    : X_SP(X_SP), Ad_PS(servo::adjoint(X_SP.inverse())), sensor(std::move(sensor)), desired_mean(set) {}

std::uint64_t plane_sensor_seed(std::uint64_t episode_seed, int index) {
  return splitmix64(episode_seed ^ splitmix64(static_cast<std::uint64_t>(index - 1)));
}

std::optional<SectionFailure> observe_plane(ImagePlane& plane, int index, const sim::MeshSlicer& slicer,
                                            const Eigen::Isometry3d& X_OS, const SceneConfig& config, bool tracked,
                                            const PlaneNormals& normals) {
  const std::string name = "plane " + std::to_string(index) + ": ";
  const sim::PlaneSection& cut = plane.tracker.cut(slicer, X_OS * plane.X_SP, config, tracked);
  // The intensity-based law reads the plane's grey levels whatever its section does: no section,
  // moment or normal of the plane is its failure (the moments only score).
  if (config.law_features == LawFeatures::intensity) {
    plane.sensor->sense(X_OS * plane.X_SP, cut, &plane.truth);
    plane.measurement = unusable_section(cut, config, plane.target_components)
                            ? servo::SectionMeasurement{}
                            : measure_exact_cut(cut, config, false);
    return std::nullopt;
  }
  // As on the probe's main plane: a B-mode image decides for itself (Sensor::decides_from_image).
  if (!plane.sensor->decides_from_image())
    if (auto failure = unusable_section(cut, config, plane.target_components)) {
      failure->reason = name + failure->reason;
      return failure;
    }
  const Observation observation = plane.sensor->sense(X_OS * plane.X_SP, cut, &plane.truth);
  if (!observation.usable()) return SectionFailure{*observation.failure, name + observation.reason};
  plane.polar = observation.polar;
  if (normals.source == PlaneNormals::Source::estimated) {
    plane.measurement = plane.model_free_normals->measure(plane.polar, cut, normals.X_BP, false);
  } else {
    plane.measurement = measure_with_model_normals(*plane.sensor, observation, plane.truth, cut, config, false);
    if (normals.model && normals.source == PlaneNormals::Source::mesh)
      plane.measurement = with_model_interaction(
          plane.measurement, model_section(slicer, *normals.model, X_OS * plane.X_SP, config.probe), cut, config, false);
  }
  if (plane.sensor->polar()) start_next_rays_at_centre(*plane.sensor, plane.measurement.features);
  if (!plane.measurement.features.defined(config.law.features))
    return SectionFailure{EpisodeStatus::undefined_feature,
                          name + plane.measurement.features.undefined_explanation(config.law.features, config.feature_set)};
  if (normals.source != PlaneNormals::Source::none && plane.measurement.tangent())
    return SectionFailure{EpisodeStatus::undefined_feature,
                          name + undefined_interaction_reason(observation, plane.truth,
                                                              normals.source == PlaneNormals::Source::mesh)};
  return std::nullopt;
}

servo::ControlCommand stacked_plane_command(const servo::ControlLawParameters& law, const std::vector<PlaneRows>& planes) {
  const servo::FeatureMask& features = law.features;
  const int rows = static_cast<int>(features.count() * planes.size());
  Eigen::MatrixXd L(rows, 6);
  Eigen::VectorXd e(rows), w(rows);
  int row = 0;
  for (const PlaneRows& plane : planes) {
    const servo::FeatureVector weights = servo::normalized_feature_error(servo::FeatureVector::Ones(), plane.s_desired);
    for (int f = 0; f < servo::kFeatureCount; ++f) {
      if (!features[f]) continue;
      L.row(row) = plane.L_hat_S.row(f), e[row] = plane.error[f], w[row] = weights[f];
      ++row;
    }
  }
  return servo::stacked_velocity_command(L, e, w, law);
}

servo::ControlCommand multi_plane_command(const SceneConfig& config, const servo::Matrix6d& L_current,
                                          const servo::Matrix6d& L_desired, const servo::FeatureVector& error,
                                          const servo::FeatureVector& s_desired, const std::vector<ImagePlane>& planes) {
  std::vector<PlaneRows> rows;
  rows.reserve(planes.size() + 1);
  rows.push_back({servo::choose_interaction(config.interaction, L_current, L_desired), error, s_desired});
  for (const ImagePlane& plane : planes)
    rows.push_back({servo::choose_interaction(config.interaction, plane.measurement.L, plane.L_desired) * plane.Ad_PS,
                    config.compensation ? servo::FeatureVector(plane.error + plane.feedforward_term) : plane.error,
                    plane.s_desired});
  return stacked_plane_command(config.law, rows);
}

}  // namespace usvs::bench
