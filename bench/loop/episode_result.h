// What an episode records: how it ended (status, outcome), one trace row per image, and the
// result summary.json and results.csv report. Data only; bench/loop/episode.h produces it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "servo/features.h"
#include "servo/se3.h"

namespace usvs::bench {

// How an episode ended. Everything but `converged` and `max_iterations` is a failure, after
// which the probe was commanded to rest.
enum class EpisodeStatus {
  converged,        // the normalized error, averaged over settle_iterations images, within tolerance
  max_iterations,   // still servoing at the iteration limit
  target_lost,      // the image plane no longer cuts the object
  out_of_view,      // the section left the probe's field of view
  section_split,    // the section has more components than at the target
  undefined_feature,// a driving feature is undefined (circle: phi1; symmetric: phi2) or tangency
  singular_interaction,  // L_hat (nearly) singular
  diverged,         // the feature error grew past divergence_factor times its start
  joint_limit,      // the arm reached a joint limit
  unstable,         // the physics warned (instability, non-finite state)
  unreachable,      // inverse kinematics could not place the probe at the target or start
  no_target,        // "target_pose": "auto" and no draw of the rule gave a usable section
  contour_lost,     // sensing.source bmode: the snake lost the contour, leaked or collapsed
  tracked,          // a moving object (object.motion) followed for the whole tracking time, no failure
};
const char* status_name(EpisodeStatus status);

// What an episode achieved, one class per episode (summary.json "outcome", results.csv "outcome"):
//   recovered     converged in the image, the pose observable (L(s*) of rank 6) and within the
//                 scene's success thresholds;
//   unobservable  converged in the image, but L(s*) has rank < 6 (fewer features than degrees of
//                 freedom, or a symmetric object): the features cannot fix the pose, by design
//                 (scenarios A, B, D), whatever the final pose error;
//   imprecise     converged in the image with a full-rank L(s*), the pose outside the
//                 thresholds, and either the true image at the final pose differs from the
//                 target's (true_image_error above success.same_image_within times
//                 stop.feature_tolerance: the sensed contour's error held the probe off), or to
//                 first order it should not differ (linear_image_error within that: the pose is
//                 off along motions the image barely sees, as far as the tolerance and the
//                 contour's noise allow through L^-1);
//   ambiguous     converged in the image with a full-rank L(s*), the pose outside the
//                 thresholds, the true images at both poses the same although L(s*) says they
//                 should differ: another pose, beyond the target's linear range, gives the same
//                 image;
//   tracked       a moving object followed to the end without a failure (status tracked): how
//                 well is in the tracking metrics, not in the outcome;
//   failed        did not converge (the status says how).
enum class Outcome { recovered, unobservable, ambiguous, failed, tracked, imprecise };
const char* outcome_name(Outcome outcome);

// One row of the trace: one servo iteration (or move-away iteration).
struct TraceRow {
  int iteration = 0;
  std::string phase;               // "move_away", "approach" (the planned move after a model search) or "servo"
  double time = 0;                 // s, simulated
  servo::FeatureVector s, s_desired, error;
  std::vector<servo::FeatureVector> plane_errors;  // probe.planes: s - s* of planes 2, 3, ...
  servo::Vector6d v_command = servo::Vector6d::Zero();   // probe frame
  servo::Vector6d v_achieved = servo::Vector6d::Zero();  // probe frame, at the image
  servo::Vector6d pose = servo::Vector6d::Zero();        // true probe pose X_OS (t, theta u)
  Eigen::VectorXd joints;
  double position_error_mm = 0, rotation_error_deg = 0;   // true pose against the target
  double min_singular_value = 0, condition_number = 0;    // of L_hat (scaled)
  // Model-free only: angle between the estimated and the true surface normals over the contour.
  double normal_error_median_deg = 0, normal_error_p95_deg = 0;
  // A moving object only: its pose in the world X_WO(t) (t, theta u) at the image.
  servo::Vector6d object_pose = servo::Vector6d::Zero();
  // sensing.source bmode only (snake_iterations 0 otherwise): the polar snake's state.
  std::string snake_status;
  double snake_energy = 0;
  int snake_iterations = 0, snake_lost_rays = 0;
  // The B-mode image's frame number (the electronic noise's draw; -1: none) and the snake's
  // polar contour after the sensing's smoothing (what the servo measured), its centre (probe frame, m) and one radius per ray k (gamma_k = 2 pi k / N; NaN:
  // no edge on that ray): DIR/contour.csv, so a video can show the image the snake saw and what it
  // found (bench/video/episode_video.h).
  long snake_frame = -1;
  Eigen::Vector2d snake_centre = Eigen::Vector2d::Zero();
  std::vector<double> snake_radii;
};

// How well a moving target was followed, over the servo iterations after stop.tracking_after_s:
// the true probe pose relative to the moving target, log-free (pose_error of X_OS(t) against the
// target), root mean square and 95th percentile (nearest rank); the driving feature error |s - s*|
// RMS; and the same for a probe that does nothing (held at the world pose where the target was at
// capture): the motion's own size.
struct TrackingMetrics {
  int samples = 0;
  double rms_mm = 0, rms_deg = 0, p95_mm = 0, p95_deg = 0, feature_rms = 0;
  double still_rms_mm = 0, still_rms_deg = 0, still_p95_mm = 0, still_p95_deg = 0, still_feature_rms = 0;
  int still_lost_frames = 0;  // images where the still probe's plane missed the object (no features)
};

// The reference contour error of EpisodeResult::contour_error_*: 0.1 mm RMS, independent over
// 1 mm of contour. A round unit: the polar snake's on the default phantom is 3.5 times it (RMS
// 0.28 mm over an integral scale of 1.6 mm, Bmode.SnakeErrorPropagatesToTheFeatures...).
inline constexpr double kReferenceContourError = 1e-4;   // m
inline constexpr double kReferenceContourLength = 1e-3;  // m

// The scalar scores of an episode. Each one declared in score_fields() is a key of summary.json
// (a moving object's only when the object moves), and those marked `in_results` are columns of
// results.csv and of Python's bench rows (bench/batch/batch_results.h). EpisodeResult and a
// results.csv row (TrialRow) both are EpisodeScores, so a row takes an episode's scores in one
// assignment; a new member reaches the files once it has its line in score_fields().
struct EpisodeScores {
  bool converged = false;
  bool pose_recovered = false;        // converged, and the pose within the success thresholds
  bool pose_observable = false;
  bool target_drawn = false;          // the target was drawn by the scene's target rule
  // Of the driving rows of the true L(s*) (rotations scaled): 6 = the pose is observable.
  int interaction_rank_at_target = 0;
  int iterations = 0;                 // servo iterations run
  // |s - s*| (2-norm over the driving features) at the end; servo.law intensity: the root mean
  // square of I - I* [grey levels].
  double final_feature_error = 0;
  // The convergence test's measure at the end (scene.h); servo.law intensity: the settled
  // Gauss-Newton step [m] (bench/loop/intensity_servo.h).
  double final_normalized_error = 0;
  double position_error_mm = 0;       // |t - t*| at the end
  double rotation_error_deg = 0;      // theta of R*^T R at the end
  // The final pose error log(X*^-1 X) projected onto the row space of L(s*) (servo/observability.h):
  // the part of the error the features can see. Equal to the full error (to first order in the
  // twist) when the pose is observable.
  double observable_position_error_mm = 0, observable_rotation_error_deg = 0;
  // Averaged over the last 25 servo iterations (traced or not; the final values when the episode
  // ended before its first servo iteration).
  double position_error_mm_last25 = 0, rotation_error_deg_last25 = 0;
  // The pose error at the servo's equilibrium (RMS, first order) that a contour error of
  // kReferenceContourError RMS, independent between pieces of kReferenceContourLength of the
  // contour, causes at this target: servo::contour_error_effect on the true section, the true
  // L(s*) and the scene's law (its redundant rows and weights too). It scales with
  // sigma * sqrt(length). Large where the features barely see some motion: a B-mode contour's
  // error, fixed by the speckle, then leaves the probe far off. NaN when the target's features
  // are undefined or the driving rows of L(s*) lose rank, 0 when the target was not captured.
  double contour_error_position_mm = 0, contour_error_rotation_deg = 0;
  // The convergence test's measure (normalized_feature_error, infinity norm over the driving
  // features of every plane) between the true sections' features at the final pose and at the
  // target: what the image would show with perfect sensing. Below the tolerance when the servo
  // stopped at another pose with the same image; above it when the sensed contour's error made
  // the image look converged. Scoring only: the servo never sees it. 0 until the episode ends
  // converged; NaN when a feature is undefined at either pose.
  double true_image_error = 0;
  // The same measure of L(s*) xi, the first-order change of the true image from the target to
  // the final pose (xi = log(X*^-1 X)): what the target's image sees of the pose error. 0 until
  // the episode ends converged.
  double linear_image_error = 0;
  double min_singular_value_at_target = 0;   // of L_s(s*), rotations scaled by 0.02 m
  double condition_number_at_target = 0;
  double condition_number_final = 0;         // of L_hat at the last servo iteration (scaled)
  // Model-free, traced episodes only (else 0): the estimator against the truth, medians over
  // the servo iterations of the per-iteration median and 95th percentile of the normal angle
  // error (degrees).
  double normal_error_median_deg = 0, normal_error_p95_deg = 0;
  int non_star_frames = 0;            // polar sensing: images where some ray crossed twice
  int speed_limited_iterations = 0;   // commands scaled down by servo.max_*_s
  double wall_time_s = 0, sim_time_s = 0, realtime_factor = 0;
  TrackingMetrics tracking;           // a moving object (object.motion) only
};

// One scalar of EpisodeScores: its name (the summary.json key and results.csv column), what its
// value is, its meaning, whether results.csv has it, and whether it exists only for a moving
// object (a tracking suite's columns). The value passes through a double, exactly (the integers
// are counts far below 2^53).
enum class ScoreKind { number, integer, boolean };
struct ScoreField {
  const char* name;
  ScoreKind kind;
  bool in_results;  // a column of results.csv (every field is a key of summary.json)
  bool tracking;    // a moving object's only
  const char* doc;
  double (*get)(const EpisodeScores&);
  void (*set)(EpisodeScores&, double);
};
// The fields in results.csv's order: the booleans first, then the counts and measures.
const std::vector<ScoreField>& score_fields();

struct EpisodeResult : EpisodeScores {
  EpisodeStatus status = EpisodeStatus::max_iterations;
  std::string reason;
  // Converged by stop.settled_step_mm (the law's step), its features not within the tolerance:
  // judged by its pose only, never unobservable (its image did not converge).
  bool step_settled = false;
  Outcome outcome = Outcome::failed;
  bool target_captured = false;       // s* was learnt (false: the episode failed at the target)
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();  // the target pose used (drawn or the scene's)
  // servo.registration: the model's placement this episode drew, x -> model_scale R x + offset,
  // as (offset, theta u) of R and offset, and the scale (identity and 1 without an error).
  servo::Vector6d model_placement = servo::Vector6d::Zero();
  double model_scale = 1;
  // servo.intensity.wide_parallel_offset_mm: the number of servo images the wide L(I*) read before
  // it handed over to the narrow one (the trace's iteration k of the hand-over is one less); -1
  // when it never did (or there is one L).
  int intensity_refined_iteration = -1;
  // servo.model_search: the virtual runs made on the model, how many reached the target's image,
  // and the servo periods the planned move to the chosen one took before the first servo image
  // (0 when none reached it: the servo started where the probe was).
  int model_search_runs = 0, model_search_converged = 0, approach_images = 0;
  bool approach_reached = false;  // the planned move ended at the pose found (not at its image limit)
  // Where the wall time went, seconds.
  double time_physics_s = 0, time_sensing_s = 0, time_servo_s = 0;
  std::uint64_t seed = 0;
  servo::FeatureVector s_desired = servo::FeatureVector::Zero();
  bool object_moving = false;         // the scene has object.motion: TraceRow::object_pose and tracking are set
  // servo.compensation: the period its feed-forward used at the end (0: none found) and where it
  // came from ("given", "sensor" or "estimated"; "" without compensation).
  double compensation_period_s = 0;
  std::string compensation_period_source;
  std::vector<TraceRow> trace;
};

struct EpisodeOptions {
  std::uint64_t seed = 0;
  bool record_trace = true;
};

// What the rules for `recovered`, `imprecise` and `ambiguous` above compare.
struct OutcomeThresholds {
  double position_mm = 1, rotation_deg = 1;  // success.position_mm, success.rotation_deg
  double feature_tolerance = 1e-3;           // stop.feature_tolerance
  double same_image_within = 3;              // success.same_image_within
};

// The outcome of a finished episode from its status, convergence, observability, final pose error,
// true_image_error and linear_image_error (a NaN true_image_error, a feature undefined at the
// final pose, does not make a miss imprecise).
Outcome classify_outcome(const EpisodeResult& result, const OutcomeThresholds& thresholds);

// The outcome as one word for tables: recovered, unobservable, imprecise, ambiguous, tracked, or the
// failure's status.
std::string outcome_label(const EpisodeResult& r);

}  // namespace usvs::bench
