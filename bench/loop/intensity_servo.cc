#include "bench/loop/intensity_servo.h"

#include <stdexcept>

namespace usvs::bench {

IntensityServo::IntensityServo(const SceneConfig& config)
    : config_(config), sampling_{.blur_pixels = config.intensity.blur / config.probe.pixel_size,
                                 .stride = config.intensity.stride},
      law_(config.law, config.interaction) {}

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

IntensityServo::ParallelFields IntensityServo::parallel_fields(BmodeImageSensor& sensor,
                                                               const Eigen::Isometry3d& X_OS) const {
  const double d = config_.intensity.parallel_offset;
  return {smoothed(sensor.parallel_image(X_OS, -d)), smoothed(sensor.parallel_image(X_OS, d))};
}

void IntensityServo::finish_target(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  if (!first_target_) throw std::logic_error("IntensityServo::finish_target: no image at the target");
  const ParallelFields at_target = parallel_fields(sensor, X_OS);
  law_.set_target(target_sum_, grid_.interaction(*first_target_, at_target.minus, at_target.plus,
                                                 config_.intensity.parallel_offset));
  first_target_.reset();
}

void IntensityServo::render_parallel_frames(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  parallel_ = parallel_fields(sensor, X_OS);
}

void IntensityServo::observe(const BmodeImageSensor& sensor) {
  const servo::IntensityField field = smoothed(*sensor.image());
  const Eigen::VectorXd I = grid_.intensities(field);
  if (!law_.needs_current_interaction()) {
    law_.observe(I);
    return;
  }
  if (!parallel_) throw std::logic_error("IntensityServo::observe: the current and mean choices need the parallel frames");
  const Eigen::MatrixXd L = grid_.interaction(field, parallel_->minus, parallel_->plus, config_.intensity.parallel_offset);
  parallel_.reset();
  law_.observe(I, &L);
}

servo::Vector6d IntensityServo::settling_step() const {
  servo::Vector6d step = law_.step();
  step.tail<3>() *= config_.law.rotation_length;
  return step;
}

}  // namespace usvs::bench
