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

Eigen::MatrixXd IntensityServo::interaction_at(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS,
                                               const servo::IntensityField& at) {
  const double d = config_.intensity.parallel_offset;
  const servo::IntensityField minus = smoothed(sensor.parallel_image(X_OS, -d));
  const servo::IntensityField plus = smoothed(sensor.parallel_image(X_OS, d));
  return grid_.interaction(at, minus, plus, d);
}

void IntensityServo::finish_target(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  if (!first_target_) throw std::logic_error("IntensityServo::finish_target: no image at the target");
  law_.set_target(target_sum_, interaction_at(sensor, X_OS, *first_target_));
  first_target_.reset();
}

void IntensityServo::observe(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) {
  const servo::IntensityField field = smoothed(*sensor.image());
  const Eigen::VectorXd I = grid_.intensities(field);
  if (!law_.needs_current_interaction()) {
    law_.observe(I);
    return;
  }
  const Eigen::MatrixXd L = interaction_at(sensor, X_OS, field);
  law_.observe(I, &L);
}

servo::Vector6d IntensityServo::settling_step() const {
  servo::Vector6d step = law_.step();
  step.tail<3>() *= config_.law.rotation_length;
  return step;
}

}  // namespace usvs::bench
