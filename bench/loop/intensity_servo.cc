#include "bench/loop/intensity_servo.h"

#include <stdexcept>

namespace usvs::bench {

IntensityServo::IntensityServo(const SceneConfig& config)
    : config_(config), sampling_{.blur_pixels = config.intensity.blur / config.probe.pixel_size,
                                 .stride = config.intensity.stride} {
  offsets_.push_back(config.intensity.parallel_offset);
  if (config.intensity.wide_parallel_offset > 0) offsets_.push_back(config.intensity.wide_parallel_offset);
  for (size_t k = 0; k < offsets_.size(); ++k) laws_.emplace_back(config.law, config.interaction);
  stage_ = static_cast<int>(offsets_.size()) - 1;
}

servo::IntensityField IntensityServo::smoothed(const servo::GrayImage& image) const {
  return servo::smoothed_intensity(image, sampling_.blur_pixels);
}

void IntensityServo::add_target_image(BmodeImageSensor& sensor, int frames) {
  const servo::IntensityField field = smoothed(*sensor.image());
  if (!first_target_) {
    grid_ = servo::IntensityGrid(sensor.view_mask(), sampling_);
    target_sum_.setZero(grid_.size());
    first_target_ = field;
  }
  target_sum_ += grid_.intensities(field) / frames;
}

IntensityServo::ParallelImages IntensityServo::parallel_images(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS,
                                                               double offset) const {
  return {sensor.parallel_image(X_OS, -offset), sensor.parallel_image(X_OS, offset), offset};
}

Eigen::MatrixXd IntensityServo::interaction(const servo::IntensityField& at, const ParallelImages& parallel) const {
  return grid_.interaction(at, smoothed(parallel.minus), smoothed(parallel.plus), parallel.offset);
}

void IntensityServo::finish_target(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  if (!first_target_) throw std::logic_error("IntensityServo::finish_target: no image at the target");
  for (size_t k = 0; k < offsets_.size(); ++k)
    laws_[k].set_target(target_sum_, interaction(*first_target_, parallel_images(sensor, X_OS, offsets_[k])));
  first_target_.reset();
}

void IntensityServo::render_parallel_frames(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  parallel_ = parallel_images(sensor, X_OS, parallel_offset());
}

void IntensityServo::observe(const BmodeImageSensor& sensor) {
  servo::IntensityLaw& law = laws_[stage_];
  const servo::IntensityField field = smoothed(*sensor.image());
  const Eigen::VectorXd I = grid_.intensities(field);
  if (!law.needs_current_interaction()) {
    law.observe(I);
    return;
  }
  if (!parallel_) throw std::logic_error("IntensityServo::observe: the current and mean choices need the parallel frames");
  const Eigen::MatrixXd L = interaction(field, *parallel_);
  parallel_.reset();
  law.observe(I, &L);
}

servo::Vector6d IntensityServo::settling_step() const {
  servo::Vector6d step = law().step();
  step.tail<3>() *= config_.law.rotation_length;
  return step;
}

void IntensityServo::refine(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  if (stage_ == 0) throw std::logic_error("IntensityServo::refine: the law already uses the narrow L");
  --stage_;
  if (law().needs_current_interaction()) render_parallel_frames(sensor, X_OS);
  observe(sensor);
}

}  // namespace usvs::bench
