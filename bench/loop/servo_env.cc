#include "bench/loop/servo_env.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "bench/loop/target_rule.h"
#include "servo/control_law.h"
#include "servo/measurement.h"
#include "sim/core/input_error.h"
#include "sim/imaging/imager.h"

namespace usvs::bench {
namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;


}  // namespace

// What one image gave: the true cut, the polar samples, the measurement.
struct ServoEnv::Sensed {
  sim::PlaneSection section;
  servo::PolarContour polar;
  servo::SectionMeasurement measurement;
};

ServoEnv::ServoEnv(const SceneModel& model, const ServoEnvOptions& options)
    : model_(model), options_(options), X_OW_(model.X_WO.inverse()), rays_(model.config.polar_angles),
      arm_(model.arm) {
  // The stepping interface is for still objects; a moving one runs through run_episode.
  if (model.config.motion.moving())
    throw InputError(model.config.source, "object.motion", motion_model_name(model.config.motion.model),
                     "a still object (no object.motion): usvs.Env does not move the object; use run_episode");
  if (model.config.normals == NormalSource::estimated && model.config.interaction != servo::InteractionChoice::current)
    throw InputError(model.config.source, "servo.interaction", servo::interaction_choice_name(model.config.interaction),
                     "\"current\" with servo.normals = \"estimated\": usvs.Env has no model-free L(s*); use run_episode");
  if (model.config.redundant.any())
    throw InputError(model.config.source, "servo.redundant_features", servo::format_redundant_mask(model.config.redundant),
                     "none: usvs.Env observes the six features; use run_episode");
}

const servo::GrayImage& ServoEnv::bmode_image() const {
  static const servo::GrayImage empty;
  return bmode_ ? bmode_->image() : empty;
}

Eigen::Isometry3d ServoEnv::probe_pose() const { return X_OW_ * arm_.probe_pose_world(); }
Eigen::Isometry3d ServoEnv::odometry() const { return arm_.probe_pose_world() * model_.config.odometry_bias; }

double ServoEnv::position_error_mm() const { return 1e3 * servo::pose_error(probe_pose(), target_).position_norm(); }
double ServoEnv::rotation_error_deg() const {
  return kDegrees * servo::pose_error(probe_pose(), target_).rotation_norm();
}

void ServoEnv::end(EpisodeStatus status, std::string reason) {
  status_ = status;
  reason_ = std::move(reason);
  arm_.command_twist(servo::Vector6d::Zero());
}

bool ServoEnv::teleport(const Eigen::Isometry3d& X_OS, const char* what) {
  // After a jump the contour is seeded anew (run_episode's teleport).
  ray_origin_.reset();
  if (bmode_) bmode_->reset();
  const double residual = arm_.teleport_to(model_.X_WO * X_OS);
  if (residual > 1e-8) {
    end(EpisodeStatus::unreachable, std::string("inverse kinematics could not reach the ") + what +
                                        " pose (residual " + std::to_string(residual) + ")");
    return false;
  }
  return true;
}

bool ServoEnv::advance(const servo::Vector6d& v) {
  arm_.command_twist(v);
  const sim::ArmFaults faults = arm_.advance(1.0 / model_.config.servo_rate_hz);
  if (faults.joint_limit) end(EpisodeStatus::joint_limit, "joint limit: " + faults.detail);
  else if (faults.unstable) end(EpisodeStatus::unstable, "physics: " + faults.detail);
  return !faults.any();
}

bool ServoEnv::sense(bool tracked, Normals normals, Sensed& out) {
  const SceneConfig& config = model_.config;
  const Eigen::Isometry3d X_OS = probe_pose();
  const bool full = !tracked || previous_faces_.empty() || frame_ % config.full_slice_period == 0;
  out.section = full ? model_.slicer.slice(X_OS) : model_.slicer.slice_near(X_OS, previous_faces_);
  ++frame_;
  previous_faces_ = out.section.faces;
  if (const auto failure = unusable_section(out.section, config, target_components_)) {
    end(failure->status, failure->reason);
    return false;
  }
  if (bmode_ && !bmode_->simulator().section_in_view(out.section.contours)) {
    end(EpisodeStatus::out_of_view, BmodeSensing::kOutOfViewReason);
    return false;
  }
  if (polar()) {
    if (bmode_) {
      // The snake on the B-mode image replaces the true samples and their noise model.
      out.polar = bmode_->sense(model_.slicer, X_OS, out.section.contours, rays_, ray_origin_, snake_);
      if (snake_.status != servo::SnakeStatus::ok) {
        end(EpisodeStatus::contour_lost, BmodeSensing::lost_contour_reason(snake_, config.polar_angles));
        return false;
      }
    } else {
      out.polar = ray_origin_ ? servo::sample_polar(out.section.contours, rays_, *ray_origin_)
                              : servo::sample_polar(out.section.contours, rays_);
      noise_->apply(out.polar);
    }
    servo::smooth_polar(out.polar, rays_, config.smoothing_half_window);
    if (out.polar.valid_count() < 3) {
      end(EpisodeStatus::target_lost, "fewer than three contour points were seen");
      return false;
    }
    if (normals == Normals::estimated) {
      const Eigen::Isometry3d X_BS = odometry();
      estimator_->update(out.polar, X_BS);
      const std::vector<Eigen::Vector3d> estimated = estimator_->normals(out.polar, X_BS);
      out.measurement = servo::measure_section(servo::section_of(out.polar.polygon(&estimated)), config.shape_invariants);
    } else {
      out.measurement = servo::measure_section(servo::section_of(out.polar.polygon()), config.shape_invariants);
    }
    const servo::Features& f = out.measurement.features;
    if (f.defined(servo::kXg) && f.defined(servo::kYg)) ray_origin_ = Eigen::Vector2d(f.s[servo::kXg], f.s[servo::kYg]);
    else ray_origin_.reset();
  } else {
    out.measurement = servo::measure_section(out.section.contours, config.shape_invariants);
  }
  if (!out.measurement.features.defined(config.law.features)) {
    end(EpisodeStatus::undefined_feature, out.measurement.features.undefined_explanation(config.law.features));
    return false;
  }
  if (normals != Normals::none && out.measurement.tangent()) {
    end(EpisodeStatus::undefined_feature, "the surface is tangent to the image plane along the contour");
    return false;
  }
  return true;
}

bool ServoEnv::reset(std::uint64_t seed, const std::optional<servo::Vector6d>& start_offset) {
  const SceneConfig& config = model_.config;
  seed_ = seed;
  status_.reset();
  reason_.clear();
  steps_ = 0;
  max_steps_ = options_.max_steps >= 0 ? options_.max_steps : std::max(config.max_iterations - 1, 0);
  previous_faces_.clear();
  ray_origin_.reset();
  frame_ = 0;
  target_components_ = 0;
  section_ = {};
  image_ = {};
  s_ = error_ = normalized_ = s_desired_ = servo::FeatureVector::Zero();
  L_ = L_desired_ = L_filtered_ = servo::Matrix6d::Zero();
  servo_images_ = 0;
  initial_error_ = -1;
  settled_error_ = 0;
  recent_.clear();
  window_sum_.setZero();
  pending_.assign(config.latency_frames, servo::Vector6d::Zero());
  noise_ = std::make_unique<sim::ContourNoise>(config.noise, seed, config.polar_angles);
  if (bmode()) bmode_.emplace(config.bmode, config.probe, seed);
  snake_ = {};
  estimator_ = std::make_unique<servo::NormalEstimator>(config.polar_angles, config.estimator);

  // The target: the scene's, or drawn by its rule from the seed.
  arm_.set_joint_positions(model_.arm.home_positions());
  target_ = config.target;
  if (config.target_rule) {
    const std::optional<Eigen::Isometry3d> drawn =
        draw_target(model_.slicer, model_.mesh.lower(), model_.mesh.upper(), config.probe, probe_pose(),
                    *config.target_rule, target_seed(seed));
    if (!drawn) {
      end(EpisodeStatus::no_target, "no plane of " + std::to_string(config.target_rule->attempts) +
                                        " drawn by the target rule cuts the mesh in one in-view section of at least " +
                                        std::to_string(config.target_rule->min_area_cm2) + " cm^2");
      return false;
    }
    target_ = *drawn;
  }
  if (!teleport(target_, "target")) return false;

  // s*: the mean over desired_average_frames images at rest; L(s*) from the first.
  servo::FeatureMean mean;
  for (int k = 0; k < config.desired_average_frames; ++k) {
    Sensed at_target;
    if (!sense(k > 0, model_free() ? Normals::none : Normals::mesh, at_target)) {
      reason_ = "at the target pose: " + reason_;
      return false;
    }
    if (k == 0) {
      target_components_ = static_cast<int>(at_target.section.contours.size());
      L_desired_ = at_target.measurement.L;
    }
    mean.add(at_target.measurement.features.s);
  }
  s_desired_ = mean.mean();

  // The start: a teleport, or the move-away at constant velocity (the estimator's learning phase).
  if (start_offset) {
    if (!teleport(target_ * servo::pose_from_vector(*start_offset), "start")) return false;
  } else if (config.start_mode == StartMode::offset) {
    if (!teleport(target_ * config.start_offset, "start")) return false;
  } else {
    for (int k = 0; k < config.start_iterations; ++k) {
      Sensed seen;
      if (!sense(true, Normals::none, seen)) {
        reason_ = "while moving away: " + reason_;
        return false;
      }
      if (model_free()) estimator_->observe(seen.polar, odometry());
      if (!advance(config.start_velocity)) return false;
    }
  }
  if (model_free()) estimator_->initialize();

  Sensed first;
  if (!sense(true, model_free() ? Normals::estimated : Normals::mesh, first)) return false;
  take_servo_image(first);
  return true;
}

void ServoEnv::step(const servo::Vector6d& v_S) {
  if (done()) throw std::logic_error("ServoEnv::step: the episode is over (" + reason_ + "): call reset()");
  if (!v_S.allFinite()) throw std::invalid_argument("ServoEnv::step: the twist is not finite");
  ++steps_;
  pending_.push_back(v_S);
  const servo::Vector6d applied = pending_.front();
  pending_.pop_front();
  if (!advance(applied)) return;
  Sensed seen;
  if (!sense(true, model_free() ? Normals::estimated : Normals::mesh, seen)) return;
  take_servo_image(seen);
  if (!done() && steps_ >= max_steps_) {
    status_ = EpisodeStatus::max_iterations;
    reason_ = "iteration limit reached before convergence";
  }
}

servo::FeatureVector ServoEnv::normalize(const servo::FeatureVector& e) const {
  servo::FeatureVector n = e;
  const double size = s_desired_[servo::kSqrtA] > 0 ? s_desired_[servo::kSqrtA] : 1.0;
  for (int k : {servo::kXg, servo::kYg, servo::kSqrtA}) n[k] /= size;
  for (int k : {servo::kPhi1, servo::kPhi2}) n[k] /= std::max(std::abs(s_desired_[k]), 1.0);
  return n;
}

void ServoEnv::take_servo_image(const Sensed& seen) {
  const SceneConfig& config = model_.config;
  section_ = seen.section;
  if (options_.binary_image) image_ = sim::rasterize(section_.contours, config.probe);
  s_ = seen.measurement.features.s;
  L_ = seen.measurement.L;
  error_ = servo::masked(servo::feature_error(s_, s_desired_), config.law.features);
  const double error_norm = error_.norm();
  if (initial_error_ < 0) initial_error_ = error_norm;
  const servo::Matrix6d L_now = servo::choose_interaction(config.interaction, L_, L_desired_);
  L_filtered_ = servo_images_ == 0 ? L_now
                                   : L_filtered_ + (L_now - L_filtered_) / (1.0 + config.interaction_filter_frames);
  ++servo_images_;
  normalized_ = normalize(error_);
  recent_.push_back(normalized_);
  window_sum_ += recent_.back();
  if (static_cast<int>(recent_.size()) > config.settle_iterations) window_sum_ -= recent_.front(), recent_.pop_front();
  settled_error_ = (window_sum_ / recent_.size()).lpNorm<Eigen::Infinity>();
  if (static_cast<int>(recent_.size()) == config.settle_iterations && settled_error_ < config.feature_tolerance) {
    end(EpisodeStatus::converged, "features converged");
  } else if (error_norm > config.divergence_factor * std::max(initial_error_, 1e-3)) {
    end(EpisodeStatus::diverged, "feature error " + std::to_string(error_norm) + " grew past " +
                                     std::to_string(config.divergence_factor) + " x its start");
  }
}

servo::Vector6d ServoEnv::control_law_twist() const {
  if (servo_images_ == 0) return servo::Vector6d::Zero();
  return servo::velocity_command(L_filtered_, error_, model_.config.law).velocity;
}

}  // namespace usvs::bench
