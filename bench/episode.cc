#include "bench/episode.h"

#include <chrono>
#include <cmath>
#include <numbers>

#include "servo/control_law.h"
#include "servo/measurement.h"
#include "sim/imager.h"

namespace usvs::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr double kDegrees = 180.0 / std::numbers::pi;

// The driving features of a feature vector (others zeroed).
servo::FeatureVector masked(const servo::FeatureVector& v, const servo::FeatureMask& mask) {
  servo::FeatureVector out = v;
  for (int k = 0; k < servo::kFeatureCount; ++k)
    if (!mask[k]) out[k] = 0;
  return out;
}

// What the probe sees at one pose: the section and its measurement, or why there is none.
struct Sensed {
  sim::PlaneSection section;
  servo::SectionMeasurement measurement;
  EpisodeStatus failure = EpisodeStatus::converged;  // converged = no failure
  std::string reason;
};

class Episode {
 public:
  Episode(const SceneModel& model, const EpisodeOptions& options)
      : model_(model), config_(model.config), options_(options), arm_(model.arm),
        X_OW_(model.X_WO.inverse()) {
    result_.seed = options.seed;
  }

  EpisodeResult run() {
    const auto t0 = Clock::now();
    if (place_at_target() && capture_target() && leave_target()) servo_loop();
    finish(t0);
    return std::move(result_);
  }

 private:
  Eigen::Isometry3d probe_pose() const { return X_OW_ * arm_.probe_pose_world(); }
  double servo_period() const { return 1.0 / config_.servo_rate_hz; }

  void fail(EpisodeStatus status, std::string reason) {
    result_.status = status;
    result_.reason = std::move(reason);
    arm_.command_twist(servo::Vector6d::Zero());
  }

  bool teleport(const Eigen::Isometry3d& X_OS, const char* what) {
    const double residual = arm_.teleport_to(model_.X_WO * X_OS);
    if (residual > 1e-8) {
      fail(EpisodeStatus::unreachable, std::string("inverse kinematics could not reach the ") + what +
                                           " pose (residual " + std::to_string(residual) + ")");
      return false;
    }
    return true;
  }

  bool place_at_target() {
    arm_.set_joint_positions(model_.arm.home_positions());
    return teleport(config_.target, "target");
  }

  Sensed sense(bool tracked) {
    const auto t0 = Clock::now();
    Sensed out;
    const Eigen::Isometry3d X_OS = probe_pose();
    const bool full = !tracked || previous_.empty() || frame_ % config_.full_slice_period == 0;
    out.section = full ? model_.slicer.slice(X_OS) : model_.slicer.slice_near(X_OS, previous_);
    ++frame_;
    if (out.section.empty()) {
      out.failure = EpisodeStatus::target_lost;
      out.reason = "the image plane no longer cuts the object";
    } else if (!sim::section_in_view(out.section.contours, config_.probe)) {
      out.failure = EpisodeStatus::out_of_view;
      out.reason = "the section left the probe's field of view";
    } else if (!config_.allow_split && target_components_ > 0 &&
               static_cast<int>(out.section.contours.size()) > target_components_) {
      out.failure = EpisodeStatus::section_split;
      out.reason = "the section split into " + std::to_string(out.section.contours.size()) +
                   " components (" + std::to_string(target_components_) + " at the target)";
    } else {
      out.measurement = servo::measure_section(out.section.contours);
      if (!out.measurement.features.defined(config_.law.features)) {
        out.failure = EpisodeStatus::undefined_feature;
        out.reason = out.measurement.features.undefined_explanation(config_.law.features);
      } else if (out.measurement.tangent()) {
        out.failure = EpisodeStatus::undefined_feature;
        out.reason = "the surface is tangent to the image plane along the contour";
      }
    }
    previous_ = out.section;
    result_.time_sensing_s += seconds_since(t0);
    return out;
  }

  bool capture_target() {
    const Sensed target = sense(false);
    if (target.failure != EpisodeStatus::converged) {
      fail(target.failure, "at the target pose: " + target.reason);
      return false;
    }
    target_components_ = static_cast<int>(target.section.contours.size());
    s_desired_ = target.measurement.features.s;
    L_desired_ = target.measurement.L;
    result_.s_desired = s_desired_;
    const Eigen::VectorXd sv = servo::scaled_singular_values(L_desired_, config_.law.features, config_.law.rotation_length);
    result_.min_singular_value_at_target = sv[sv.size() - 1];
    result_.condition_number_at_target = sv[0] / sv[sv.size() - 1];
    return true;
  }

  bool advance_arm(const servo::Vector6d& v) {
    const auto t0 = Clock::now();
    arm_.command_twist(v);
    const sim::ArmFaults faults = arm_.advance(servo_period());
    result_.time_physics_s += seconds_since(t0);
    if (faults.joint_limit) fail(EpisodeStatus::joint_limit, "joint limit: " + faults.detail);
    else if (faults.unstable) fail(EpisodeStatus::unstable, "physics: " + faults.detail);
    return !faults.any();
  }

  void record(const char* phase, int iteration, const Sensed& sensed, const servo::FeatureVector& error,
              const servo::Vector6d& v, const servo::ControlCommand* command) {
    if (!options_.record_trace) return;
    TraceRow row;
    row.iteration = iteration;
    row.phase = phase;
    row.time = arm_.time();
    row.s = sensed.measurement.features.s;
    row.s_desired = s_desired_;
    row.error = error;
    row.v_command = v;
    row.v_achieved = arm_.achieved_twist();
    const Eigen::Isometry3d X = probe_pose();
    row.pose = servo::pose_to_vector(X);
    row.joints = arm_.joint_positions();
    const servo::PoseError pe = servo::pose_error(X, config_.target);
    row.position_error_mm = 1e3 * pe.position_norm();
    row.rotation_error_deg = kDegrees * pe.rotation_norm();
    if (command) {
      row.min_singular_value = command->min_singular_value;
      row.condition_number = command->condition_number;
    }
    result_.trace.push_back(std::move(row));
  }

  bool leave_target() {
    if (config_.start_mode == StartMode::offset) {
      return teleport(config_.target * config_.start_offset, "start");
    }
    for (int k = 0; k < config_.start_iterations; ++k) {
      const Sensed sensed = sense(true);
      if (sensed.failure != EpisodeStatus::converged) {
        fail(sensed.failure, "while moving away: " + sensed.reason);
        return false;
      }
      record("move_away", k, sensed, servo::feature_error(sensed.measurement.features.s, s_desired_),
             config_.start_velocity, nullptr);
      if (!advance_arm(config_.start_velocity)) return false;
    }
    return true;
  }

  void servo_loop() {
    const servo::FeatureMask& mask = config_.law.features;
    double initial_error = -1;
    int settled = 0;
    for (int k = 0; k < config_.max_iterations; ++k) {
      result_.iterations = k + 1;
      const Sensed sensed = sense(true);
      if (sensed.failure != EpisodeStatus::converged) {
        fail(sensed.failure, sensed.reason);
        return;
      }
      const auto t0 = Clock::now();
      const servo::FeatureVector error = masked(servo::feature_error(sensed.measurement.features.s, s_desired_), mask);
      const double error_norm = error.norm();
      if (initial_error < 0) initial_error = error_norm;
      result_.final_feature_error = error_norm;
      const servo::Matrix6d L_hat = servo::choose_interaction(config_.interaction, sensed.measurement.L, L_desired_);
      const servo::ControlCommand command = servo::velocity_command(L_hat, error, config_.law);
      result_.time_servo_s += seconds_since(t0);
      record("servo", k, sensed, error, command.velocity, &command);

      settled = error.lpNorm<Eigen::Infinity>() < config_.feature_tolerance ? settled + 1 : 0;
      if (settled >= config_.settle_iterations) {
        result_.status = EpisodeStatus::converged;
        result_.converged = true;
        result_.reason = "features converged";
        arm_.command_twist(servo::Vector6d::Zero());
        return;
      }
      if (error_norm > config_.divergence_factor * std::max(initial_error, 1e-3)) {
        fail(EpisodeStatus::diverged, "feature error " + std::to_string(error_norm) + " grew past " +
                                          std::to_string(config_.divergence_factor) + " x its start");
        return;
      }
      if (command.singular) {
        fail(EpisodeStatus::singular_interaction,
             "L_hat is singular (smallest scaled singular value " + std::to_string(command.min_singular_value) + ")");
        return;
      }
      if (!advance_arm(command.velocity)) return;
    }
    result_.status = EpisodeStatus::max_iterations;
    result_.reason = "iteration limit reached before convergence";
  }

  void finish(Clock::time_point t0) {
    const servo::PoseError pe = servo::pose_error(probe_pose(), config_.target);
    result_.position_error_mm = 1e3 * pe.position_norm();
    result_.rotation_error_deg = kDegrees * pe.rotation_norm();
    result_.pose_recovered = result_.position_error_mm <= config_.success_position_mm &&
                             result_.rotation_error_deg <= config_.success_rotation_deg &&
                             result_.status != EpisodeStatus::unreachable;
    result_.sim_time_s = arm_.time();
    result_.wall_time_s = seconds_since(t0);
    result_.realtime_factor = result_.wall_time_s > 0 ? result_.sim_time_s / result_.wall_time_s : 0;
  }

  const SceneModel& model_;
  const SceneConfig& config_;
  const EpisodeOptions options_;
  sim::ArmState arm_;
  const Eigen::Isometry3d X_OW_;
  EpisodeResult result_;
  sim::PlaneSection previous_;
  long frame_ = 0;
  int target_components_ = 0;
  servo::FeatureVector s_desired_ = servo::FeatureVector::Zero();
  servo::Matrix6d L_desired_ = servo::Matrix6d::Zero();
};

}  // namespace

const char* status_name(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::converged: return "converged";
    case EpisodeStatus::max_iterations: return "max_iterations";
    case EpisodeStatus::target_lost: return "target_lost";
    case EpisodeStatus::out_of_view: return "out_of_view";
    case EpisodeStatus::section_split: return "section_split";
    case EpisodeStatus::undefined_feature: return "undefined_feature";
    case EpisodeStatus::singular_interaction: return "singular_interaction";
    case EpisodeStatus::diverged: return "diverged";
    case EpisodeStatus::joint_limit: return "joint_limit";
    case EpisodeStatus::unstable: return "unstable";
    case EpisodeStatus::unreachable: return "unreachable";
  }
  return "?";
}

EpisodeResult run_episode(const SceneModel& model, const EpisodeOptions& options) {
  return Episode(model, options).run();
}

}  // namespace usvs::bench
