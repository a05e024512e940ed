// servo.law = intensity in the episode: the intensity-based law (servo/intensity/intensity_law.h)
// fed by the B-mode image sensor of every image plane of the probe. At the target, I* is the mean
// of the smoothed images over sensing.desired_average_frames and L(I*) comes from the first of
// them and its two parallel frames (servo.intensity.parallel_offset_mm); each servo image then
// gives I, and, for the current and mean choices of servo.interaction, its own parallel frames and
// L(I) (three frames an image instead of one). The features' pixels are fixed at the target: every
// pixel whose smoothing footprint is in the field of view, every servo.intensity.stride-th.
//
// Several planes (probe.planes biplane, triplane; Nadeau & Krupa 2013, section V, servo a probe on
// its orthogonal planes): each plane's pixels are features of their own, with that plane's L
// (from its own image and parallel frames), in the probe's twist through the plane's adjoint,
// L_P Ad(X_PS) (servo/se3.h); all rows stacked drive the one twist in the least squares. A second
// plane sees the first one's out-of-plane motion in its own plane, through its image's gradient
// rather than the speckle's decorrelation between parallel frames.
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
#include "servo/se3.h"

namespace usvs::bench {

// One image plane the law reads: its sensor (which renders the plane's image when the episode
// observes it) and its pose in the probe frame (the identity for the probe's own).
struct IntensityView {
  BmodeImageSensor* sensor = nullptr;
  Eigen::Isometry3d X_SP = Eigen::Isometry3d::Identity();
};

class IntensityServo {
 public:
  // `views`: the probe's own plane first, then the others (none on a single-plane probe).
  IntensityServo(const SceneConfig& config, std::vector<IntensityView> views);

  // One image per plane at the target (each sensor's last), of `frames` averaged into I*.
  void add_target_image(int frames);
  // After the target's images: L(I*) from each plane's first image and its parallel frames, the
  // probe at X_OS (for each parallel offset).
  void finish_target(const Eigen::Isometry3d& X_OS);
  // The current and mean choices: the servo image's parallel frames on every plane, the probe at
  // X_OS (the law's offset), which observe() reads (rendered apart so that the episode times them
  // as sensing).
  void render_parallel_frames(const Eigen::Isometry3d& X_OS);
  // A servo image (every sensor's last): the law's command and step.
  void observe();

  // The law in use: the wide L's until refine(), then the narrow one's.
  const servo::IntensityLaw& law() const { return laws_[stage_]; }
  // The narrow law (servo.intensity.parallel_offset_mm): the one that converges, whose L(I*) says
  // what the pose's observability is.
  const servo::IntensityLaw& narrow_law() const { return laws_.front(); }
  // The convergence test's measure: the law's Gauss-Newton step, translation [m] and rotation
  // times the law's rotation_length [m].
  servo::Vector6d settling_step() const;
  // Feature pixels over every plane.
  int features() const;

  // Wide to narrow: whether the law uses the wide L(I*), and the hand-over. The narrow law then
  // observes the servo image just read, so the image's command is its (the current and mean
  // choices render that image's narrow parallel frames at X_OS first).
  bool wide() const { return stage_ > 0; }
  void refine(const Eigen::Isometry3d& X_OS);
  // The parallel offset of the law in use [m].
  double parallel_offset() const { return offsets_[stage_]; }

 private:
  struct ParallelImages {
    servo::GrayImage minus, plus;
    double offset = 0;  // [m]
  };
  struct Plane {
    IntensityView view;
    servo::Matrix6d Ad_PS;  // its twist from the probe's: V_P = Ad_PS V_S
    servo::IntensityGrid grid;
    Eigen::VectorXd target_sum;
    std::optional<servo::IntensityField> first_target;
    std::optional<ParallelImages> parallel;  // the current servo image's, until observed
  };
  servo::IntensityField smoothed(const servo::GrayImage& image) const;
  ParallelImages parallel_images(const Plane& plane, const Eigen::Isometry3d& X_OS, double offset) const;
  // The plane's rows of L at `at` in the probe's twist.
  Eigen::MatrixXd interaction(const Plane& plane, const servo::IntensityField& at, const ParallelImages& parallel) const;

  const SceneConfig& config_;
  servo::IntensitySampling sampling_;
  std::vector<Plane> planes_;
  std::vector<double> offsets_;            // the parallel offsets [m], the narrow one first
  std::vector<servo::IntensityLaw> laws_;  // one per offset
  int stage_ = 0;                          // the law in use: the widest at the start
};

}  // namespace usvs::bench
