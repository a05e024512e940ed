// The episode engine: one run of the paper's protocol (section VI) as reset / observe / step.
// reset() places the probe at the target (the scene's or drawn by its rule), captures s* there,
// leaves it (a teleport to the start offset, or the move-away at a constant twist, the model-free
// estimator's learning phase) and senses the first servo image; each step applies one probe twist
// for one servo period (after the scene's latency) and senses the next image, until the features
// converge, a failure ends the episode with its reason, or the iteration limit.
//
// One servo image flows through the seams:
//   the world's truth      the cut of the image plane (MeshSlicer, temporal coherence), the pose
//   Sensor (sensing.h)      what the image shows: the exact cut, noisy polar points, or the snake
//                           on a B-mode image; its failures (out of view, contour lost)
//   normals                 the mesh's (model-based: the known model) or the estimator's (model-free)
//   measurement             moments, features, L (servo/measurement.h)
//   SceneLaw (servo_law.h)  L_hat, its filter, the compensation, the command (eq. 55-56)
//   metrics                 the truth against the target, scored only (episode_metrics.h)
// run_episode is a loop of step_law(); bench::ServoEnv, usvs.Env and target-search drive the same
// engine, so every scene runs the same way from the CLI, a batch or Python.
//
// Read-only SceneModel, mutable Episode: one per episode and thread. The same seed gives the same
// episode bit for bit.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/loop/episode_metrics.h"
#include "bench/loop/episode_result.h"
#include "bench/loop/model_free_normals.h"
#include "bench/loop/intensity_servo.h"
#include "bench/loop/known_model.h"
#include "bench/scene/object_motion.h"
#include "bench/loop/probe_planes.h"
#include "bench/scene/scene.h"
#include "bench/loop/section_tracker.h"
#include "bench/loop/sensing.h"
#include "bench/loop/servo_law.h"
#include "servo/features.h"
#include "servo/measurement.h"
#include "servo/observability.h"
#include "servo/se3.h"
#include "sim/arm/arm.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

struct EpisodeEngineOptions {
  // Keep a TraceRow per image (and the model-free normal-error statistics, which cost a few per
  // cent of an untraced trial).
  bool record_trace = false;
  // Time the stages (EpisodeResult::time_physics_s, time_sensing_s, time_servo_s): six clock
  // reads an image, which an agent's env stepping at 50k steps/s skips.
  bool time_stages = true;
};

class Episode {
 public:
  // `model` must outlive the episode.
  explicit Episode(const SceneModel& model, const EpisodeEngineOptions& options = {});

  // Starts an episode with `seed` (the sensing noise, the speckle, a drawn target, the motion's
  // jitter). `start_offset` (t in m, theta u in rad, in the target probe frame) replaces the
  // scene's start by a teleport to target * exp(offset). Returns false when the episode ended
  // before its first servo image (unreachable, no target, a failure at the target or while
  // moving away, a failure sensing that image): status() and reason() say why. True when the
  // first servo image was sensed, even if its verdict ended the episode there (done()).
  bool reset(std::uint64_t seed, const std::optional<servo::Vector6d>& start_offset = std::nullopt);

  // The scene's law at the current image: its command, singular values and speed limiting (with
  // probe.planes, the stacked rows of every plane).
  servo::ControlCommand law_command() const;
  // One iteration of the scene's own law (run_episode): the command recorded and applied; a
  // singular L_hat ends the episode.
  void step_law();
  // Commands the probe body twist v_S (probe frame, m/s and rad/s) for one servo period (after
  // the scene's latency_frames), then senses the next image. Throws std::logic_error when the
  // episode is over and std::invalid_argument for a non-finite twist.
  void step(const servo::Vector6d& v_S);
  // Ends the episode at the current image with the iteration-limit status (max_iterations, or
  // tracked for a moving object): an agent's horizon.
  void truncate();
  // The episode's result with its final metrics (pose errors, outcome, wall time). Call once,
  // when done() (or to stop early); the trace moves out with it.
  EpisodeResult finish();

  // --- The episode. ---
  bool done() const { return status_.has_value(); }
  std::optional<EpisodeStatus> status() const { return status_; }
  const std::string& reason() const { return result_.reason; }
  bool converged() const { return status_ == EpisodeStatus::converged; }
  // Ended by the iteration limit (or, moving, the tracking time) rather than by a failure.
  bool truncated() const { return status_ == EpisodeStatus::max_iterations || status_ == EpisodeStatus::tracked; }
  bool failed() const { return done() && !converged() && !truncated(); }
  int servo_images() const { return servo_images_; }
  // Servo images an episode may take: stop.max_iterations, or a moving object's tracking time.
  int image_limit() const { return image_limit_; }
  std::uint64_t seed() const { return result_.seed; }
  const EpisodeResult& result() const { return result_; }

  // --- The current image (after reset or the last step). ---
  const servo::FeatureVector& features() const { return s_; }          // 0 where undefined
  const servo::FeatureVector& error() const { return error_; }         // s - s*, driving features only
  const servo::FeatureVector& normalized_error() const { return normalized_; }
  double settled_error() const { return settled_error_; }              // the convergence test's measure
  const servo::SectionMeasurement& measurement() const { return measurement_; }
  const servo::Matrix6d& interaction() const { return measurement_.L; }  // L measured at this image
  const servo::Matrix6d& interaction_desired() const { return law_.L_desired(); }  // L(s*)
  const servo::Matrix6d& interaction_hat() const { return law_.L_hat(); }  // what the law inverts
  const servo::FeatureVector& desired() const { return s_desired_; }
  const servo::RedundantVector& redundant_desired() const { return s_redundant_desired_; }
  const sim::PlaneSection& section() const { return tracker_.section(); }            // the true cut
  const Observation& observation() const { return observation_; }
  const Sensor& sensor() const { return *sensor_; }

  // --- The truth. ---
  double time() const { return arm_->time(); }                       // s, simulated
  Eigen::Isometry3d probe_pose() const;                               // X_OS
  Eigen::Isometry3d object_pose_world() const;                        // X_WO(t)
  const Eigen::Isometry3d& target() const { return target_; }
  servo::Vector6d achieved_twist() const { return arm_->achieved_twist(); }
  Eigen::VectorXd joint_positions() const { return arm_->joint_positions(); }
  double position_error_mm() const;                                   // |t - t*|
  double rotation_error_deg() const;                                  // theta of R*^T R
  const SceneModel& model() const { return model_; }
  const SceneConfig& config() const { return model_.config; }

 private:
  enum class Normals { none, mesh, estimated };
  Eigen::Isometry3d odometry() const;
  // The intensity-based law reads no normals: servo.normals is the moments' choice.
  bool intensity_law() const { return model_.config.law_features == LawFeatures::intensity; }
  bool model_free() const { return model_.config.normals == NormalSource::estimated && !intensity_law(); }
  // The normals a servo image's measurement takes: the estimator's, the mesh's, or none (the
  // intensity-based law's trace keeps the exact cut's moments).
  Normals servo_normals() const {
    return intensity_law() ? Normals::none : model_free() ? Normals::estimated : Normals::mesh;
  }
  double servo_period() const { return 1.0 / model_.config.servo_rate_hz; }
  void end(EpisodeStatus status, std::string reason);
  bool teleport(const Eigen::Isometry3d& X_OS, const char* what);
  bool advance_arm(const servo::Vector6d& v);
  // The protocol's phases (reset).
  bool place_at_target();
  bool capture_target();
  bool leave_target(const std::optional<servo::Vector6d>& start_offset);
  // servo.model_search: the search on the model from the start pose and the planned move to what
  // it found (bench/loop/known_model.h); false when the move ended the episode.
  bool approach_model_target();
  // Cuts, senses and measures the image at the current pose into the current image's members;
  // false (failure in observation_) when it cannot be servoed on.
  bool observe(bool tracked, Normals normals);
  void measure_estimated();
  // The servo's view of a new image: the error, the law's stages, the convergence and
  // divergence tests; an image that ends the episode is recorded with the law's command.
  void take_servo_image();
  void compensate_plane(ImagePlane& plane);
  void record(const char* phase, int iteration, const servo::FeatureVector& error, const servo::Vector6d& v,
              const servo::ControlCommand* command);
  void apply(const servo::Vector6d& v);
  void remember_pose_error();
  // EpisodeResult::true_image_error at the last image, and linear_image_error at the final pose.
  double true_image_error() const;
  double linear_image_error() const;
  double image_difference(const servo::FeatureVector& ds, const servo::FeatureVector& s_true_desired) const;
  void track(double feature_error_norm);

  const SceneModel& model_;
  const EpisodeEngineOptions options_;
  const Eigen::Isometry3d X_OW_;
  std::optional<sim::ArmState> arm_;
  std::unique_ptr<Sensor> sensor_;
  // servo.law = intensity: the law on the grey levels of sensor_'s (a BmodeImageSensor) and the
  // other planes' images.
  std::optional<IntensityServo> intensity_;
  std::optional<ModelFreeNormals> model_free_normals_;  // model-free: the probe's own plane's estimate
  EpisodeMotion motion_;
  SceneLaw law_;
  CommandDelay delay_;
  EpisodeResult result_;
  std::optional<EpisodeStatus> status_;
  std::chrono::steady_clock::time_point started_;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  int image_limit_ = 0;
  // The world's truth of the current image, what the sensor made of it, and its measurement.
  SectionTracker tracker_;  // the probe's own image plane
  std::vector<ImagePlane> planes_;  // probe.planes: the other image planes
  int target_components_ = 0;
  Observation observation_;
  SensedTruth truth_;  // the model-based normals and the estimator's check only
  servo::SectionMeasurement measurement_;
  double normal_error_median_deg_ = 0, normal_error_p95_deg_ = 0;
  // The target.
  servo::FeatureVector s_desired_ = servo::FeatureVector::Zero();
  servo::RedundantVector s_redundant_desired_ = servo::RedundantVector::Zero();
  // servo.registration: where this episode's model-based servo believes the object is.
  std::optional<ModelPlacement> model_placement_;
  // The true section's features and L at the target (scoring only).
  servo::FeatureVector s_true_desired_ = servo::FeatureVector::Zero();
  servo::Matrix6d L_true_desired_ = servo::Matrix6d::Zero();
  servo::Observability observability_;
  Eigen::Isometry3d X_WS_still_ = Eigen::Isometry3d::Identity();  // the probe at the target, at capture
  // The servo's state.
  int servo_images_ = 0;
  servo::FeatureVector s_ = servo::FeatureVector::Zero(), error_ = servo::FeatureVector::Zero(),
                       normalized_ = servo::FeatureVector::Zero();
  double initial_error_ = -1, settled_error_ = 0;
  // The convergence test's window: every plane's normalized error, the probe's own first.
  Eigen::MatrixXd window_;       // one column per image of the last settle_iterations
  Eigen::VectorXd window_sum_, newest_;
  int window_count_ = 0, window_next_ = 0;
  int feature_rows_ = 0;  // the window's rows of normalized errors (then the step's, stop.settled_step_mm)
  bool watches_step() const { return model_.config.settled_step > 0 && !intensity_law(); }
  // Scoring.
  static constexpr int kLastIterations = 25;  // EpisodeResult::position_error_mm_last25
  RecentPoseErrors last_pose_errors_{kLastIterations};
  TrackingRecorder tracking_;
  std::vector<double> normal_medians_, normal_p95s_;
};

// Runs one episode under the scene's own law. Never throws for what happens during the episode:
// it ends in a status.
EpisodeResult run_episode(const SceneModel& model, const EpisodeOptions& options = {});

}  // namespace usvs::bench
