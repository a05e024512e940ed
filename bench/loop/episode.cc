#include "bench/loop/episode.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <tuple>

#include "bench/scene/seeds.h"
#include "bench/scene/target_rule.h"
#include "servo/se3.h"
#include "servo/control_law.h"
#include "servo/polar_contour.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Adds a scope's wall time to `total` when timing is on (EpisodeEngineOptions::time_stages).
class StageTimer {
 public:
  StageTimer(bool on, double& total) : total_(on ? &total : nullptr), t0_(on ? Clock::now() : Clock::time_point{}) {}
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;
  ~StageTimer() {
    if (total_) *total_ += seconds_since(t0_);
  }

 private:
  double* total_;
  Clock::time_point t0_;
};

constexpr double kDegrees = 180.0 / std::numbers::pi;

}  // namespace

Episode::Episode(const SceneModel& model, const EpisodeEngineOptions& options)
    : model_(model), options_(options), X_OW_(model.X_WO.inverse()), law_(model.config),
      delay_(model.config.latency_frames) {
  status_ = EpisodeStatus::no_target;
  result_.status = EpisodeStatus::no_target;
  result_.reason = "reset() was not called";
}

Eigen::Isometry3d Episode::object_pose_world() const {
  return motion_.moving() ? model_.X_WO * motion_.displacement(arm_->time()) : model_.X_WO;
}

// A moving object: X_OS(t) = X_WO(t)^-1 X_WS, X_WO(t) = X_WO(rest) M(t).
Eigen::Isometry3d Episode::probe_pose() const {
  return motion_.moving() ? object_pose_world().inverse() * arm_->probe_pose_world() : X_OW_ * arm_->probe_pose_world();
}

// What the robot reports: forward kinematics of the joints with the calibration bias.
Eigen::Isometry3d Episode::odometry() const { return arm_->probe_pose_world() * model_.config.odometry_bias; }

double Episode::position_error_mm() const { return 1e3 * servo::pose_error(probe_pose(), target_).position_norm(); }
double Episode::rotation_error_deg() const {
  return kDegrees * servo::pose_error(probe_pose(), target_).rotation_norm();
}

void Episode::end(EpisodeStatus status, std::string reason) {
  status_ = status;
  result_.status = status;
  result_.reason = std::move(reason);
  result_.converged = status == EpisodeStatus::converged;
  arm_->command_twist(servo::Vector6d::Zero());
}

bool Episode::teleport(const Eigen::Isometry3d& X_OS, const char* what) {
  sensor_->restart();
  for (ImagePlane& plane : planes_) plane.sensor->restart();
  const double residual = arm_->teleport_to(object_pose_world() * X_OS);
  if (residual > 1e-8) {
    end(EpisodeStatus::unreachable, std::string("inverse kinematics could not reach the ") + what + " pose (residual " +
                                        std::to_string(residual) + ")");
    return false;
  }
  return true;
}

bool Episode::advance_arm(const servo::Vector6d& v) {
  sim::ArmFaults faults;
  {
    const StageTimer timer(options_.time_stages, result_.time_physics_s);
    arm_->command_twist(v);
    faults = arm_->advance(servo_period());
  }
  if (faults.joint_limit) end(EpisodeStatus::joint_limit, "joint limit: " + faults.detail);
  else if (faults.unstable) end(EpisodeStatus::unstable, "physics: " + faults.detail);
  return !faults.any();
}

bool Episode::reset(std::uint64_t seed, const std::optional<servo::Vector6d>& start_offset) {
  const SceneConfig& config = model_.config;
  started_ = Clock::now();
  result_ = {};
  result_.seed = seed;
  status_.reset();
  if (arm_) arm_->reset();
  else arm_.emplace(model_.arm);
  sensor_ = make_sensor(model_, seed);  // under servo.law = intensity, a B-mode image sensor
  intensity_.reset();
  model_free_normals_.reset();
  if (model_free()) model_free_normals_.emplace(config);
  motion_ = EpisodeMotion(config.motion, seed,
                          (config.start_iterations + config.max_iterations + 1) / config.servo_rate_hz + 1);
  result_.object_moving = motion_.moving();
  delay_ = CommandDelay(config.latency_frames);
  // A moving target never settles: its episode servos for a fixed time (scene.h stop.tracking_*).
  image_limit_ = motion_.moving() ? std::min(config.max_iterations,
                                             static_cast<int>(std::ceil(
                                                 (config.tracking_after_s + config.tracking_duration_s) *
                                                     config.servo_rate_hz -
                                                 1e-9)))
                                  : config.max_iterations;
  target_ = config.target;
  model_placement_.reset();
  if (config.registration.active()) {
    model_placement_ = draw_model_placement(config.registration, 0.5 * (model_.mesh.lower() + model_.mesh.upper()), seed);
    Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();
    placement.linear() = model_placement_->rotation;
    placement.translation() = model_placement_->offset;
    result_.model_placement = servo::pose_to_vector(placement);
    result_.model_scale = model_placement_->scale;
  }
  tracker_.reset();
  planes_.clear();
  // Each plane its own sensor (its own noise stream, snake and image), seeded apart from the probe's own.
  for (const Eigen::Isometry3d& X_SP : config.extra_planes) {
    planes_.emplace_back(X_SP, make_sensor(model_, plane_sensor_seed(seed, static_cast<int>(planes_.size()) + 2)),
                         config.feature_set);
    if (model_free()) planes_.back().model_free_normals.emplace(config);
    if (config.compensation) planes_.back().feedforward.emplace(config);
  }
  if (intensity_law()) {
    // The law reads every plane's image: the probe's own, then the others' (their sensors are
    // B-mode image sensors too, make_sensor).
    std::vector<IntensityView> views{{dynamic_cast<BmodeImageSensor*>(sensor_.get()), Eigen::Isometry3d::Identity()}};
    for (ImagePlane& plane : planes_) views.push_back({dynamic_cast<BmodeImageSensor*>(plane.sensor.get()), plane.X_SP});
    intensity_.emplace(config, std::move(views));
  }
  target_components_ = 0;
  observation_ = {};
  measurement_ = {};
  s_desired_.setZero();
  s_redundant_desired_.setZero();
  observability_ = {};
  servo_images_ = 0;
  s_.setZero(), error_.setZero(), normalized_.setZero();
  initial_error_ = -1, settled_error_ = 0;
  feature_rows_ = servo::kFeatureCount * static_cast<int>(config.extra_planes.size() + 1);
  // stop.settled_step_mm: the law's scaled step rides in the same window, below the features.
  const int rows = feature_rows_ + (watches_step() ? 6 : 0);
  window_.setZero(rows, config.settle_iterations);
  window_sum_.setZero(rows);
  newest_.setZero(rows);
  window_count_ = window_next_ = 0;
  last_pose_errors_.clear();
  tracking_.clear();
  normal_medians_.clear(), normal_p95s_.clear();
  if (!(place_at_target() && capture_target() && leave_target(start_offset))) return false;
  if (config.model_search.active && !approach_model_target()) return false;
  ++servo_images_;
  result_.iterations = servo_images_;
  if (!observe(true, servo_normals())) {
    end(*observation_.failure, observation_.reason);
    return false;
  }
  take_servo_image();  // may end the episode at its first image (its verdict recorded)
  return true;
}

bool Episode::place_at_target() {
  const SceneConfig& config = model_.config;
  arm_->set_joint_positions(model_.arm.home_positions());
  if (config.target_rule) {
    const std::optional<Eigen::Isometry3d> drawn =
        draw_target(model_.slicer, model_.mesh.lower(), model_.mesh.upper(), config.probe, probe_pose(),
                    *config.target_rule, target_seed(result_.seed));
    if (!drawn) {
      end(EpisodeStatus::no_target, "no plane of " + std::to_string(config.target_rule->attempts) +
                                        " drawn by the target rule cuts the mesh in one in-view section of at least " +
                                        std::to_string(config.target_rule->min_area_cm2) + " cm^2");
      return false;
    }
    target_ = *drawn;
    result_.target_drawn = true;
  }
  result_.target = target_;
  return teleport(target_, "target");
}

bool Episode::observe(bool tracked, Normals normals) {
  const SceneConfig& config = model_.config;
  const StageTimer timer(options_.time_stages, result_.time_sensing_s);
  const Eigen::Isometry3d X_OS = probe_pose();
  const sim::PlaneSection& cut = tracker_.cut(model_.slicer, X_OS, config, tracked);
  normal_error_median_deg_ = normal_error_p95_deg_ = 0;
  // The true section's state ends the episode only where no image stands in for it (the exact and
  // sampled cuts of scenarios A-D); a B-mode image decides for itself, as a robot's does, and the
  // intensity-based law reads it whatever the section does (its moments below only score).
  const std::optional<SectionFailure> unusable = unusable_section(cut, config, target_components_);
  if (unusable && !sensor_->decides_from_image()) {
    observation_ = {};
    observation_.failure = unusable->status;
    observation_.reason = unusable->reason;
  } else {
    observation_ = sensor_->sense(X_OS, cut, &truth_);
  }
  if (observation_.usable() && unusable && intensity_law()) {
    measurement_ = {};  // the intensity law's image of a section it has lost: no moment to score
  } else if (observation_.usable()) {
    const bool redundant = config.redundant.any();
    // Model-based: the known model's normals where the rays meet the section.
    if (normals == Normals::estimated) measure_estimated();
    else measurement_ = measure_with_model_normals(*sensor_, observation_, truth_, cut, config, redundant);
    // A registration error: the features from the image, L from the model where it is believed.
    if (model_placement_ && normals == Normals::mesh)
      measurement_ = with_model_interaction(
          measurement_, model_section(model_.slicer, *model_placement_, X_OS, config.probe), cut, config, redundant);
    if (sensor_->polar()) start_next_rays_at_centre(*sensor_, measurement_.features);
    // The intensity-based law reads no moment: an undefined one (a round section's alpha) is not its failure.
    if (!intensity_law() && !measurement_.features.defined(config.law.features)) {
      observation_.failure = EpisodeStatus::undefined_feature;
      observation_.reason = measurement_.features.undefined_explanation(config.law.features, config.feature_set);
    } else if (normals != Normals::none && measurement_.tangent()) {
      observation_.failure = EpisodeStatus::undefined_feature;
      observation_.reason = undefined_interaction_reason(observation_, truth_, normals == Normals::mesh);
    }
  }
  // The probe's other image planes (probe.planes): each its own section and measurement.
  if (observation_.usable())
    for (size_t p = 0; p < planes_.size(); ++p) {
      // Model-free: each plane's estimator at its odometry pose; its target's and move-away's images
      // take no normal (as the probe's own). Model-based: the mesh normals on every image.
      PlaneNormals plane_normals;
      if (normals == Normals::estimated) plane_normals = {PlaneNormals::Source::estimated, odometry() * planes_[p].X_SP};
      else if (normals == Normals::none && model_free()) plane_normals.source = PlaneNormals::Source::none;
      else if (normals == Normals::mesh && model_placement_) plane_normals.model = &*model_placement_;
      if (const auto failure = observe_plane(planes_[p], static_cast<int>(p) + 2, model_.slicer, X_OS, config, tracked, plane_normals)) {
        observation_.failure = failure->status;
        observation_.reason = failure->reason;
        break;
      }
    }
  result_.non_star_frames = sensor_->non_star_frames();
  return observation_.usable();
}

// Model-free: the plane's estimate takes the image at the odometry pose and gives the normals.
void Episode::measure_estimated() {
  const SceneConfig& config = model_.config;
  // Only traced episodes score the estimate: ~360 normals and two selections per image, a few per
  // cent of an untraced batch trial that never writes it. The estimator against the truth (the
  // mesh normals the contour lies on): the angle falls as its cosine rises, so the q-th percentile
  // of the angles is the acos of the q-th percentile of the negated cosines.
  std::vector<double> negated_cosines;
  measurement_ = model_free_normals_->measure(observation_.polar, tracker_.section(), odometry(), config.redundant.any(),
                                              &truth_, options_.record_trace ? &negated_cosines : nullptr);
  if (!negated_cosines.empty()) {
    normal_error_median_deg_ = kDegrees * std::acos(-percentile_in_place(negated_cosines, 0.5));
    normal_error_p95_deg_ = kDegrees * std::acos(-percentile_in_place(negated_cosines, 0.95));
  }
}

bool Episode::capture_target() {
  const SceneConfig& config = model_.config;
  // s*: the mean over `desired_average_frames` images at rest, as a real system learns its
  // target; L(s*) from the mesh normals (used by the desired and mean choices). The probe
  // does not move: one full slice finds every component, the other images track it.
  servo::FeatureMean mean(config.feature_set);
  sim::PlaneSection true_section;  // the first image's cut: the truth at the target
  servo::Matrix6d L_desired = servo::Matrix6d::Zero();
  servo::RedundantInteraction L_redundant_desired = servo::RedundantInteraction::Zero();
  for (int k = 0; k < config.desired_average_frames; ++k) {
    if (!observe(k > 0, servo_normals() == Normals::mesh ? Normals::mesh : Normals::none)) {
      end(*observation_.failure, "at the target pose: " + observation_.reason);
      return false;
    }
    if (k == 0) {
      target_components_ = static_cast<int>(tracker_.section().contours.size());
      L_desired = measurement_.L;
      L_redundant_desired = measurement_.L_redundant;
      true_section = tracker_.section();
      // The model-free servo knows no normal at the target yet: it keeps the target's contour
      // and pose, and evaluates its estimate there whenever it changes
      // (ModelFreeNormals::desired_if_changed). The first image's contour: s* averages
      // desired_average_frames images, L(s*) takes one (under noise, one noisy contour).
      if (model_free_normals_) model_free_normals_->keep_target(observation_.polar, tracker_.section(), odometry());
      for (ImagePlane& plane : planes_) {
        plane.target_components = static_cast<int>(plane.tracker.section().contours.size());
        plane.L_desired = plane.measurement.L;
        if (plane.model_free_normals)
          plane.model_free_normals->keep_target(plane.polar, plane.tracker.section(), odometry() * plane.X_SP);
        const servo::SectionMeasurement plane_truth =
            servo::measure_section(plane.tracker.section().contours, config.feature_set);
        plane.s_true_desired = plane_truth.features.s;
        plane.L_true_desired = plane_truth.L * plane.Ad_PS;
      }
    }
    if (intensity_) intensity_->add_target_image(config.desired_average_frames);
    mean.add(measurement_.features.s);
    for (ImagePlane& plane : planes_) plane.desired_mean.add(plane.measurement.features.s);
    s_redundant_desired_ += measurement_.redundant.s / config.desired_average_frames;
  }
  s_desired_ = mean.mean();
  for (ImagePlane& plane : planes_) plane.s_desired = plane.desired_mean.mean();
  result_.s_desired = s_desired_;
  law_.set_target(s_desired_, s_redundant_desired_, L_desired, L_redundant_desired);
  for (ImagePlane& plane : planes_)
    if (plane.feedforward) plane.feedforward->reset(), plane.feedforward_term.setZero();
  if (intensity_) {
    if (intensity_->features() < 6) {
      end(EpisodeStatus::singular_interaction,
          "at the target pose: " + std::to_string(intensity_->features()) +
              " feature pixels have their smoothing footprint in the field of view (servo.intensity.blur_mm " +
              InputError::number(1e3 * config.intensity.blur) + ", stride " + std::to_string(config.intensity.stride) +
              "): six at least");
      return false;
    }
    intensity_->finish_target(probe_pose());
  }
  X_WS_still_ = arm_->probe_pose_world();
  result_.target_captured = true;
  // The truth for the report only (the servo never sees it): the exact L(s*) of the true
  // section, from which the observable directions of the pose come (servo/observability.h).
  // With exact contours it is the L just measured; polar samples (noisy or not) measure another.
  const servo::SectionMeasurement truth =
      servo::measure_section(true_section.contours, config.feature_set, config.redundant.any());
  s_true_desired_ = truth.features.s;
  L_true_desired_ = truth.L;
  // With a misplaced model (servo.registration) L_desired is the model's, not the truth.
  const servo::Matrix6d L_true = sensor_->polar() || model_placement_ ? truth.L : L_desired;
  observability_ = servo::observability(L_true, config.law.features, config.law.rotation_length);
  if (!planes_.empty()) {
    // A multi-plane probe observes the pose through every plane's rows: the true L of each plane's
    // section at the target, in the probe's twist, stacked under the probe's own.
    const int driving = static_cast<int>(config.law.features.count());
    Eigen::MatrixXd rows(driving * static_cast<int>(planes_.size() + 1), 6);
    int row = 0;
    const auto add = [&](const servo::Matrix6d& L) {
      for (int k = 0; k < servo::kFeatureCount; ++k)
        if (config.law.features[k]) rows.row(row++) = L.row(k);
    };
    add(L_true);
    for (const ImagePlane& plane : planes_)
      add(servo::measure_section(plane.tracker.section().contours, config.feature_set).L * plane.Ad_PS);
    observability_ = servo::observability_of_rows(rows, config.law.rotation_length);
  }
  // The intensity-based law sees the pose through every pixel's row of L(I*).
  if (intensity_) observability_ = servo::observability_of_rows(intensity_->narrow_law().interaction_desired(), config.law.rotation_length);
  result_.interaction_rank_at_target = observability_.rank;
  result_.pose_observable = observability_.pose_observable();
  const Eigen::VectorXd sv = intensity_ ? Eigen::VectorXd(intensity_->narrow_law().desired_singular_values())
                                        : servo::scaled_singular_values(model_free() ? L_true : L_desired,
                                                                        config.law.features, config.law.rotation_length);
  // The law's own rows at its equilibrium: the redundant ones too, with their weights, on the
  // true L (truth is measured with the redundant rows when the law has them). Undefined (NaN)
  // where the driving rows lose rank: a pseudo-inverse there would report round-off.
  const servo::RedundantRows& weights = law_.redundant_weights();
  const servo::ContourErrorEffect contour_error = servo::contour_error_effect(
      true_section.contours, truth, config.law.features, kReferenceContourError, kReferenceContourLength, &weights);
  // The contour error's effect is the moments law's (the intensity-based law has no contour).
  const bool full_rank = !intensity_ && observability_.rank == static_cast<int>(config.law.features.count());
  constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();
  result_.contour_error_position_mm = contour_error.defined && full_rank ? 1e3 * contour_error.spread.position : kUndefined;
  result_.contour_error_rotation_deg =
      contour_error.defined && full_rank ? kDegrees * contour_error.spread.rotation : kUndefined;
  result_.min_singular_value_at_target = sv[sv.size() - 1];
  result_.condition_number_at_target = sv[0] / sv[sv.size() - 1];
  return true;
}

bool Episode::leave_target(const std::optional<servo::Vector6d>& start_offset) {
  const SceneConfig& config = model_.config;
  if (start_offset) return teleport(target_ * servo::pose_from_vector(*start_offset), "start");
  if (config.start_mode == StartMode::offset) return teleport(target_ * config.start_offset, "start");
  // The learning phase: a constant twist away from the target; the estimator stores the polar
  // points of the last `window` images and fits its initial estimate from them.
  for (int k = 0; k < config.start_iterations; ++k) {
    if (!observe(true, Normals::none)) {
      end(*observation_.failure, "while moving away: " + observation_.reason);
      return false;
    }
    if (model_free()) {
      model_free_normals_->learn(observation_.polar, tracker_.section(), odometry());
      for (ImagePlane& plane : planes_)
        plane.model_free_normals->learn(plane.polar, plane.tracker.section(), odometry() * plane.X_SP);
    }
    record("move_away", k, servo::feature_error(measurement_.features.s, s_desired_, config.feature_set), config.start_velocity, nullptr);
    if (!advance_arm(config.start_velocity)) return false;
  }
  if (model_free()) {
    model_free_normals_->finish_learning();
    for (ImagePlane& plane : planes_) plane.model_free_normals->finish_learning();
  }
  return true;
}

// The planned move after a model search ends within these of the pose found (a tenth of the
// success thresholds: the image servo then has only the search's own tolerance to correct) or
// after kApproachTimeConstants of its exponential, v = gain log(X^-1 X_found).
constexpr double kApproachReachedTranslation = 1e-4;           // m
constexpr double kApproachReachedRotation = 0.1 / kDegrees;     // rad
constexpr double kApproachTimeConstants = 20;

bool Episode::approach_model_target() {
  const SceneConfig& config = model_.config;
  // What a model-based robot knows: its forward kinematics (the pose the model-based L is taken
  // at; the odometry bias is the model-free estimator's), the object's registration (X_OW_, with
  // the model's own placement error in model_placement_), the target's features and L.
  std::vector<SearchPlane> planes{{Eigen::Isometry3d::Identity(), s_desired_, law_.L_desired()}};
  for (const ImagePlane& plane : planes_) planes.push_back({plane.X_SP, plane.s_desired, plane.L_desired});
  const ModelSearchResult found = search_model(model_.slicer, model_placement_.value_or(ModelPlacement{}), config, planes,
                                               X_OW_ * arm_->probe_pose_world(), result_.seed);
  result_.model_search_runs = found.runs;
  result_.model_search_converged = found.converged;
  if (!found.pose) return true;  // nothing reached the target's image: the servo starts here
  // The planned move, on the kinematics, within the probe holder's speed limits. No image decides
  // anything on the way; the trace's features and errors are NaN (none measured).
  const Eigen::Isometry3d X_W_goal = X_OW_.inverse() * *found.pose;
  measurement_ = {};
  measurement_.features.s.setConstant(std::numeric_limits<double>::quiet_NaN());
  const int limit = static_cast<int>(
      std::ceil(kApproachTimeConstants * config.servo_rate_hz / config.model_search.approach_gain));
  for (int k = 0; k < limit; ++k) {
    const servo::Vector6d log = servo::twist_log(arm_->probe_pose_world().inverse() * X_W_goal);
    if (log.head<3>().norm() < kApproachReachedTranslation && log.tail<3>().norm() < kApproachReachedRotation) {
      result_.approach_reached = true;
      break;
    }
    const servo::Vector6d v = servo::limit_twist(config.model_search.approach_gain * log,
                                                 config.law.max_translation_speed, config.law.max_rotation_speed);
    record("approach", k, measurement_.features.s, v, nullptr);
    if (!advance_arm(v)) {
      result_.reason = "during the planned move to the model search's pose: " + result_.reason;
      return false;
    }
    result_.approach_images = k + 1;
  }
  // The image servo starts afresh, as after a teleport: its sensing's temporal coherence from a
  // full slice, every sensor restarted.
  tracker_.reset();
  sensor_->restart();
  for (ImagePlane& plane : planes_) plane.tracker.reset(), plane.sensor->restart();
  return true;
}

// The convergence test's measure of a feature difference `ds` on one plane (its true s*).
double Episode::image_difference(const servo::FeatureVector& ds, const servo::FeatureVector& s_true_desired) const {
  return servo::masked(servo::normalized_feature_error(ds, s_true_desired), model_.config.law.features)
      .lpNorm<Eigen::Infinity>();
}

double Episode::true_image_error() const {
  const SceneConfig& config = model_.config;
  const auto plane_error = [&](const sim::PlaneSection& section, const servo::FeatureVector& s_true_desired) {
    // No section (the intensity law runs on without one): nothing like the target's image, which
    // an `ambiguous` verdict would need.
    if (section.empty()) return std::numeric_limits<double>::infinity();
    const servo::Features now = servo::measure_section(section.contours, config.feature_set).features;
    if (!now.defined(config.law.features)) return std::numeric_limits<double>::quiet_NaN();
    return image_difference(servo::feature_error(now.s, s_true_desired, config.feature_set), s_true_desired);
  };
  // The largest over the planes, NaN when any plane's is (std::max would drop a NaN second).
  double error = plane_error(tracker_.section(), s_true_desired_);
  for (const ImagePlane& plane : planes_) {
    const double e = plane_error(plane.tracker.section(), plane.s_true_desired);
    error = std::isnan(e) || e > error ? e : error;
  }
  return error;
}

double Episode::linear_image_error() const {
  // s(X* exp(xi)) = s* + L(s*) xi to first order (eq. 2), xi the body twist from the target.
  const servo::Vector6d xi = servo::twist_log(target_.inverse() * probe_pose());
  double error = image_difference(L_true_desired_ * xi, s_true_desired_);
  for (const ImagePlane& plane : planes_)
    error = std::max(error, image_difference(plane.L_true_desired * xi, plane.s_true_desired));
  return error;
}

void Episode::take_servo_image() {
  const SceneConfig& config = model_.config;
  const int k = servo_images_ - 1;
  if (model_free()) {
    normal_medians_.push_back(normal_error_median_deg_);
    normal_p95s_.push_back(normal_error_p95_deg_);
  }
  if (intensity_ && intensity_->law().needs_current_interaction()) {
    const StageTimer sensing(options_.time_stages, result_.time_sensing_s);
    intensity_->render_parallel_frames(probe_pose());
  }
  std::optional<StageTimer> timer(std::in_place, options_.time_stages, result_.time_servo_s);
  s_ = measurement_.features.s;
  error_ = servo::masked(servo::feature_error(s_, s_desired_, config.feature_set), config.law.features);
  // |e| over every plane (Eigen's norm() is the root of squaredNorm(): one plane gives its norm);
  // the intensity-based law's: the root mean square of I - I* [grey levels].
  double error_squared = error_.squaredNorm();
  for (ImagePlane& plane : planes_) {
    plane.error = servo::masked(servo::feature_error(plane.measurement.features.s, plane.s_desired, config.feature_set),
                                config.law.features);
    error_squared += plane.error.squaredNorm();
  }
  if (intensity_) intensity_->observe();
  const double error_norm = intensity_ ? intensity_->law().error_rms() : std::sqrt(error_squared);
  if (initial_error_ < 0) initial_error_ = error_norm;
  result_.final_feature_error = error_norm;
  // The model-free L(s*): the move-away's first images are near the target, so the estimate is best
  // there; L(s*) is evaluated again whenever the estimate changed, following it as it refines.
  if (model_free() && config.interaction != servo::InteractionChoice::current) {
    if (const auto at_target = model_free_normals_->desired_if_changed(config.redundant.any()))
      law_.set_desired_interaction(at_target->L, at_target->L_redundant);
    for (ImagePlane& plane : planes_)
      if (const auto at_target = plane.model_free_normals->desired_if_changed(false)) plane.L_desired = at_target->L;
  }
  if (!intensity_)
    law_.observe(measurement_, error_, arm_->time(), config.compensation ? odometry() : Eigen::Isometry3d::Identity());
  if (config.compensation)
    for (ImagePlane& plane : planes_) compensate_plane(plane);
  const bool moving = motion_.moving();
  if (moving && k >= config.tracking_after_s * config.servo_rate_hz - 1e-9) track(error_norm);

  // Converged when the normalized error, averaged over the last settle_iterations images, is
  // within the tolerance: the average lets a noisy error settle inside its noise band.
  normalized_ = servo::normalized_feature_error(error_, s_desired_);
  // Every plane's features, normalized by its own s*, are held to the tolerance. The window is a
  // ring of columns allocated at reset: no allocation per image.
  // The intensity-based law's window holds its Gauss-Newton steps instead (intensity_law.h).
  newest_.head<servo::kFeatureCount>() = intensity_ ? intensity_->settling_step() : normalized_;
  // (The other planes' moments then only score: their window segments stay zero.)
  if (!intensity_)
    for (size_t p = 0; p < planes_.size(); ++p)
      newest_.segment<servo::kFeatureCount>(servo::kFeatureCount * (p + 1)) =
          servo::normalized_feature_error(planes_[p].error, planes_[p].s_desired);
  if (watches_step()) {
    // The step v / lambda of the command this image gets (a singular L_hat: no step, never settled).
    const servo::ControlCommand command = law_command();
    servo::Vector6d step = command.singular ? servo::Vector6d::Constant(1.0) : servo::Vector6d(command.velocity / config.law.gain);
    step.tail<3>() *= config.law.rotation_length;
    newest_.tail<6>() = step;
  }
  window_sum_ += newest_;
  if (window_count_ == config.settle_iterations) window_sum_ -= window_.col(window_next_);  // the oldest image
  window_.col(window_next_) = newest_;
  window_next_ = (window_next_ + 1) % config.settle_iterations;
  window_count_ = std::min(window_count_ + 1, config.settle_iterations);
  settled_error_ = (window_sum_.head(feature_rows_) / window_count_).lpNorm<Eigen::Infinity>();
  const double settled_step = watches_step() ? (window_sum_.tail<6>() / window_count_).lpNorm<Eigen::Infinity>() : 0;
  result_.final_normalized_error = settled_error_;
  // Wide to narrow: the wide L settled, the narrow one starts afresh with its own window. I - I*,
  // and so the divergence test, are the same under both.
  if (intensity_ && intensity_->wide() && window_count_ == config.settle_iterations &&
      settled_error_ < config.intensity.wide_settled_step) {
    intensity_->refine(probe_pose());
    result_.intensity_refined_iteration = k + 1;
    window_sum_.setZero();
    window_count_ = window_next_ = 0;
    settled_error_ = intensity_->settling_step().lpNorm<Eigen::Infinity>();  // the narrow law's, unaveraged
    result_.final_normalized_error = settled_error_;
    return;
  }
  timer.reset();
  // A moving target's error is the motion's size, neither convergence nor divergence (it fails
  // by losing the section).
  std::optional<EpisodeStatus> verdict;
  std::string why;
  const double tolerance = intensity_ ? config.intensity.settled_step : config.feature_tolerance;
  // The wide L(I*) never ends an episode: it hands over (above) or goes on.
  const bool may_converge = !intensity_ || !intensity_->wide();
  const bool settled = !moving && may_converge && window_count_ == config.settle_iterations;
  if (settled && settled_error_ < tolerance) {
    verdict = EpisodeStatus::converged, why = intensity_ ? "the intensity law's step settled" : "features converged";
  } else if (settled && watches_step() && settled_step < config.settled_step) {
    verdict = EpisodeStatus::converged, why = "the law's step settled, features not within the tolerance";
    result_.step_settled = true;
  } else if (!moving && error_norm > config.divergence_factor * std::max(initial_error_, 1e-3)) {
    verdict = EpisodeStatus::diverged, why = "feature error " + std::to_string(error_norm) + " grew past " +
                                             std::to_string(config.divergence_factor) + " x its start";
  }
  if (!verdict) return;
  // The image that ends the episode is recorded with the command the law would have sent.
  const servo::ControlCommand command = law_command();
  result_.condition_number_final = command.condition_number;
  record("servo", k, error_, command.velocity, &command);
  remember_pose_error();
  result_.speed_limited_iterations += command.limited;
  end(*verdict, why);
}

// The pose error at this servo image (as its trace row has it), kept for the last-images mean
// whether or not the episode is traced: results.csv reports it.
void Episode::remember_pose_error() {
  const servo::PoseError pe = servo::pose_error(probe_pose(), target_);
  last_pose_errors_.add(1e3 * pe.position_norm(), kDegrees * pe.rotation_norm());
}

// servo.compensation on a further plane: its own disturbance fit, on the period the probe's own
// plane's feed-forward uses (restarted with it), its rows of L in the probe's twist.
void Episode::compensate_plane(ImagePlane& plane) {
  const SceneConfig& config = model_.config;
  FeatureFeedforward& feedforward = *plane.feedforward;
  const double period = law_.compensation_period();
  if (period > 0 && period != feedforward.period()) feedforward.start(period);
  const servo::Matrix6d L = servo::choose_interaction(config.interaction, plane.measurement.L, plane.L_desired) * plane.Ad_PS;
  const Eigen::Isometry3d X = odometry();
  const std::optional<servo::FeatureVector> d = feedforward.disturbance(plane.measurement.features.s, L, X);
  feedforward.take(arm_->time(), d, plane.measurement.features.s, L, X);
  plane.feedforward_term = feedforward.error_term(arm_->time());
}

servo::ControlCommand Episode::law_command() const {
  if (intensity_) return intensity_->law().command();
  if (planes_.empty()) return law_.command();
  // The probe's own plane's error with its feed-forward (the error itself without compensation).
  return multi_plane_command(model_.config, measurement_.L, law_.L_desired(),
                             model_.config.compensation ? law_.driven_error() : error_, s_desired_, planes_);
}

void Episode::step_law() {
  if (done()) throw std::logic_error("Episode::step_law: the episode is over (" + result_.reason + "): call reset()");
  servo::ControlCommand command;
  {
    const StageTimer timer(options_.time_stages, result_.time_servo_s);
    command = law_command();
  }
  result_.condition_number_final = command.condition_number;
  record("servo", servo_images_ - 1, error_, command.velocity, &command);
  remember_pose_error();
  result_.speed_limited_iterations += command.limited;
  if (command.singular) {
    end(EpisodeStatus::singular_interaction,
        "L_hat is singular (smallest scaled singular value " + std::to_string(command.min_singular_value) + ")");
    return;
  }
  apply(command.velocity);
}

void Episode::step(const servo::Vector6d& v_S) {
  if (done()) throw std::logic_error("Episode::step: the episode is over (" + result_.reason + "): call reset()");
  if (!v_S.allFinite()) throw std::invalid_argument("Episode::step: the twist is not finite");
  record("servo", servo_images_ - 1, error_, v_S, nullptr);
  remember_pose_error();
  apply(v_S);
}

void Episode::apply(const servo::Vector6d& v) {
  // Latency: the command reaches the arm `latency_frames` images later.
  if (!advance_arm(delay_.push(v))) return;
  if (servo_images_ >= image_limit_) {
    truncate();
    return;
  }
  ++servo_images_;
  result_.iterations = servo_images_;
  if (!observe(true, servo_normals())) {
    end(*observation_.failure, observation_.reason);
    return;
  }
  take_servo_image();
}

void Episode::truncate() {
  if (done()) return;
  if (motion_.moving()) {
    status_ = result_.status = EpisodeStatus::tracked;
    result_.reason = "moving target followed for " + std::to_string(servo_images_) + " images";
  } else {
    status_ = result_.status = EpisodeStatus::max_iterations;
    result_.reason = "iteration limit reached before convergence";
  }
}

// One image of the tracking window: the probe against the moving target, and the probe that
// does nothing (held where the target was at capture) against it.
void Episode::track(double feature_error_norm) {
  const SceneConfig& config = model_.config;
  const servo::PoseError pe = servo::pose_error(probe_pose(), target_);
  const Eigen::Isometry3d X_still = object_pose_world().inverse() * X_WS_still_;
  const servo::PoseError ps = servo::pose_error(X_still, target_);
  const sim::PlaneSection cut = model_.slicer.slice(X_still);
  const servo::SectionMeasurement m =
      cut.empty() ? servo::SectionMeasurement{} : servo::measure_section(cut.contours, config.feature_set);
  std::optional<double> still_feature_error_squared;
  if (!cut.empty() && m.features.defined(config.law.features))
    still_feature_error_squared =
        servo::masked(servo::feature_error(m.features.s, s_desired_, config.feature_set), config.law.features)
            .squaredNorm();
  tracking_.add(1e3 * pe.position_norm(), kDegrees * pe.rotation_norm(), feature_error_norm, 1e3 * ps.position_norm(),
                kDegrees * ps.rotation_norm(), still_feature_error_squared);
}

void Episode::record(const char* phase, int iteration, const servo::FeatureVector& error, const servo::Vector6d& v,
                     const servo::ControlCommand* command) {
  if (!options_.record_trace) return;
  TraceRow row;
  row.iteration = iteration;
  row.phase = phase;
  row.time = arm_->time();
  row.s = measurement_.features.s;
  row.s_desired = s_desired_;
  row.error = error;
  for (const ImagePlane& plane : planes_) row.plane_errors.push_back(plane.error);
  row.v_command = v;
  row.v_achieved = arm_->achieved_twist();
  const Eigen::Isometry3d X = probe_pose();
  row.pose = servo::pose_to_vector(X);
  row.joints = arm_->joint_positions();
  const servo::PoseError pe = servo::pose_error(X, target_);
  row.position_error_mm = 1e3 * pe.position_norm();
  row.rotation_error_deg = kDegrees * pe.rotation_norm();
  if (command) {
    row.min_singular_value = command->min_singular_value;
    row.condition_number = command->condition_number;
  }
  row.normal_error_median_deg = normal_error_median_deg_;
  row.normal_error_p95_deg = normal_error_p95_deg_;
  if (intensity_) {
    row.snake_frame = sensor_->frame();  // the image the law read (a video shows it); no snake ran
  } else if (model_.config.sensing_source == SensingSource::bmode) {
    const SnakeReport& snake = observation_.snake;
    const servo::PolarContour& polar = observation_.polar;
    row.snake_status = servo::snake_status_name(snake.status);
    row.snake_energy = snake.energy;
    row.snake_iterations = snake.iterations;
    row.snake_lost_rays = snake.lost_rays;
    row.snake_frame = sensor_->frame();
    row.snake_centre = polar.centre;
    for (const servo::PolarSample& sample : polar.samples)
      row.snake_radii.push_back(sample.valid ? (sample.point - polar.centre).norm()
                                             : std::numeric_limits<double>::quiet_NaN());
  }
  if (motion_.moving()) row.object_pose = servo::pose_to_vector(object_pose_world());
  result_.trace.push_back(std::move(row));
}

EpisodeResult Episode::finish() {
  const SceneConfig& config = model_.config;
  if (!arm_) return std::move(result_);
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
  result_.pose_recovered = result_.converged && result_.position_error_mm <= config.success_position_mm &&
                           result_.rotation_error_deg <= config.success_rotation_deg;
  if (result_.converged) {
    result_.true_image_error = true_image_error();
    result_.linear_image_error = linear_image_error();
  }
  result_.outcome = classify_outcome(result_, {.position_mm = config.success_position_mm,
                                               .rotation_deg = config.success_rotation_deg,
                                               .feature_tolerance = config.feature_tolerance,
                                               .same_image_within = config.success_same_image_within});
  // The pose error averaged over the last servo iterations: what a noisy steady state ends at.
  std::tie(result_.position_error_mm_last25, result_.rotation_error_deg_last25) =
      last_pose_errors_.mean_or({result_.position_error_mm, result_.rotation_error_deg});
  if (motion_.moving()) result_.tracking = tracking_.metrics();
  result_.compensation_period_s = law_.compensation_period();
  result_.compensation_period_source = law_.compensation_period_source();
  result_.normal_error_median_deg = percentile_in_place(normal_medians_, 0.5);
  result_.normal_error_p95_deg = percentile_in_place(normal_p95s_, 0.5);
  result_.sim_time_s = arm_->time();
  result_.wall_time_s = seconds_since(started_);
  result_.realtime_factor = result_.wall_time_s > 0 ? result_.sim_time_s / result_.wall_time_s : 0;
  return std::move(result_);
}

EpisodeResult run_episode(const SceneModel& model, const EpisodeOptions& options) {
  Episode episode(model, {.record_trace = options.record_trace});
  if (episode.reset(options.seed))
    while (!episode.done()) episode.step_law();
  return episode.finish();
}

}  // namespace usvs::bench
