#include "bench/loop/model_free_normals.h"

#include "sim/imaging/section_components.h"

namespace usvs::bench {

ModelFreeNormals::ModelFreeNormals(const SceneConfig& config) : config_(&config) {
  if (config.estimator_method == EstimatorMethod::curves) curves_.emplace(config.polar_angles, config.estimator);
  else patch_.emplace(config.surface_patch);
}

servo::Section ModelFreeNormals::observed_section(const servo::PolarContour& polar, const sim::PlaneSection& cut) const {
  // Polar sensing: the samples' polygon (polar_section clips it); exact: the cut, its part in view.
  if (!polar.samples.empty()) return polar_section(polar, nullptr, *config_);
  return config_->clip_to_view ? sim::clip_to_view(cut.contours, config_->probe) : cut.contours;
}

void ModelFreeNormals::keep_target(const servo::PolarContour& polar, const sim::PlaneSection& cut,
                                   const Eigen::Isometry3d& X_BP) {
  X_B_target_ = X_BP;
  desired_revision_.reset();
  if (curves_) target_polar_ = polar;
  else target_section_ = observed_section(polar, cut);
}

void ModelFreeNormals::learn(const servo::PolarContour& polar, const sim::PlaneSection& cut, const Eigen::Isometry3d& X_BP) {
  if (curves_) curves_->observe(samples_in_view(polar, *config_), X_BP);
  else patch_->add(observed_section(polar, cut), X_BP);
}

void ModelFreeNormals::finish_learning() {
  if (curves_) curves_->initialize();
}

servo::SectionMeasurement ModelFreeNormals::measure(const servo::PolarContour& polar, const sim::PlaneSection& cut,
                                                    const Eigen::Isometry3d& X_BP, bool redundant,
                                                    const SensedTruth* truth, std::vector<double>* negated_cosines) {
  if (curves_) {
    std::vector<Eigen::Vector3d> estimated;
    const servo::SectionMeasurement out = measure_with_estimated_normals(
        *curves_, polar, X_BP, *config_, redundant, negated_cosines ? &estimated : nullptr);
    if (negated_cosines && truth)
      for (size_t k = 0; k < polar.samples.size() && k < estimated.size() && k < truth->surface_normals.size(); ++k)
        if (polar.samples[k].valid && estimated[k].squaredNorm() > 0 &&
            truth->surface_normals[k].squaredNorm() > 0)
          negated_cosines->push_back(-servo::normal_cosine(estimated[k], truth->surface_normals[k]));
    return out;
  }
  const servo::Section seen = observed_section(polar, cut);
  if (config_->estimator.recursive) patch_->add(seen, X_BP);
  const servo::Section estimated = patch_->with_normals(seen, X_BP);
  if (negated_cosines && truth) {
    // The mesh's normals on the same segments: the cut's own (exact sensing), or the polar
    // polygon's with the truth's per-ray normals.
    const servo::Section exact = polar.samples.empty()
                                     ? seen
                                     : polar_section(polar, &truth->surface_normals, *config_);
    for (size_t c = 0; c < estimated.size() && c < exact.size(); ++c)
      for (size_t k = 0; k < estimated[c].normals.size() && k < exact[c].normals.size(); ++k)
        if (!estimated[c].border_segment(k) && estimated[c].normals[k].squaredNorm() > 0 &&
            exact[c].normals[k].squaredNorm() > 0)
          negated_cosines->push_back(-servo::normal_cosine(estimated[c].normals[k], exact[c].normals[k]));
  }
  return servo::measure_section(estimated, config_->feature_set, redundant);
}

std::optional<servo::SectionMeasurement> ModelFreeNormals::desired_if_changed(bool redundant) {
  const std::uint64_t revision = curves_ ? curves_->revision() : patch_->revision();
  if (desired_revision_ == revision) return std::nullopt;
  desired_revision_ = revision;
  if (curves_) return estimated_desired_measurement(*curves_, target_polar_, X_B_target_, *config_, redundant);
  return servo::measure_section(patch_->with_normals(target_section_, X_B_target_), config_->feature_set, redundant);
}

}  // namespace usvs::bench
