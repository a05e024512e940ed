#include "bench/loop/sensing.h"

#include "sim/imaging/imager.h"
#include "sim/imaging/section_components.h"

namespace usvs::bench {

std::optional<SectionFailure> unusable_section(const sim::PlaneSection& section, const SceneConfig& config,
                                               int target_components) {
  if (section.empty()) return SectionFailure{EpisodeStatus::target_lost, "the image plane no longer cuts the object"};
  if (!config.clip_to_view && !sim::section_in_view(section.contours, config.probe))
    return SectionFailure{EpisodeStatus::out_of_view, "the section left the probe's field of view"};
  if (config.section_components() == SectionComponents::one && target_components > 0 && static_cast<int>(section.contours.size()) > target_components)
    return SectionFailure{EpisodeStatus::section_split, "the section split into " + std::to_string(section.contours.size()) +
                                                            " components (" + std::to_string(target_components) +
                                                            " at the target)"};
  return std::nullopt;
}

namespace {

// The samples' surface normals (what the sampled cut carries: the mesh's) moved out of the
// observation into the truth record.
void move_normals_to_truth(servo::PolarContour& polar, SensedTruth* truth) {
  if (truth) truth->surface_normals.resize(polar.samples.size());
  for (size_t k = 0; k < polar.samples.size(); ++k) {
    if (truth) truth->surface_normals[k] = polar.samples[k].surface_normal;
    polar.samples[k].surface_normal.setZero();
  }
}

}  // namespace

servo::SectionMeasurement measure_exact_cut(const sim::PlaneSection& cut, const SceneConfig& config, bool redundant) {
  if (!config.clip_to_view) return servo::measure_section(cut.contours, config.feature_set, redundant);
  return servo::measure_section(sim::clip_to_view(cut.contours, config.probe), config.feature_set, redundant);
}

servo::Section polar_section(const servo::PolarContour& polar, const std::vector<Eigen::Vector3d>* normals,
                             const SceneConfig& config) {
  servo::Section section = servo::section_of(polar.polygon(normals));
  return config.clip_to_view ? sim::clip_to_view(section, config.probe) : section;
}

servo::PolarContour samples_in_view(const servo::PolarContour& polar, const SceneConfig& config) {
  servo::PolarContour seen = polar;
  if (config.clip_to_view)
    for (servo::PolarSample& sample : seen.samples) sample.valid = sample.valid && config.probe.contains(sample.point);
  return seen;
}

servo::SectionMeasurement measure_with_model_normals(const Sensor& sensor, const Observation& observation,
                                                     const SensedTruth& truth, const sim::PlaneSection& cut,
                                                     const SceneConfig& config, bool redundant) {
  if (!sensor.polar()) return measure_exact_cut(cut, config, redundant);
  return servo::measure_section(polar_section(observation.polar, &truth.surface_normals, config), config.feature_set,
                                redundant);
}

void start_next_rays_at_centre(Sensor& sensor, const servo::Features& f) {
  sensor.set_next_origin(f.defined(servo::kXg) && f.defined(servo::kYg)
                             ? std::optional<Eigen::Vector2d>(Eigen::Vector2d(f.s[servo::kXg], f.s[servo::kYg]))
                             : std::nullopt);
}

std::string undefined_interaction_reason(const Observation& observation, const SensedTruth& truth, bool model_normals) {
  int seen = 0, missed = 0;
  if (model_normals)
    for (std::size_t k = 0; k < observation.polar.samples.size() && k < truth.surface_normals.size(); ++k)
      if (observation.polar.samples[k].valid) ++seen, missed += truth.surface_normals[k].squaredNorm() == 0;
  if (missed > 0)
    return "the known model's section misses " + std::to_string(missed) + " of the contour's " + std::to_string(seen) +
           " rays: no model normal there";
  return "the surface is tangent to the image plane along the contour";
}

void require_three_points(Observation& out) {
  if (out.polar.valid_count() >= 3) return;
  out.failure = EpisodeStatus::target_lost;
  out.reason = "fewer than three contour points were seen";
}

PolarSensor::PolarSensor(const SceneConfig& config, std::uint64_t seed)
    : rays_(config.polar_angles), smoothing_half_window_(config.smoothing_half_window),
      noise_(config.noise, seed, config.polar_angles) {}

Observation PolarSensor::sense(const Eigen::Isometry3d&, const sim::PlaneSection& cut, SensedTruth* truth) {
  Observation out;
  out.polar = origin_ ? servo::sample_polar(cut.contours, rays_, *origin_) : servo::sample_polar(cut.contours, rays_);
  move_normals_to_truth(out.polar, truth);
  if (!out.polar.star_shaped) ++non_star_frames_;
  noise_.apply(out.polar);
  servo::smooth_polar(out.polar, rays_, smoothing_half_window_);
  require_three_points(out);
  return out;
}

BmodeSensor::BmodeSensor(const SceneModel& model, std::uint64_t seed)
    : slicer_(model.slicer), rays_(model.config.polar_angles), smoothing_half_window_(model.config.smoothing_half_window),
      bmode_(model.config.bmode, model.config.probe, seed, model.world->structure_slicers()) {}

// Only the image ends the episode: the snake loses the organ (contour_lost), or its contour runs
// along the beams' edge (out_of_view). The true section is read for the first image's seed alone.
Observation BmodeSensor::sense(const Eigen::Isometry3d& X_OS, const sim::PlaneSection& cut, SensedTruth* truth) {
  Observation out;
  if (!bmode_.tracking(origin_) && cut.empty()) {
    // The first image (or the first after a jump): a user outlines or clicks an organ that is there.
    out.failure = EpisodeStatus::target_lost;
    out.reason = "the image plane cuts no object to seed the snake on";
    return out;
  }
  // The snake on the B-mode image replaces the true samples and their noise model.
  out.polar = bmode_.sense(slicer_, X_OS, cut.contours, rays_, origin_, out.snake,
                           truth ? &truth->surface_normals : nullptr);
  if (out.snake.status != servo::SnakeStatus::ok) {
    out.failure = EpisodeStatus::contour_lost;
    out.reason = BmodeSensing::lost_contour_reason(out.snake, rays_.count());
    return out;
  }
  // (sensing.partial_view clip needs exact contours: a B-mode scene always fails a section at the edge.)
  if (out.snake.at_view_edge) {
    out.failure = EpisodeStatus::out_of_view;
    out.reason = BmodeSensing::kOutOfViewReason;
    return out;
  }
  servo::smooth_polar(out.polar, rays_, smoothing_half_window_);
  require_three_points(out);
  return out;
}

BmodeImageSensor::BmodeImageSensor(const SceneModel& model, std::uint64_t seed)
    : slicer_(model.slicer), bmode_(model.config.bmode, model.config.probe, seed, model.world->structure_slicers()) {}

// The law reads the image whatever the organ's section does (the tissue around it has grey levels
// too): nothing but the image ends its episode, as nothing else would end a robot's.
Observation BmodeImageSensor::sense(const Eigen::Isometry3d& X_OS, const sim::PlaneSection&, SensedTruth*) {
  render(X_OS);
  return {};
}

void BmodeImageSensor::render(const Eigen::Isometry3d& X_OS) {
  bmode_.render_image(slicer_, X_OS);
  image_frame_ = static_cast<long>(bmode_.frames_rendered()) - 1;
}

servo::GrayImage BmodeImageSensor::parallel_image(const Eigen::Isometry3d& X_OS, double offset) {
  return bmode_.render_aside(slicer_, X_OS * Eigen::Translation3d(0, 0, offset));
}

const servo::ViewMask& BmodeImageSensor::view_mask() {
  if (!view_) view_ = bmode_.view_mask(bmode_.image());
  return *view_;
}

std::unique_ptr<Sensor> make_sensor(const SceneModel& model, std::uint64_t seed) {
  const SceneConfig& config = model.config;
  if (config.law_features == LawFeatures::intensity) return std::make_unique<BmodeImageSensor>(model, seed);
  if (config.contour == ContourSensing::exact) return std::make_unique<ExactContourSensor>();
  if (config.sensing_source == SensingSource::bmode) return std::make_unique<BmodeSensor>(model, seed);
  return std::make_unique<PolarSensor>(config, seed);
}

}  // namespace usvs::bench
