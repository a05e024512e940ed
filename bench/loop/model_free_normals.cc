#include "bench/loop/model_free_normals.h"

#include <optional>
#include <utility>

#include "sim/imaging/section_components.h"

namespace usvs::bench {

namespace {

// The curves' normals at every sample of `polar` (its in-plane tangent from the whole contour: a
// sample beside the view's border keeps its true neighbours, and an edge that crosses the border
// keeps a normal at both ends; a zero one would count as tangent to the image), and the moments and
// L of the contour with them (eq. 41, 25-26), clipped to the view as the scene says (polar_section).
servo::SectionMeasurement measure_with_curves(const servo::NormalEstimator& curves, const servo::PolarContour& polar,
                                              const Eigen::Isometry3d& X_BP, const SceneConfig& config, bool redundant,
                                              std::vector<Eigen::Vector3d>* normals = nullptr) {
  std::vector<Eigen::Vector3d> estimated = curves.normals(polar, X_BP);
  const servo::SectionMeasurement out =
      servo::measure_section(polar_section(polar, &estimated, config), config.feature_set, redundant);
  if (normals) *normals = std::move(estimated);
  return out;
}

}  // namespace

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
    // Under sensing.partial_view "clip" only the samples in view teach the curves.
    if (config_->clip_to_view) curves_->update(samples_in_view(polar, *config_), X_BP);
    else curves_->update(polar, X_BP);
    std::vector<Eigen::Vector3d> estimated;
    const servo::SectionMeasurement out =
        measure_with_curves(*curves_, polar, X_BP, *config_, redundant, negated_cosines ? &estimated : nullptr);
    if (negated_cosines && truth)
      for (size_t k = 0; k < polar.samples.size() && k < estimated.size() && k < truth->surface_normals.size(); ++k)
        if (polar.samples[k].valid && estimated[k].squaredNorm() > 0 &&
            truth->surface_normals[k].squaredNorm() > 0)
          negated_cosines->push_back(-servo::normal_cosine(estimated[k], truth->surface_normals[k]));
    return out;
  }
  servo::Section seen = observed_section(polar, cut);
  if (config_->estimator.recursive) patch_->add(seen, X_BP);
  if (!negated_cosines || !truth)
    return servo::measure_section(patch_->with_normals(std::move(seen), X_BP), config_->feature_set, redundant);
  const servo::Section estimated = patch_->with_normals(seen, X_BP);
  // The mesh's normals on the same segments: the cut's own (exact sensing, still in `seen`), or the
  // polar polygon's with the truth's per-ray normals.
  std::optional<servo::Section> polar_truth;
  if (!polar.samples.empty()) polar_truth = polar_section(polar, &truth->surface_normals, *config_);
  const servo::Section& exact = polar_truth ? *polar_truth : seen;
  for (size_t c = 0; c < estimated.size() && c < exact.size(); ++c)
    for (size_t k = 0; k < estimated[c].normals.size() && k < exact[c].normals.size(); ++k)
      if (!estimated[c].border_segment(k) && estimated[c].normals[k].squaredNorm() > 0 &&
          exact[c].normals[k].squaredNorm() > 0)
        negated_cosines->push_back(-servo::normal_cosine(estimated[c].normals[k], exact[c].normals[k]));
  return servo::measure_section(estimated, config_->feature_set, redundant);
}

std::optional<servo::SectionMeasurement> ModelFreeNormals::desired_if_changed(bool redundant) {
  const std::uint64_t revision = curves_ ? curves_->revision() : patch_->revision();
  if (desired_revision_ == revision) return std::nullopt;
  desired_revision_ = revision;
  if (curves_) return measure_with_curves(*curves_, target_polar_, X_B_target_, *config_, redundant);
  return servo::measure_section(patch_->with_normals(target_section_, X_B_target_), config_->feature_set, redundant);
}

}  // namespace usvs::bench
