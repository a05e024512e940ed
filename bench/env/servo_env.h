// A stepping interface to one scene, for agents that choose the probe twist themselves (the
// Python Env of bench/python/): a thin wrapper of the episode engine (bench/loop/episode.h) that
// adds an agent's horizon (max_steps) and an optional binary image of the true section. reset()
// runs the protocol up to the first servo image; step(v) applies one probe body twist for one
// servo period and senses the next image. Every scene usvs run accepts runs here: moving objects,
// the model-free L(s*), redundant features, compensation, B-mode. Driven by control_law_twist()
// it reproduces run_episode's trajectory bit for bit (tests/bench/env/servo_env_test.cc).
// Unlike run_episode, a singular L_hat is not a failure here (the agent's twist does not depend
// on it; control_law_twist() is then zero).
//
// Read-only SceneModel, mutable ServoEnv: one per agent and thread, like run_episode.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
#include "servo/binary_image.h"
#include "servo/features.h"
#include "servo/gray_image.h"

namespace usvs::bench {

struct ServoEnvOptions {
  bool binary_image = false;  // rasterize the true section into image() at every image (sim::rasterize)
  int max_steps = -1;         // truncated after this many steps; -1: the episode's image limit - 1
                              // (so that, like an episode, at most that many images are servoed)
};

// What an agent acts with and is paid by, the same for usvs.Env and usvs.VecEnv: the action is
// the probe body twist (m/s, rad/s) clipped to +-scale, or with `normalized` a vector in
// [-1, 1]^6 scaled by it; the reward is -|normalized error|_2 over the driving features, plus
// success_bonus on convergence and minus failure_penalty on a failure (not on truncation).
struct AgentSpec {
  bool normalized = false;
  servo::Vector6d scale = (servo::Vector6d() << 0.1, 0.1, 0.1, 1.0, 1.0, 1.0).finished();
  double success_bonus = 10, failure_penalty = 10;
  servo::Vector6d twist(const servo::Vector6d& action) const;
};

class ServoEnv;
double reward(const ServoEnv& env, const AgentSpec& agent);

class ServoEnv {
 public:
  // `model` must outlive the env.
  explicit ServoEnv(const SceneModel& model, const ServoEnvOptions& options = {});

  // Starts an episode with `seed` (Episode::reset). Returns false when the episode ended before
  // the first servo image: status() and reason() say why.
  bool reset(std::uint64_t seed, const std::optional<servo::Vector6d>& start_offset = std::nullopt);

  // Commands the probe body twist v_S (probe frame, m/s and rad/s) for one servo period (after
  // the scene's latency_frames), then senses the next image. Throws std::logic_error when the
  // episode is over (done()) and std::invalid_argument for a non-finite twist.
  void step(const servo::Vector6d& v_S);

  // The scene's law at the current image (eq. 55-56 with its L_hat, filter, compensation,
  // redundant rows and speed limits); zero when L_hat is singular.
  servo::Vector6d control_law_twist() const { return episode_.law_command().velocity; }

  // --- The current image (after reset or the last step). ---
  const servo::FeatureVector& features() const { return episode_.features(); }  // 0 where undefined
  const servo::FeatureVector& error() const { return episode_.error(); }  // s - s*, driving features only
  const servo::FeatureVector& normalized_error() const { return episode_.normalized_error(); }
  double settled_error() const { return episode_.settled_error(); }  // the convergence test's measure
  const servo::Matrix6d& interaction() const { return episode_.interaction(); }  // L measured at this image
  const servo::Matrix6d& interaction_desired() const { return episode_.interaction_desired(); }  // L(s*)
  const servo::FeatureVector& desired() const { return episode_.desired(); }
  const servo::FeatureMask& driving_features() const { return config().law.features; }
  // The redundant invariants (servo.redundant_features) at this image and at the target.
  const servo::RedundantVector& redundant_features() const { return episode_.measurement().redundant.s; }
  const servo::RedundantVector& redundant_desired() const { return episode_.redundant_desired(); }
  const servo::BinaryImage& image() const { return image_; }  // empty unless binary_image
  // sensing.source bmode: the B-mode image the snake read and the snake's state (else empty, ok).
  bool bmode() const { return config().sensing_source == SensingSource::bmode; }
  const servo::GrayImage& bmode_image() const;
  // Its frame number in the episode (the electronic noise's draw: BmodeSimulator::render); -1: none.
  long bmode_frame() const { return started_ ? episode_.sensor().frame() : -1; }
  const SnakeReport& snake() const { return episode_.observation().snake; }
  const sim::PlaneSection& section() const { return episode_.section(); }  // the true cut

  // --- The episode. ---
  bool done() const { return episode_.done(); }
  bool converged() const { return episode_.converged(); }
  bool truncated() const { return episode_.truncated(); }
  bool failed() const { return episode_.failed(); }
  std::optional<EpisodeStatus> status() const { return episode_.status(); }
  // After result() the episode's result has moved here: the reason with it.
  const std::string& reason() const { return result_ ? result_->reason : episode_.reason(); }
  int steps() const { return steps_; }
  int max_steps() const { return max_steps_; }
  std::uint64_t seed() const { return episode_.seed(); }
  double time() const { return started_ ? episode_.time() : 0; }  // s, simulated
  Eigen::Isometry3d probe_pose() const { return episode_.probe_pose(); }  // X_OS, the truth
  const Eigen::Isometry3d& target() const { return episode_.target(); }
  servo::Vector6d achieved_twist() const { return episode_.achieved_twist(); }
  Eigen::VectorXd joint_positions() const { return episode_.joint_positions(); }
  double position_error_mm() const { return episode_.position_error_mm(); }
  double rotation_error_deg() const { return episode_.rotation_error_deg(); }
  const SceneConfig& config() const { return episode_.config(); }
  const Episode& episode() const { return episode_; }
  // The episode's result once it is over (done()), as run_episode returns it and summary.json
  // holds it: the outcome, pose errors, observability. Throws std::logic_error before the end.
  const EpisodeResult& result();

 private:
  void take_image();

  const ServoEnvOptions options_;
  Episode episode_;
  bool started_ = false;
  int steps_ = 0, max_steps_ = 0;
  servo::BinaryImage image_;
  std::optional<EpisodeResult> result_;  // finished once per episode
};

}  // namespace usvs::bench
