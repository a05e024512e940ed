#include "bench/loop/episode.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>

#include "servo/control_law.h"
#include "servo/measurement.h"
#include "servo/motion/motion_compensation.h"
#include "servo/normal_estimator.h"
#include "servo/observability.h"
#include "servo/polar_contour.h"
#include "sim/imaging/contour_noise.h"
#include "sim/imaging/imager.h"

namespace usvs::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr double kDegrees = 180.0 / std::numbers::pi;


// The q-th percentile (nearest rank) of v, reordering v.
double percentile_in_place(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const size_t k = static_cast<size_t>(std::lround(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// What the probe saw in one image, or why it saw nothing usable.
struct Observation {
  sim::PlaneSection section;              // the true cut (the simulator's truth)
  servo::PolarContour polar;              // polar sensing: the noisy samples
  servo::SectionMeasurement measurement;  // features (and L when normals were available)
  std::optional<EpisodeStatus> failure;
  std::string reason;
  double normal_error_median_deg = 0, normal_error_p95_deg = 0;
  SnakeReport snake;  // sensing.source bmode
};

constexpr double kRedundantWeightFloor = 1e-3;

class Episode {
 public:
  Episode(const SceneModel& model, const EpisodeOptions& options)
      : model_(model), config_(model.config), options_(options), arm_(model.arm),
        X_OW_(model.X_WO.inverse()), target_(model.config.target),
        noise_(config_.noise, options.seed, config_.polar_angles), rays_(config_.polar_angles),
        estimator_(config_.polar_angles, config_.estimator),
        motion_(config_.motion, options.seed,
                (config_.start_iterations + config_.max_iterations + 1) / config_.servo_rate_hz + 1) {
    result_.seed = options.seed;
    if (config_.sensing_source == SensingSource::bmode) bmode_.emplace(config_.bmode, config_.probe, options.seed);
    result_.object_moving = motion_.moving();
  }

  EpisodeResult run() {
    const auto t0 = Clock::now();
    if (place_at_target() && capture_target() && leave_target()) servo_loop();
    finish(t0);
    return std::move(result_);
  }

 private:
  // The truth: the simulated probe pose in the object frame.
  // A moving object: X_OS(t) = X_WO(t)^-1 X_WS, X_WO(t) = X_WO(rest) M(t).
  Eigen::Isometry3d probe_pose() const {
    return motion_.moving() ? object_pose_world().inverse() * arm_.probe_pose_world() : X_OW_ * arm_.probe_pose_world();
  }
  Eigen::Isometry3d object_pose_world() const { return model_.X_WO * motion_.displacement(arm_.time()); }
  // What the robot reports: forward kinematics of the joints with the calibration bias.
  Eigen::Isometry3d odometry() const { return arm_.probe_pose_world() * config_.odometry_bias; }
  double servo_period() const { return 1.0 / config_.servo_rate_hz; }
  bool polar() const { return config_.contour == ContourSensing::polar; }
  bool model_free() const { return config_.normals == NormalSource::estimated; }
  bool redundant() const { return config_.redundant.any(); }

  void fail(EpisodeStatus status, std::string reason) {
    result_.status = status;
    result_.reason = std::move(reason);
    arm_.command_twist(servo::Vector6d::Zero());
  }

  bool teleport(const Eigen::Isometry3d& X_OS, const char* what) {
    // After a jump the contour is seeded anew, as a user would re-seed a snake.
    ray_origin_.reset();
    if (bmode_) bmode_->reset();
    const double residual = arm_.teleport_to((motion_.moving() ? object_pose_world() : model_.X_WO) * X_OS);
    if (residual > 1e-8) {
      fail(EpisodeStatus::unreachable, std::string("inverse kinematics could not reach the ") + what +
                                           " pose (residual " + std::to_string(residual) + ")");
      return false;
    }
    return true;
  }

  bool place_at_target() {
    arm_.set_joint_positions(model_.arm.home_positions());
    if (config_.target_rule) {
      const std::optional<Eigen::Isometry3d> drawn =
          draw_target(model_.slicer, model_.mesh.lower(), model_.mesh.upper(), config_.probe, probe_pose(),
                      *config_.target_rule, target_seed(options_.seed));
      if (!drawn) {
        fail(EpisodeStatus::no_target, "no plane of " + std::to_string(config_.target_rule->attempts) +
                                           " drawn by the target rule cuts the mesh in one in-view section of at "
                                           "least " + std::to_string(config_.target_rule->min_area_cm2) + " cm^2");
        return false;
      }
      target_ = *drawn;
      result_.target_drawn = true;
    }
    result_.target = target_;
    return teleport(target_, "target");
  }

  // Cuts, checks and samples the section at the current pose. `estimate` selects the normals
  // of the measurement's L: none (features only), the mesh's, or the estimator's.
  enum class Normals { none, mesh, estimated };
  Observation observe(bool tracked, Normals normals) {
    const auto t0 = Clock::now();
    Observation out;
    const Eigen::Isometry3d X_OS = probe_pose();
    const bool full = !tracked || previous_faces_.empty() || frame_ % config_.full_slice_period == 0;
    out.section = full ? model_.slicer.slice(X_OS) : model_.slicer.slice_near(X_OS, previous_faces_);
    ++frame_;
    previous_faces_ = out.section.faces;
    if (const auto failure = unusable_section(out.section, config_, target_components_)) {
      out.failure = failure->status;
      out.reason = failure->reason;
    } else if (bmode_ && !bmode_->simulator().section_in_view(out.section.contours)) {
      // A convex sector (or a steered frame) shows less than the probe's rectangle: its corners are black.
      out.failure = EpisodeStatus::out_of_view;
      out.reason = BmodeSensing::kOutOfViewReason;
    } else if (polar()) {
      measure_polar(out, normals);
    } else {
      out.measurement = servo::measure_section(out.section.contours, config_.shape_invariants, redundant());
    }
    if (!out.failure) check_measurement(out, normals);
    result_.time_sensing_s += seconds_since(t0);
    return out;
  }

  // The rays start from the centre of gravity of the previous image's observed (noisy, smoothed)
  // contour: a real system never knows the true section's centre. The first image after a start
  // or a jump has no previous one; its rays start from the true centre, the seed point a user
  // gives the paper's polar snake.
  void measure_polar(Observation& out, Normals normals) {
    if (bmode_) {
      // The snake on the B-mode image replaces the true samples and their noise model.
      out.polar = bmode_->sense(model_.slicer, probe_pose(), out.section.contours, rays_, ray_origin_, out.snake);
      if (out.snake.status != servo::SnakeStatus::ok) {
        out.failure = EpisodeStatus::contour_lost;
        out.reason = BmodeSensing::lost_contour_reason(out.snake, config_.polar_angles);
        return;
      }
    } else {
      out.polar = ray_origin_ ? servo::sample_polar(out.section.contours, rays_, *ray_origin_)
                              : servo::sample_polar(out.section.contours, rays_);
      if (!out.polar.star_shaped) ++result_.non_star_frames;
      noise_.apply(out.polar);
    }
    servo::smooth_polar(out.polar, rays_, config_.smoothing_half_window);
    if (out.polar.valid_count() < 3) {
      out.failure = EpisodeStatus::target_lost;
      out.reason = "fewer than three contour points were seen";
      return;
    }
    if (normals != Normals::estimated) {
      out.measurement = servo::measure_section(servo::section_of(out.polar.polygon()), config_.shape_invariants, redundant());
      remember_ray_origin(out.measurement);
      return;
    }
    const Eigen::Isometry3d X_BS = odometry();
    estimator_.update(out.polar, X_BS);
    const std::vector<Eigen::Vector3d> estimated = estimator_.normals(out.polar, X_BS);
    out.measurement = servo::measure_section(servo::section_of(out.polar.polygon(&estimated)), config_.shape_invariants, redundant());
    remember_ray_origin(out.measurement);
    // Only traced episodes report it: ~360 angles and two selections per image, a few per cent
    // of an untraced batch trial that never writes it.
    if (!options_.record_trace) return;
    // The estimator against the truth (the mesh normals the samples lie on). The angle falls as
    // its cosine rises: the q-th percentile of the angles is the acos of the q-th percentile of
    // the negated cosines.
    std::vector<double> negated_cosines;
    for (int k = 0; k < config_.polar_angles; ++k)
      if (out.polar.samples[k].valid && estimated[k].squaredNorm() > 0)
        negated_cosines.push_back(-servo::normal_cosine(estimated[k], out.polar.samples[k].surface_normal));
    if (!negated_cosines.empty()) {
      out.normal_error_median_deg = kDegrees * std::acos(-percentile_in_place(negated_cosines, 0.5));
      out.normal_error_p95_deg = kDegrees * std::acos(-percentile_in_place(negated_cosines, 0.95));
    }
  }

  // The observed contour's centre of gravity (xg, yg of its moments) for the next image's rays.
  void remember_ray_origin(const servo::SectionMeasurement& m) {
    const servo::Features& f = m.features;
    if (f.defined(servo::kXg) && f.defined(servo::kYg)) ray_origin_ = Eigen::Vector2d(f.s[servo::kXg], f.s[servo::kYg]);
    else ray_origin_.reset();
  }

  void check_measurement(Observation& out, Normals normals) {
    if (!out.measurement.features.defined(config_.law.features)) {
      out.failure = EpisodeStatus::undefined_feature;
      out.reason = out.measurement.features.undefined_explanation(config_.law.features);
    } else if (normals != Normals::none && out.measurement.tangent()) {
      out.failure = EpisodeStatus::undefined_feature;
      out.reason = "the surface is tangent to the image plane along the contour";
    }
  }

  bool capture_target() {
    // s*: the mean over `desired_average_frames` images at rest, as a real system learns its
    // target; L(s*) from the mesh normals (used by the desired and mean choices). The probe
    // does not move: one full slice finds every component, the other images track it.
    servo::FeatureMean mean;
    sim::PlaneSection true_section;  // the first image's cut: the truth at the target
    for (int k = 0; k < config_.desired_average_frames; ++k) {
      const Observation target = observe(k > 0, model_free() ? Normals::none : Normals::mesh);
      if (target.failure) {
        fail(*target.failure, "at the target pose: " + target.reason);
        return false;
      }
      if (k == 0) {
        target_components_ = static_cast<int>(target.section.contours.size());
        L_desired_ = target.measurement.L;
        L_redundant_desired_ = target.measurement.L_redundant;
        true_section = target.section;
        // The model-free servo knows no normal at the target yet: it keeps the target's contour
        // and pose, and evaluates its estimated curves there every image
        // (estimated_desired_measurement). The first image's contour: s* averages
        // desired_average_frames images, L(s*) takes one (under noise, one noisy contour).
        target_polar_ = target.polar;
        X_B_target_ = odometry();
      }
      mean.add(target.measurement.features.s);
      s_redundant_desired_ += target.measurement.redundant.s / config_.desired_average_frames;
    }
    s_desired_ = mean.mean();
    result_.s_desired = s_desired_;
    redundant_base_.mask = config_.redundant;
    redundant_base_.feature_weights = normalized_error(servo::FeatureVector::Ones());
    for (int k = 0; k < servo::kRedundantCount; ++k)
      redundant_base_.weights[k] = 1.0 / std::max(std::abs(s_redundant_desired_[k]), kRedundantWeightFloor);
    X_WS_still_ = arm_.probe_pose_world();
    result_.target_captured = true;
    // The truth for the report only (the servo never sees it): the exact L(s*) of the true
    // section, from which the observable directions of the pose come (servo/observability.h).
    // With exact contours it is the L just measured; polar samples (noisy or not) measure another.
    const servo::SectionMeasurement truth =
        servo::measure_section(true_section.contours, config_.shape_invariants, config_.redundant.any());
    const servo::Matrix6d L_true = polar() ? truth.L : L_desired_;
    observability_ = servo::observability(L_true, config_.law.features, config_.law.rotation_length);
    result_.interaction_rank_at_target = observability_.rank;
    result_.pose_observable = observability_.pose_observable();
    const Eigen::VectorXd sv = servo::scaled_singular_values(model_free() ? L_true : L_desired_, config_.law.features,
                                                             config_.law.rotation_length);
    // The law's own rows at its equilibrium: the redundant ones too, with their weights, on the
    // true L (truth is measured with the redundant rows when the law has them). Undefined (NaN) where the driving rows lose rank: a pseudo-inverse there would
    // report round-off.
    const servo::ContourErrorEffect contour_error =
        servo::contour_error_effect(true_section.contours, truth, config_.law.features, kReferenceContourError,
                                    kReferenceContourLength, &redundant_base_);
    const bool full_rank = observability_.rank == static_cast<int>(config_.law.features.count());
    constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();
    result_.contour_error_position_mm =
        contour_error.defined && full_rank ? 1e3 * contour_error.spread.position : kUndefined;
    result_.contour_error_rotation_deg =
        contour_error.defined && full_rank ? kDegrees * contour_error.spread.rotation : kUndefined;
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

  void record(const char* phase, int iteration, const Observation& seen, const servo::FeatureVector& error,
              const servo::Vector6d& v, const servo::ControlCommand* command) {
    if (!options_.record_trace) return;
    TraceRow row;
    row.iteration = iteration;
    row.phase = phase;
    row.time = arm_.time();
    row.s = seen.measurement.features.s;
    row.s_desired = s_desired_;
    row.error = error;
    row.v_command = v;
    row.v_achieved = arm_.achieved_twist();
    const Eigen::Isometry3d X = probe_pose();
    row.pose = servo::pose_to_vector(X);
    row.joints = arm_.joint_positions();
    const servo::PoseError pe = servo::pose_error(X, target_);
    row.position_error_mm = 1e3 * pe.position_norm();
    row.rotation_error_deg = kDegrees * pe.rotation_norm();
    if (command) {
      row.min_singular_value = command->min_singular_value;
      row.condition_number = command->condition_number;
    }
    row.normal_error_median_deg = seen.normal_error_median_deg;
    row.normal_error_p95_deg = seen.normal_error_p95_deg;
    if (bmode_) {
      row.snake_status = servo::snake_status_name(seen.snake.status);
      row.snake_energy = seen.snake.energy;
      row.snake_iterations = seen.snake.iterations;
      row.snake_lost_rays = seen.snake.lost_rays;
      row.snake_frame = static_cast<long>(bmode_->frames_rendered()) - 1;
      row.snake_centre = seen.polar.centre;
      for (const servo::PolarSample& sample : seen.polar.samples)
        row.snake_radii.push_back(sample.valid ? (sample.point - seen.polar.centre).norm()
                                               : std::numeric_limits<double>::quiet_NaN());
    }
    if (motion_.moving()) row.object_pose = servo::pose_to_vector(object_pose_world());
    result_.trace.push_back(std::move(row));
  }

  bool leave_target() {
    if (config_.start_mode == StartMode::offset) return teleport(target_ * config_.start_offset, "start");
    // The learning phase: a constant twist away from the target; the estimator stores the polar
    // points of the last `window` images and fits its initial estimate from them.
    for (int k = 0; k < config_.start_iterations; ++k) {
      const Observation seen = observe(true, Normals::none);
      if (seen.failure) {
        fail(*seen.failure, "while moving away: " + seen.reason);
        return false;
      }
      if (model_free()) estimator_.observe(seen.polar, odometry());
      record("move_away", k, seen, servo::feature_error(seen.measurement.features.s, s_desired_),
             config_.start_velocity, nullptr);
      if (!advance_arm(config_.start_velocity)) return false;
    }
    if (model_free()) estimator_.initialize();
    return true;
  }

  // The model-free L(s*): the target's contour (captured at {Ri}, where the estimator's curves
  // start) with the normals of the current curve estimates at it. The move-away's first images
  // are near the target, so the curves are best known there; re-evaluated every image, it
  // follows the estimator as it refines.
  servo::SectionMeasurement estimated_desired_measurement() const {
    const std::vector<Eigen::Vector3d> normals = estimator_.normals(target_polar_, X_B_target_);
    return servo::measure_section(servo::section_of(target_polar_.polygon(&normals)), config_.shape_invariants, redundant());
  }

  // The redundant invariants' rows for the least-squares law: their L chosen as the six's (current,
  // desired or mean; no low-pass), their error to s_r*, and weights that make each a relative
  // error, 1 / max(|s_r*|, kRedundantWeightFloor). The six keep normalized_error's weights. With
  // the six's weight (1 / max(|s*|, 1)) the invariants, of order 1e-3..1e-1, barely enter the least
  // squares and change nothing; as relative errors they remove most ambiguous convergences
  // (README, "Anatomy nobody tuned"). The floor keeps an invariant near zero from dominating.
  servo::RedundantRows redundant_rows(const servo::SectionMeasurement& m) const {
    servo::RedundantRows rows = redundant_base_;
    if (!m.redundant.defined) rows.mask.reset();
    rows.L = servo::choose_interaction(config_.interaction, m.L_redundant, L_redundant_desired_);
    rows.error = m.redundant.s - s_redundant_desired_;
    return rows;
  }

  // Feature errors made comparable: lengths (xg, yg, sqrt a) over the target's sqrt(a*), alpha in
  // radians, phi1 and phi2 over max(|phi*|, 1).
  servo::FeatureVector normalized_error(const servo::FeatureVector& e) const {
    servo::FeatureVector n = e;
    const double size = s_desired_[servo::kSqrtA] > 0 ? s_desired_[servo::kSqrtA] : 1.0;
    for (int k : {servo::kXg, servo::kYg, servo::kSqrtA}) n[k] /= size;
    for (int k : {servo::kPhi1, servo::kPhi2}) n[k] /= std::max(std::abs(s_desired_[k]), 1.0);
    return n;
  }

  void servo_loop() {
    const servo::FeatureMask& mask = config_.law.features;
    double initial_error = -1;
    std::deque<servo::FeatureVector> recent;
    servo::FeatureVector window_sum = servo::FeatureVector::Zero();
    std::deque<servo::Vector6d> pending(config_.latency_frames, servo::Vector6d::Zero());
    std::vector<double> normal_medians, normal_p95s;
    servo::Matrix6d L_filtered = servo::Matrix6d::Zero();
    const bool moving = motion_.moving();
    // A moving target never settles: its episode servos for a fixed time (scene.h stop.tracking_*).
    const int iterations =
        moving ? std::min(config_.max_iterations,
                          static_cast<int>(std::ceil((config_.tracking_after_s + config_.tracking_duration_s) *
                                                     config_.servo_rate_hz - 1e-9)))
               : config_.max_iterations;
    std::optional<servo::PeriodicDisturbanceEstimator> compensator;
    if (config_.compensation)
      compensator.emplace(servo::PeriodicEstimatorSettings{
          .period = config_.compensation_period_s > 0 ? config_.compensation_period_s : config_.motion.nominal_period(),
          .harmonics = config_.compensation_harmonics,
          .forgetting = std::exp(-1.0 / (config_.servo_rate_hz * config_.compensation_memory_s)),
          .prior = 1});
    std::optional<Eigen::Isometry3d> X_before;  // the odometry at the previous image (compensation)
    servo::FeatureVector s_before = servo::FeatureVector::Zero();
    servo::Matrix6d L_before = servo::Matrix6d::Zero();
    for (int k = 0; k < iterations; ++k) {
      result_.iterations = k + 1;
      const Observation seen = observe(true, model_free() ? Normals::estimated : Normals::mesh);
      if (seen.failure) {
        fail(*seen.failure, seen.reason);
        break;
      }
      if (model_free()) {
        normal_medians.push_back(seen.normal_error_median_deg);
        normal_p95s.push_back(seen.normal_error_p95_deg);
      }
      const auto t0 = Clock::now();
      const servo::FeatureVector error = servo::masked(servo::feature_error(seen.measurement.features.s, s_desired_), mask);
      const double error_norm = error.norm();
      if (initial_error < 0) initial_error = error_norm;
      result_.final_feature_error = error_norm;
      // The model-free L(s*) follows the curves: evaluated again only when they changed.
      if (model_free() && config_.interaction != servo::InteractionChoice::current &&
          estimator_.revision() != desired_revision_) {
        const servo::SectionMeasurement at_target = estimated_desired_measurement();
        L_desired_ = at_target.L;
        L_redundant_desired_ = at_target.L_redundant;
        desired_revision_ = estimator_.revision();
      }
      const servo::Matrix6d L_now = servo::choose_interaction(config_.interaction, seen.measurement.L, L_desired_);
      L_filtered = k == 0 ? L_now : L_filtered + (L_now - L_filtered) / (1.0 + config_.interaction_filter_frames);
      const servo::Matrix6d& L_hat = L_filtered;
      if (moving && k >= config_.tracking_after_s * config_.servo_rate_hz - 1e-9) track(error_norm);
      // Feedforward: v = -L^+ (lambda e + d_hat) is the law's command for e + d_hat / lambda.
      servo::FeatureVector driven = error;
      if (compensator) {
        const double dt = servo_period(), t = arm_.time();
        const Eigen::Isometry3d X_now = odometry();
        const servo::FeatureVector& s_now = seen.measurement.features.s;
        if (X_before) {
          const servo::Vector6d u = servo::twist_log(X_before->inverse() * X_now) / dt;
          compensator->update(t - dt / 2, servo::feature_disturbance(s_now, s_before, 0.5 * (L_hat + L_before), u, dt, mask));
        }
        X_before = X_now, s_before = s_now, L_before = L_hat;
        driven += servo::masked(compensator->predict(t + dt * (0.5 + config_.latency_frames)), mask) / config_.law.gain;
      }
      const servo::ControlCommand command =
          redundant() ? servo::redundant_velocity_command(L_hat, driven, redundant_rows(seen.measurement), config_.law)
                      : servo::velocity_command(L_hat, driven, config_.law);
      result_.condition_number_final = command.condition_number;
      result_.time_servo_s += seconds_since(t0);
      record("servo", k, seen, error, command.velocity, &command);
      remember_pose_error();
      result_.speed_limited_iterations += command.limited;

      // Converged when the normalized error, averaged over the last settle_iterations images,
      // is within the tolerance: the average lets a noisy error settle inside its noise band.
      recent.push_back(normalized_error(error));
      window_sum += recent.back();
      if (static_cast<int>(recent.size()) > config_.settle_iterations) window_sum -= recent.front(), recent.pop_front();
      const double settled_error = (window_sum / recent.size()).lpNorm<Eigen::Infinity>();
      result_.final_normalized_error = settled_error;
      if (!moving && static_cast<int>(recent.size()) == config_.settle_iterations &&
          settled_error < config_.feature_tolerance) {
        result_.status = EpisodeStatus::converged;
        result_.converged = true;
        result_.reason = "features converged";
        arm_.command_twist(servo::Vector6d::Zero());
        break;
      }
      // A moving target's error is the motion's size, not a divergence (it fails by losing the section).
      if (!moving && error_norm > config_.divergence_factor * std::max(initial_error, 1e-3)) {
        fail(EpisodeStatus::diverged, "feature error " + std::to_string(error_norm) + " grew past " +
                                          std::to_string(config_.divergence_factor) + " x its start");
        break;
      }
      if (command.singular) {
        fail(EpisodeStatus::singular_interaction,
             "L_hat is singular (smallest scaled singular value " + std::to_string(command.min_singular_value) + ")");
        break;
      }
      // Latency: the command reaches the arm `latency_frames` images later.
      pending.push_back(command.velocity);
      const servo::Vector6d applied = pending.front();
      pending.pop_front();
      if (!advance_arm(applied)) break;
      if (k + 1 == iterations && moving) {
        result_.status = EpisodeStatus::tracked;
        result_.reason = "moving target followed for " + std::to_string(iterations) + " images";
      } else if (k + 1 == config_.max_iterations) {
        result_.status = EpisodeStatus::max_iterations;
        result_.reason = "iteration limit reached before convergence";
      }
    }
    if (moving) finish_tracking();
    result_.normal_error_median_deg = percentile_in_place(normal_medians, 0.5);
    result_.normal_error_p95_deg = percentile_in_place(normal_p95s, 0.5);
  }

  // The pose error at this servo iteration's image (as its trace row has it), kept for the
  // last-iterations mean whether or not the episode is traced: a batch's results.csv reports it.
  void remember_pose_error() {
    const servo::PoseError pe = servo::pose_error(probe_pose(), target_);
    last_pose_errors_.emplace_back(1e3 * pe.position_norm(), kDegrees * pe.rotation_norm());
    if (static_cast<int>(last_pose_errors_.size()) > kLastIterations) last_pose_errors_.pop_front();
  }

  // One image of the tracking window: the probe against the moving target, and the probe that
  // does nothing (held where the target was at capture) against it.
  void track(double feature_error_norm) {
    const servo::PoseError pe = servo::pose_error(probe_pose(), target_);
    track_mm_.push_back(1e3 * pe.position_norm());
    track_deg_.push_back(kDegrees * pe.rotation_norm());
    track_feature_sq_ += feature_error_norm * feature_error_norm;
    const Eigen::Isometry3d X_still = object_pose_world().inverse() * X_WS_still_;
    const servo::PoseError ps = servo::pose_error(X_still, target_);
    still_mm_.push_back(1e3 * ps.position_norm());
    still_deg_.push_back(kDegrees * ps.rotation_norm());
    const sim::PlaneSection cut = model_.slicer.slice(X_still);
    const servo::SectionMeasurement m =
        cut.empty() ? servo::SectionMeasurement{} : servo::measure_section(cut.contours, config_.shape_invariants);
    if (cut.empty() || !m.features.defined(config_.law.features)) {
      ++result_.tracking.still_lost_frames;
    } else {
      still_feature_sq_ += servo::masked(servo::feature_error(m.features.s, s_desired_), config_.law.features).squaredNorm();
      ++still_feature_samples_;
    }
  }

  static double rms(const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x * x;
    return v.empty() ? 0 : std::sqrt(sum / v.size());
  }

  void finish_tracking() {
    TrackingMetrics& m = result_.tracking;
    m.samples = static_cast<int>(track_mm_.size());
    m.rms_mm = rms(track_mm_), m.rms_deg = rms(track_deg_);
    m.still_rms_mm = rms(still_mm_), m.still_rms_deg = rms(still_deg_);
    m.feature_rms = m.samples ? std::sqrt(track_feature_sq_ / m.samples) : 0;
    m.still_feature_rms = still_feature_samples_ ? std::sqrt(still_feature_sq_ / still_feature_samples_) : 0;
    m.p95_mm = percentile_in_place(track_mm_, 0.95), m.p95_deg = percentile_in_place(track_deg_, 0.95);
    m.still_p95_mm = percentile_in_place(still_mm_, 0.95), m.still_p95_deg = percentile_in_place(still_deg_, 0.95);
  }

  void finish(Clock::time_point t0) {
    const servo::PoseError pe = servo::pose_error(probe_pose(), target_);
    result_.position_error_mm = 1e3 * pe.position_norm();
    result_.rotation_error_deg = kDegrees * pe.rotation_norm();
    if (result_.target_captured) {
      const servo::ObservableError observable = servo::observable_pose_error(observability_, probe_pose(), target_);
      result_.observable_position_error_mm = 1e3 * observable.position;
      result_.observable_rotation_error_deg = kDegrees * observable.rotation;
    }
    // Only an episode that converged can have recovered the pose: a failed one may stop near the
    // target (or never leave it) without the servo having brought it there.
    result_.pose_recovered = result_.converged && result_.position_error_mm <= config_.success_position_mm &&
                             result_.rotation_error_deg <= config_.success_rotation_deg;
    result_.outcome = result_.status == EpisodeStatus::tracked ? Outcome::tracked
                      : !result_.converged        ? Outcome::failed
                      : !result_.pose_observable ? Outcome::unobservable
                      : result_.pose_recovered   ? Outcome::recovered
                                                 : Outcome::ambiguous;
    // The pose error averaged over the last servo iterations: what a noisy steady state ends at.
    double position = 0, rotation = 0;
    for (const auto& [mm, deg] : last_pose_errors_) position += mm, rotation += deg;
    const double rows = static_cast<double>(last_pose_errors_.size());
    result_.position_error_mm_last25 = rows > 0 ? position / rows : result_.position_error_mm;
    result_.rotation_error_deg_last25 = rows > 0 ? rotation / rows : result_.rotation_error_deg;
    result_.sim_time_s = arm_.time();
    result_.wall_time_s = seconds_since(t0);
    result_.realtime_factor = result_.wall_time_s > 0 ? result_.sim_time_s / result_.wall_time_s : 0;
  }

  const SceneModel& model_;
  const SceneConfig& config_;
  const EpisodeOptions options_;
  sim::ArmState arm_;
  const Eigen::Isometry3d X_OW_;
  Eigen::Isometry3d target_;  // the scene's target, or the one drawn by its rule
  sim::ContourNoise noise_;
  const servo::PolarRays rays_;
  servo::NormalEstimator estimator_;
  std::optional<BmodeSensing> bmode_;  // sensing.source bmode
  EpisodeResult result_;
  sim::ContourFaces previous_faces_;  // the last image's cut, where the next one starts
  std::optional<Eigen::Vector2d> ray_origin_;  // polar sensing: the previous observed centre
  static constexpr int kLastIterations = 25;   // EpisodeResult::position_error_mm_last25
  std::deque<std::pair<double, double>> last_pose_errors_;  // (mm, deg) of the last servo images
  servo::Observability observability_;
  long frame_ = 0;
  int target_components_ = 0;
  servo::FeatureVector s_desired_ = servo::FeatureVector::Zero();
  servo::Matrix6d L_desired_ = servo::Matrix6d::Zero();
  servo::RedundantVector s_redundant_desired_ = servo::RedundantVector::Zero();  // servo.redundant_features
  servo::RedundantInteraction L_redundant_desired_ = servo::RedundantInteraction::Zero();
  servo::PolarContour target_polar_;  // model-free: the target's contour and odometry pose
  Eigen::Isometry3d X_B_target_ = Eigen::Isometry3d::Identity();
  std::optional<std::uint64_t> desired_revision_;  // the estimator's revision L_desired_ is of
  servo::RedundantRows redundant_base_;  // what the redundant rows take from the target (mask, weights)
  EpisodeMotion motion_;
  Eigen::Isometry3d X_WS_still_ = Eigen::Isometry3d::Identity();  // the probe at the target, at capture
  std::vector<double> track_mm_, track_deg_, still_mm_, still_deg_;
  double track_feature_sq_ = 0, still_feature_sq_ = 0;
  int still_feature_samples_ = 0;
};

}  // namespace

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::recovered: return "recovered";
    case Outcome::unobservable: return "unobservable";
    case Outcome::ambiguous: return "ambiguous";
    case Outcome::failed: return "failed";
    case Outcome::tracked: return "tracked";
  }
  return "?";
}

std::optional<SectionFailure> unusable_section(const sim::PlaneSection& section, const SceneConfig& config,
                                               int target_components) {
  if (section.empty()) return SectionFailure{EpisodeStatus::target_lost, "the image plane no longer cuts the object"};
  if (!sim::section_in_view(section.contours, config.probe))
    return SectionFailure{EpisodeStatus::out_of_view, "the section left the probe's field of view"};
  if (!config.allow_split && target_components > 0 && static_cast<int>(section.contours.size()) > target_components)
    return SectionFailure{EpisodeStatus::section_split, "the section split into " + std::to_string(section.contours.size()) +
                                                            " components (" + std::to_string(target_components) +
                                                            " at the target)"};
  return std::nullopt;
}

std::string outcome_label(const EpisodeResult& r) {
  return r.outcome == Outcome::failed ? status_name(r.status) : outcome_name(r.outcome);
}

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
    case EpisodeStatus::no_target: return "no_target";
    case EpisodeStatus::contour_lost: return "contour_lost";
    case EpisodeStatus::tracked: return "tracked";
  }
  return "?";
}

EpisodeResult run_episode(const SceneModel& model, const EpisodeOptions& options) {
  return Episode(model, options).run();
}

}  // namespace usvs::bench
