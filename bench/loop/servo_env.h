// A stepping interface to one scene, for agents that choose the probe twist themselves (the
// Python Env of bench/python/): reset() runs the protocol up to the first servo image (the target
// drawn or the scene's, s* captured at it, the start reached by a teleport or the move-away), and
// step(v) applies one probe body twist for one servo period and senses the next image.
//
// It composes the parts run_episode (episode.cc) uses, in the same order: the arm (sim::ArmState),
// the slicer with temporal coherence, polar sampling with the scene's seeded noise, the model-free
// normal estimator, servo::measure_section, the convergence and divergence tests and the
// latency queue; with sensing.source bmode, the B-mode image and the polar snake
// (BmodeSensing) in place of the sampled section and its noise model. Driven by
// control_law_twist() (the scene's law, eq. 55-56, with its L filter) it reproduces
// run_episode's trajectory bit for bit: tests/bench/loop/servo_env_test.cc checks it.
// What the agent does not get from the episode: a singular L_hat is not a failure here (the
// agent's twist does not depend on it; control_law_twist() is then zero).
//
// Read-only SceneModel, mutable ServoEnv: one per agent and thread, like run_episode.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "bench/loop/bmode_sensing.h"
#include "bench/loop/episode.h"
#include "bench/loop/scene.h"
#include "servo/binary_image.h"
#include "servo/features.h"
#include "servo/normal_estimator.h"
#include "servo/polar_contour.h"
#include "sim/arm/arm.h"
#include "sim/imaging/contour_noise.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

struct ServoEnvOptions {
  bool binary_image = false;  // rasterize the true section into image() at every image (sim::rasterize)
  int max_steps = -1;         // truncated after this many steps; -1: the scene's stop.max_iterations - 1
                              // (so that, like an episode, at most max_iterations images are servoed)
};

class ServoEnv {
 public:
  // `model` must outlive the env.
  explicit ServoEnv(const SceneModel& model, const ServoEnvOptions& options = {});

  // Starts an episode with `seed` (the sensing noise and a drawn target, as run_episode's
  // EpisodeOptions::seed). `start_offset` (t in m, theta u in rad, in the target probe frame)
  // replaces the scene's start by a teleport to target * exp(offset). Returns false when the
  // episode ended before the first servo image (unreachable, no target, a failure at the target
  // or while moving away): status() and reason() say why.
  bool reset(std::uint64_t seed, const std::optional<servo::Vector6d>& start_offset = std::nullopt);

  // Commands the probe body twist v_S (probe frame, m/s and rad/s) for one servo period (after
  // the scene's latency_frames), then senses the next image. Throws std::logic_error when the
  // episode is over (done()) and std::invalid_argument for a non-finite twist.
  void step(const servo::Vector6d& v_S);

  // The scene's control law at the current image: v = -lambda L_hat^+ (s - s*) (eq. 55-56) with
  // the scene's choice of L_hat, its filter and speed limits; zero when L_hat is singular.
  servo::Vector6d control_law_twist() const;

  // --- The current image (after reset or the last step). ---
  const servo::FeatureVector& features() const { return s_; }            // 0 where undefined
  const servo::FeatureVector& error() const { return error_; }           // s - s*, driving features only
  const servo::FeatureVector& normalized_error() const { return normalized_; }  // error / scale (scene.h)
  double settled_error() const { return settled_error_; }                // the convergence test's measure
  const servo::Matrix6d& interaction() const { return L_; }              // L measured at this image
  const servo::Matrix6d& interaction_desired() const { return L_desired_; }  // L(s*)
  const servo::FeatureVector& desired() const { return s_desired_; }
  const servo::FeatureMask& driving_features() const { return model_.config.law.features; }
  const servo::BinaryImage& image() const { return image_; }            // empty unless binary_image
  // sensing.source bmode: the B-mode image the snake read and the snake's state (else empty, ok).
  bool bmode() const { return model_.config.sensing_source == SensingSource::bmode; }
  const servo::GrayImage& bmode_image() const;
  // Its frame number in the episode (the electronic noise's draw: BmodeSimulator::render); -1: none.
  long bmode_frame() const { return bmode_ ? static_cast<long>(bmode_->frames_rendered()) - 1 : -1; }
  const SnakeReport& snake() const { return snake_; }
  const sim::PlaneSection& section() const { return section_; }          // the true cut

  // --- The episode. ---
  bool done() const { return status_.has_value(); }
  bool converged() const { return status_ == EpisodeStatus::converged; }
  bool truncated() const { return status_ == EpisodeStatus::max_iterations; }
  bool failed() const { return done() && !converged() && !truncated(); }
  std::optional<EpisodeStatus> status() const { return status_; }
  const std::string& reason() const { return reason_; }
  int steps() const { return steps_; }
  int max_steps() const { return max_steps_; }
  std::uint64_t seed() const { return seed_; }
  double time() const { return arm_.time(); }            // s, simulated
  Eigen::Isometry3d probe_pose() const;                  // X_OS, the truth
  const Eigen::Isometry3d& target() const { return target_; }
  servo::Vector6d achieved_twist() const { return arm_.achieved_twist(); }
  Eigen::VectorXd joint_positions() const { return arm_.joint_positions(); }
  double position_error_mm() const;                      // |t - t*|
  double rotation_error_deg() const;                     // theta of R*^T R
  const SceneConfig& config() const { return model_.config; }

 private:
  enum class Normals { none, mesh, estimated };
  struct Sensed;
  Eigen::Isometry3d odometry() const;
  bool polar() const { return model_.config.contour == ContourSensing::polar; }
  bool model_free() const { return model_.config.normals == NormalSource::estimated; }
  void end(EpisodeStatus status, std::string reason);
  bool teleport(const Eigen::Isometry3d& X_OS, const char* what);
  bool advance(const servo::Vector6d& v);
  // Slices, checks and measures the section at the current pose (episode.cc's observe()).
  bool sense(bool tracked, Normals normals, Sensed& out);
  // The servo's view of a new image: error, L filter, convergence and divergence tests.
  void take_servo_image(const Sensed& seen);
  servo::FeatureVector normalize(const servo::FeatureVector& e) const;

  const SceneModel& model_;
  const ServoEnvOptions options_;
  const Eigen::Isometry3d X_OW_;
  const servo::PolarRays rays_;
  sim::ArmState arm_;
  std::unique_ptr<sim::ContourNoise> noise_;
  std::unique_ptr<servo::NormalEstimator> estimator_;
  std::optional<BmodeSensing> bmode_;  // sensing.source bmode, one per episode (seeded by reset)
  SnakeReport snake_;
  std::uint64_t seed_ = 0;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  std::optional<EpisodeStatus> status_ = EpisodeStatus::no_target;  // no episode before reset()
  std::string reason_ = "reset() was not called";
  int steps_ = 0, max_steps_ = 0;
  // Sensing state (episode.cc's Episode members of the same names).
  sim::ContourFaces previous_faces_;
  std::optional<Eigen::Vector2d> ray_origin_;
  long frame_ = 0;
  int target_components_ = 0;
  // The current image and the servo's state.
  sim::PlaneSection section_;
  servo::BinaryImage image_;
  servo::FeatureVector s_ = servo::FeatureVector::Zero(), error_ = servo::FeatureVector::Zero(),
                       normalized_ = servo::FeatureVector::Zero(), s_desired_ = servo::FeatureVector::Zero();
  servo::Matrix6d L_ = servo::Matrix6d::Zero(), L_desired_ = servo::Matrix6d::Zero(),
                  L_filtered_ = servo::Matrix6d::Zero();
  int servo_images_ = 0;
  double initial_error_ = -1, settled_error_ = 0;
  std::deque<servo::FeatureVector> recent_;
  servo::FeatureVector window_sum_ = servo::FeatureVector::Zero();
  std::deque<servo::Vector6d> pending_;
};

}  // namespace usvs::bench
