// servo.law = intensity in the episode: the intensity-based law (servo/intensity/intensity_law.h)
// fed by the B-mode image sensor. At the target, I* is the mean of the smoothed images over
// sensing.desired_average_frames and L(I*) comes from the first of them and its two parallel
// frames (servo.intensity.parallel_offset_mm); each servo image then gives I, and, for the
// current and mean choices of servo.interaction, its own parallel frames and L(I) (three frames
// an image instead of one). The features' pixels are fixed at the target: every pixel whose
// smoothing footprint is in the field of view, every servo.intensity.stride-th.
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "bench/loop/sensing.h"
#include "bench/scene/scene.h"
#include "servo/intensity/intensity_features.h"
#include "servo/intensity/intensity_law.h"

namespace usvs::bench {

class IntensityServo {
 public:
  explicit IntensityServo(const SceneConfig& config);

  // One image at the target (the sensor's last), of `frames` averaged into I*.
  void add_target_image(BmodeImageSensor& sensor, int frames);
  // After the target's images: L(I*) from the first image and its parallel frames at X_OS.
  void finish_target(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS);
  // The current and mean choices: the servo image's parallel frames at X_OS, which the next
  // observe() reads (rendered apart so that the episode times them as sensing).
  void render_parallel_frames(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS);
  // A servo image (the sensor's last): the law's command and step.
  void observe(const BmodeImageSensor& sensor);

  const servo::IntensityLaw& law() const { return law_; }
  // The convergence test's measure: the law's Gauss-Newton step, translation [m] and rotation
  // times the law's rotation_length [m].
  servo::Vector6d settling_step() const;
  int features() const { return grid_.size(); }

 private:
  servo::IntensityField smoothed(const servo::GrayImage& image) const;
  struct ParallelFields {
    servo::IntensityField minus, plus;
  };
  ParallelFields parallel_fields(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS) const;

  const SceneConfig& config_;
  servo::IntensitySampling sampling_;
  servo::IntensityGrid grid_;
  servo::IntensityLaw law_;
  Eigen::VectorXd target_sum_;
  std::optional<servo::IntensityField> first_target_;
  std::optional<ParallelFields> parallel_;  // the current servo image's
};

}  // namespace usvs::bench
