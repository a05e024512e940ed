#include "bench/loop/intensity_servo.h"

#include <stdexcept>

namespace usvs::bench {

IntensityServo::IntensityServo(const SceneConfig& config, std::vector<IntensityView> views)
    : config_(config), sampling_{.blur_pixels = config.intensity.blur / config.probe.pixel_size,
                                 .stride = config.intensity.stride} {
  if (views.empty()) throw std::invalid_argument("IntensityServo: no image plane");
  for (const IntensityView& view : views) {
    if (!view.sensor) throw std::invalid_argument("IntensityServo: a plane without its B-mode image sensor");
    Plane plane;
    plane.view = view;
    plane.Ad_PS = servo::adjoint(view.X_SP.inverse());
    planes_.push_back(std::move(plane));
  }
  offsets_.push_back(config.intensity.parallel_offset);
  if (config.intensity.wide_parallel_offset > 0) offsets_.push_back(config.intensity.wide_parallel_offset);
  for (size_t k = 0; k < offsets_.size(); ++k) laws_.emplace_back(config.law, config.interaction);
  stage_ = static_cast<int>(offsets_.size()) - 1;
}

servo::IntensityField IntensityServo::smoothed(const servo::GrayImage& image) const {
  return servo::smoothed_intensity(image, sampling_.blur_pixels);
}

int IntensityServo::features() const {
  int count = 0;
  for (const Plane& plane : planes_) count += plane.grid.size();
  return count;
}

void IntensityServo::add_target_image(int frames) {
  for (Plane& plane : planes_) {
    const servo::IntensityField field = smoothed(*plane.view.sensor->image());
    if (!plane.first_target) {
      plane.grid = servo::IntensityGrid(plane.view.sensor->view_mask(), sampling_);
      plane.target_sum.setZero(plane.grid.size());
      plane.first_target = field;
    }
    plane.target_sum += plane.grid.intensities(field) / frames;
  }
}

IntensityServo::ParallelImages IntensityServo::parallel_images(const Plane& plane, const Eigen::Isometry3d& X_OS,
                                                               double offset) const {
  const Eigen::Isometry3d X_OP = X_OS * plane.view.X_SP;
  return {plane.view.sensor->parallel_image(X_OP, -offset), plane.view.sensor->parallel_image(X_OP, offset), offset};
}

Eigen::MatrixXd IntensityServo::interaction(const Plane& plane, const servo::IntensityField& at,
                                            const ParallelImages& parallel) const {
  Eigen::MatrixXd L = plane.grid.interaction(at, smoothed(parallel.minus), smoothed(parallel.plus), parallel.offset);
  if (plane.view.X_SP.matrix() == Eigen::Matrix4d::Identity()) return L;  // the probe's own plane
  return L * plane.Ad_PS;
}

void IntensityServo::finish_target(const Eigen::Isometry3d& X_OS) {
  for (const Plane& plane : planes_)
    if (!plane.first_target) throw std::logic_error("IntensityServo::finish_target: no image at the target");
  const int rows = features();
  Eigen::VectorXd I_desired(rows);
  int row = 0;
  for (const Plane& plane : planes_) {
    I_desired.segment(row, plane.grid.size()) = plane.target_sum;
    row += plane.grid.size();
  }
  for (size_t k = 0; k < offsets_.size(); ++k) {
    Eigen::MatrixXd L(rows, 6);
    row = 0;
    for (const Plane& plane : planes_) {
      L.middleRows(row, plane.grid.size()) = interaction(plane, *plane.first_target, parallel_images(plane, X_OS, offsets_[k]));
      row += plane.grid.size();
    }
    laws_[k].set_target(I_desired, std::move(L));
  }
  for (Plane& plane : planes_) plane.first_target.reset();
}

void IntensityServo::render_parallel_frames(const Eigen::Isometry3d& X_OS) {
  for (Plane& plane : planes_) plane.parallel = parallel_images(plane, X_OS, parallel_offset());
}

void IntensityServo::observe() {
  servo::IntensityLaw& law = laws_[stage_];
  const int rows = features();
  Eigen::VectorXd I(rows);
  Eigen::MatrixXd L;
  if (law.needs_current_interaction()) L.resize(rows, 6);
  int row = 0;
  for (Plane& plane : planes_) {
    const servo::IntensityField field = smoothed(*plane.view.sensor->image());
    I.segment(row, plane.grid.size()) = plane.grid.intensities(field);
    if (law.needs_current_interaction()) {
      if (!plane.parallel)
        throw std::logic_error("IntensityServo::observe: the current and mean choices need the parallel frames");
      L.middleRows(row, plane.grid.size()) = interaction(plane, field, *plane.parallel);
      plane.parallel.reset();
    }
    row += plane.grid.size();
  }
  if (law.needs_current_interaction()) law.observe(I, &L);
  else law.observe(I);
}

servo::Vector6d IntensityServo::settling_step() const {
  servo::Vector6d step = law().step();
  step.tail<3>() *= config_.law.rotation_length;
  return step;
}

void IntensityServo::refine(const Eigen::Isometry3d& X_OS) {
  if (stage_ == 0) throw std::logic_error("IntensityServo::refine: the law already uses the narrow L");
  --stage_;
  if (law().needs_current_interaction()) render_parallel_frames(X_OS);
  observe();
}

}  // namespace usvs::bench
