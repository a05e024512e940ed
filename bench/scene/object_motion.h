// The scene's object motion (object.motion) and its per-episode realisation: the configuration as
// read from the scene, and the motion of one episode with its cycle-to-cycle jitter drawn from the
// episode's seed. The math (Lujan breathing, drift, SE(3) interpolation) is servo/motion/object_motion.h.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "bench/scene/json_fields.h"
#include "servo/motion/object_motion.h"

namespace usvs::bench {

enum class MotionModel { none, breathing, drift, trajectory };
const char* motion_model_name(MotionModel m);

struct MotionConfig {
  MotionModel model = MotionModel::none;  // none: a still object (object.motion absent)
  servo::BreathingMotion breathing;        // its cycles empty: drawn per episode
  double period_jitter = 0;     // relative standard deviation of a cycle's period (clipped to 3 sigma)
  double amplitude_jitter = 0;  // relative standard deviation of a cycle's amplitude
  servo::DriftMotion drift;
  servo::TrajectoryMotion trajectory;
  std::string trajectory_file;  // absolute after loading
  // A breath-hold at the start: M(t) = M_model(max(0, t - hold_s)), so the object keeps its pose
  // at t = 0 (exhale, for the default phase) for hold_s seconds, as a patient asked to hold their
  // breath while the model-free estimator learns.
  double hold_s = 0;
  bool moving() const { return model != MotionModel::none; }
  // The nominal period (breathing), else 0.
  double nominal_period() const { return model == MotionModel::breathing ? breathing.lujan.period : 0; }
  nlohmann::json to_json() const;
};

// Reads object.motion (an object with "model": breathing | drift | trajectory). Relative
// trajectory files are relative to `base`. Throws InputError naming the field.
MotionConfig parse_motion(const JsonFields& motion, const std::string& base);

// Reads a trajectory CSV: one knot a line, "t,tx,ty,tz,rx,ry,rz" (s, m, rad); a first line that
// does not parse as numbers is a header; times strictly increasing. Throws InputError naming the
// file and the line.
servo::TrajectoryMotion read_trajectory_csv(const std::string& path);

// Cycle-to-cycle jitter of `count` cycles from `seed`: period and amplitude scales 1 + sigma N(0,1),
// N clipped to [-3, 3] and the scales to at least 0.1 (Box-Muller on splitmix64 uniforms, the same
// numbers on every platform).
std::vector<servo::BreathingCycle> draw_breathing_cycles(std::uint64_t seed, int count, double period_jitter,
                                                         double amplitude_jitter);

// One episode's motion: the displacement M(t) of the object in its rest frame.
class EpisodeMotion {
 public:
  EpisodeMotion() = default;
  // `horizon_s`: the longest time the episode can reach (cycles are drawn up to it).
  EpisodeMotion(const MotionConfig& config, std::uint64_t episode_seed, double horizon_s);
  bool moving() const { return model_ != MotionModel::none; }
  Eigen::Isometry3d displacement(double t) const;

 private:
  MotionModel model_ = MotionModel::none;
  double hold_s_ = 0;
  servo::BreathingMotion breathing_;
  servo::DriftMotion drift_;
  servo::TrajectoryMotion trajectory_;
};

// The seed of an episode's motion jitter, apart from its other streams.
std::uint64_t motion_seed(std::uint64_t episode_seed);

}  // namespace usvs::bench
