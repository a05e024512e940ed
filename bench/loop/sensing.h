// The probe's sensing behind one interface: what an image shows the servo, given the probe pose
// and the true cut of its plane (the simulator's truth, which only the sensor reads). A new imaging
// model is one more Sensor and one line of make_sensor; the episode, the env and target-search
// call the same sense().
//   ExactContourSensor  the exact polygon of the cut (contour = exact: scenarios A and B)
//   PolarSensor         points on rays from the previous contour's centre, with the scene's
//                       seeded noise model (contour = polar: scenarios C-E)
//   BmodeSensor         the polar snake on the simulated B-mode image (sensing.source = bmode)
//   BmodeImageSensor    the B-mode image alone, for a law on its grey levels (servo.law = intensity)
// Sensors are mutable (noise streams, the snake's previous contour): one per episode.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/loop/bmode_sensing.h"
#include "bench/loop/episode_result.h"
#include "bench/scene/scene.h"
#include "servo/gray_image.h"
#include "servo/measurement.h"
#include "servo/polar_contour.h"
#include "sim/imaging/contour_noise.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// What one image showed the servo, or why it cannot be servoed on.
struct Observation {
  // Polar sensing (geometry or B-mode): the contour points seen, smoothed as the scene asks.
  // Exact sensing leaves it empty: the observed contour is the cut itself.
  servo::PolarContour polar;
  SnakeReport snake;  // sensing.source bmode: the snake's state in this image
  std::optional<EpisodeStatus> failure;
  std::string reason;
  bool usable() const { return !failure.has_value(); }
};

// What the simulator knows of an image and a robot does not: read only by the model-based
// normal source (the known model: the mesh's normals where the contour is) and by scoring (the
// estimator's normal error), never by the sensor's consumer otherwise.
struct SensedTruth {
  // Polar sensing: per ray, the mesh's surface normal where the ray meets the true section (probe
  // frame), zero where it meets none.
  std::vector<Eigen::Vector3d> surface_normals;
};

// Why an image's section cannot be servoed on, if it cannot: target_lost (no cut), out_of_view,
// section_split (more components than the target's `target_components`, unless the scene allows
// it; 0: not known yet).
struct SectionFailure {
  EpisodeStatus status;
  std::string reason;
};
std::optional<SectionFailure> unusable_section(const sim::PlaneSection& section, const SceneConfig& config,
                                               int target_components);

class Sensor {
 public:
  virtual ~Sensor() = default;
  // The image at the probe pose X_OS whose plane cuts the object in `cut`. The observation's polar
  // samples carry no surface normal; `truth`, when given, gets the mesh's.
  virtual Observation sense(const Eigen::Isometry3d& X_OS, const sim::PlaneSection& cut,
                            SensedTruth* truth = nullptr) = 0;
  // Polar sensors: where the next image's rays start, the centre of gravity (xg, yg) of the
  // contour just measured (none: the true centre, the seed point a user gives). A real system
  // never knows the true section's centre after the first image.
  virtual void set_next_origin(const std::optional<Eigen::Vector2d>& centre) {}
  // After a jump of the probe the contour is seeded anew, as a user re-seeds a snake.
  virtual void restart() {}
  // True when the observation carries polar contour points (else the exact cut is observed).
  virtual bool polar() const { return false; }
  // True when the image alone says whether it can be servoed on (B-mode images): the episode then
  // does not consult the true section's state (unusable_section), which a robot never sees; a
  // lost organ, a field-of-view exit or a split shows in the image or not at all.
  virtual bool decides_from_image() const { return false; }
  // Images whose rays crossed the contour more than once (a non-star-shaped section).
  virtual int non_star_frames() const { return 0; }
  // B-mode: the last image (8 bits, the probe's pixel grid) and its frame number (-1: none).
  virtual const servo::GrayImage* image() const { return nullptr; }
  virtual long frame() const { return -1; }
};

class ExactContourSensor final : public Sensor {
 public:
  Observation sense(const Eigen::Isometry3d&, const sim::PlaneSection&, SensedTruth* = nullptr) override { return {}; }
};

class PolarSensor final : public Sensor {
 public:
  PolarSensor(const SceneConfig& config, std::uint64_t seed);
  Observation sense(const Eigen::Isometry3d& X_OS, const sim::PlaneSection& cut, SensedTruth* truth = nullptr) override;
  void set_next_origin(const std::optional<Eigen::Vector2d>& centre) override { origin_ = centre; }
  void restart() override { origin_.reset(); }
  bool polar() const override { return true; }
  int non_star_frames() const override { return non_star_frames_; }

 private:
  const servo::PolarRays rays_;
  const int smoothing_half_window_;
  sim::ContourNoise noise_;
  std::optional<Eigen::Vector2d> origin_;
  int non_star_frames_ = 0;
};

class BmodeSensor final : public Sensor {
 public:
  BmodeSensor(const SceneModel& model, std::uint64_t seed);
  Observation sense(const Eigen::Isometry3d& X_OS, const sim::PlaneSection& cut, SensedTruth* truth = nullptr) override;
  void set_next_origin(const std::optional<Eigen::Vector2d>& centre) override { origin_ = centre; }
  void restart() override { origin_.reset(), bmode_.reset(); }
  bool polar() const override { return true; }
  bool decides_from_image() const override { return true; }
  const servo::GrayImage* image() const override { return &bmode_.image(); }
  long frame() const override { return static_cast<long>(bmode_.frames_rendered()) - 1; }

 private:
  const sim::MeshSlicer& slicer_;
  const servo::PolarRays rays_;
  const int smoothing_half_window_;
  BmodeSensing bmode_;
  std::optional<Eigen::Vector2d> origin_;
};

// servo.law = intensity: the B-mode image without a contour, and its parallel frames. Not polar,
// so the episode's measurement is the exact cut's (measure_with_model_normals): the moments are
// the truth's, for the trace and scoring only; the law reads the image's grey levels.
class BmodeImageSensor final : public Sensor {
 public:
  BmodeImageSensor(const SceneModel& model, std::uint64_t seed);
  Observation sense(const Eigen::Isometry3d& X_OS, const sim::PlaneSection& cut, SensedTruth* truth = nullptr) override;
  bool decides_from_image() const override { return true; }
  const servo::GrayImage* image() const override { return &bmode_.image(); }
  // The servo image's frame number (the parallel frames rendered after it have their own).
  long frame() const override { return image_frame_; }
  // Every frame rendered: the servo images and the parallel frames.
  std::uint64_t frames_rendered() const { return bmode_.frames_rendered(); }
  // The image of the plane moved by `offset` along its normal z: a parallel frame of an elevation
  // sweep, a frame of the sequence of its own (its own noise). image() stays the servo image.
  servo::GrayImage parallel_image(const Eigen::Isometry3d& X_OS, double offset);
  // The field of view on the image's pixel grid (the first image's; every image has its grid).
  const servo::ViewMask& view_mask();
  // The servo image at X_OS (what sense() does).
  void render(const Eigen::Isometry3d& X_OS);

 private:
  const sim::MeshSlicer& slicer_;
  BmodeSensing bmode_;
  long image_frame_ = -1;
  std::optional<servo::ViewMask> view_;
};

// The scene's sensor (contour, sensing.source and servo.law), seeded by the episode's seed.
std::unique_ptr<Sensor> make_sensor(const SceneModel& model, std::uint64_t seed);

// The moments and L of the exact contours the image gives the servo: the cut, or under
// sensing.partial_view "clip" its part in the field of view (sim/imaging/section_components.h,
// clip_to_view); the scene's shape invariants, its redundant ones when `redundant`.
servo::SectionMeasurement measure_exact_cut(const sim::PlaneSection& cut, const SceneConfig& config, bool redundant);

// The region a polar contour's image shows: its polygon with one normal per sample, or under
// sensing.partial_view "clip" that polygon's part in the field of view (its border segments fixed
// in the image, normal zero).
servo::Section polar_section(const servo::PolarContour& polar, const std::vector<Eigen::Vector3d>* normals,
                             const SceneConfig& config);
// The samples of `polar` the image shows, the others dropped (valid false): under
// sensing.partial_view "clip" a sampled contour may run beyond the view, where no image holds a
// point for the model-free estimator to learn from (or a tangent to estimate a normal with).
servo::PolarContour samples_in_view(const servo::PolarContour& polar, const SceneConfig& config);

// What an image gives the model-based servo (the known model's normals): the exact cut's moments
// and L (measure_exact_cut) under exact sensing, else the observed polar contour's, each point
// with the mesh normal where its ray meets the true section (truth.surface_normals).
servo::SectionMeasurement measure_with_model_normals(const Sensor& sensor, const Observation& observation,
                                                     const SensedTruth& truth, const sim::PlaneSection& cut,
                                                     const SceneConfig& config, bool redundant);

// Polar sensors: the next image's rays start at the centre of gravity just measured (none when
// features leave it undefined: the true centre, as a user's seed).
void start_next_rays_at_centre(Sensor& sensor, const servo::Features& features);

// Why a measurement's L is undefined along its contour (SectionMeasurement::tangent): where the
// known model's normals were taken (`model_normals`, a polar observation) and its section misses
// some of the contour's rays, it has no normal there; otherwise the surface is tangent to the
// image plane.
std::string undefined_interaction_reason(const Observation& observation, const SensedTruth& truth, bool model_normals);

// Polar sensors' common end: fewer than three points seen is a lost target.
void require_three_points(Observation& out);

}  // namespace usvs::bench
