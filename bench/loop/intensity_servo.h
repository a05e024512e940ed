// servo.law = intensity in the episode: the intensity-based law (servo/intensity/intensity_law.h)
// fed by the B-mode image sensor. At the target, I* is the mean of the smoothed images over
// sensing.desired_average_frames and L(I*) comes from the first of them and its two parallel
// frames (servo.intensity.parallel_offset_mm); each servo image then gives I, and, for the
// current and mean choices of servo.interaction, its own parallel frames and L(I) (three frames
// an image instead of one). The features' pixels are fixed at the target: every pixel whose
// smoothing footprint is in the field of view, every servo.intensity.stride-th.
//
// Wide to narrow (servo.intensity.wide_parallel_offset_mm > 0): a second L(I*), from parallel
// frames farther apart, that the law starts with. Its gz is a secant over the tissue's
// structure rather than a tangent of the speckle that decorrelates within a millimetre out of
// the plane, so its Gauss-Newton steps point home from farther away, though they settle less
// precisely. refine() hands over to the narrow L(I*), whose step then decides convergence.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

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
  // After the target's images: L(I*) from the first image and its parallel frames at X_OS (for
  // each parallel offset).
  void finish_target(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS);
  // The current and mean choices: the servo image's parallel frames at X_OS (the law's offset),
  // which observe() reads (rendered apart so that the episode times them as sensing).
  void render_parallel_frames(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS);
  // A servo image (the sensor's last): the law's command and step.
  void observe(const BmodeImageSensor& sensor);

  // The law in use: the wide L's until refine(), then the narrow one's.
  const servo::IntensityLaw& law() const { return laws_[stage_]; }
  // The narrow law (servo.intensity.parallel_offset_mm): the one that converges, whose L(I*) says
  // what the pose's observability is.
  const servo::IntensityLaw& narrow_law() const { return laws_.front(); }
  // The convergence test's measure: the law's Gauss-Newton step, translation [m] and rotation
  // times the law's rotation_length [m].
  servo::Vector6d settling_step() const;
  int features() const { return grid_.size(); }

  // Wide to narrow: whether the law uses the wide L(I*), and the hand-over. The narrow law then
  // observes the servo image just read, so the image's command is its (the current and mean
  // choices render that image's narrow parallel frames at X_OS first).
  bool wide() const { return stage_ > 0; }
  void refine(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS);
  // The parallel offset of the law in use [m].
  double parallel_offset() const { return offsets_[stage_]; }

 private:
  struct ParallelImages {
    servo::GrayImage minus, plus;
    double offset = 0;  // [m]
  };
  servo::IntensityField smoothed(const servo::GrayImage& image) const;
  ParallelImages parallel_images(BmodeImageSensor& sensor, const Eigen::Isometry3d& X_OS, double offset) const;
  Eigen::MatrixXd interaction(const servo::IntensityField& at, const ParallelImages& parallel) const;

  const SceneConfig& config_;
  servo::IntensitySampling sampling_;
  servo::IntensityGrid grid_;
  std::vector<double> offsets_;            // the parallel offsets [m], the narrow one first
  std::vector<servo::IntensityLaw> laws_;  // one per offset
  int stage_ = 0;                          // the law in use: the widest at the start
  Eigen::VectorXd target_sum_;
  std::optional<servo::IntensityField> first_target_;
  std::optional<ParallelImages> parallel_;  // the current servo image's, until observed
};

}  // namespace usvs::bench
