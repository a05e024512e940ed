#include "bench/loop/episode_result.h"

#include "bench/scene/config_schema.h"

namespace usvs::bench {

namespace {

std::vector<ScoreField> make_score_fields() {
  using K = ScoreKind;
  constexpr bool csv = true, summary_only = false, moving = true, any = false;
  return {
      {.name = "converged", .kind = K::boolean, .in_results = csv, .tracking = any, .doc = "the episode converged: its features in the image, or its law's step (stop.settled_step_mm)",
       USVS_FIELD_MEMBER(EpisodeScores, converged)},
      {.name = "pose_recovered", .kind = K::boolean, .in_results = csv, .tracking = any, .doc = "converged with the pose within the scene's success thresholds",
       USVS_FIELD_MEMBER(EpisodeScores, pose_recovered)},
      {.name = "pose_observable", .kind = K::boolean, .in_results = csv, .tracking = any, .doc = "L(s*) has rank 6 over the driving features",
       USVS_FIELD_MEMBER(EpisodeScores, pose_observable)},
      {.name = "target_drawn", .kind = K::boolean, .in_results = summary_only, .tracking = any, .doc = "the target was drawn by the scene's target rule",
       USVS_FIELD_MEMBER(EpisodeScores, target_drawn)},
      {.name = "interaction_rank_at_target", .kind = K::integer, .in_results = summary_only, .tracking = any, .doc = "the rank of the driving rows of the true L(s*)",
       USVS_FIELD_MEMBER(EpisodeScores, interaction_rank_at_target)},
      {.name = "iterations", .kind = K::integer, .in_results = csv, .tracking = any, .doc = "servo images", USVS_FIELD_MEMBER(EpisodeScores, iterations)},
      {.name = "final_feature_error", .kind = K::number, .in_results = csv, .tracking = any, .doc = "|s - s*| over the driving features at the end",
       USVS_FIELD_MEMBER(EpisodeScores, final_feature_error)},
      {.name = "final_normalized_error", .kind = K::number, .in_results = summary_only, .tracking = any, .doc = "the convergence test's measure at the end",
       USVS_FIELD_MEMBER(EpisodeScores, final_normalized_error)},
      {.name = "position_error_mm", .kind = K::number, .in_results = csv, .tracking = any, .doc = "|t - t*| at the end", USVS_FIELD_MEMBER(EpisodeScores, position_error_mm)},
      {.name = "rotation_error_deg", .kind = K::number, .in_results = csv, .tracking = any, .doc = "theta of R*^T R at the end", USVS_FIELD_MEMBER(EpisodeScores, rotation_error_deg)},
      {.name = "observable_position_error_mm", .kind = K::number, .in_results = csv, .tracking = any, .doc = "the part of the pose error the features see",
       USVS_FIELD_MEMBER(EpisodeScores, observable_position_error_mm)},
      {.name = "observable_rotation_error_deg", .kind = K::number, .in_results = csv, .tracking = any, .doc = "... its rotation",
       USVS_FIELD_MEMBER(EpisodeScores, observable_rotation_error_deg)},
      {.name = "position_error_mm_last25", .kind = K::number, .in_results = csv, .tracking = any, .doc = "the pose error averaged over the last 25 servo images",
       USVS_FIELD_MEMBER(EpisodeScores, position_error_mm_last25)},
      {.name = "rotation_error_deg_last25", .kind = K::number, .in_results = csv, .tracking = any, .doc = "... its rotation", USVS_FIELD_MEMBER(EpisodeScores, rotation_error_deg_last25)},
      {.name = "contour_error_position_mm", .kind = K::number, .in_results = csv, .tracking = any, .doc = "RMS pose error a 0.1 mm contour error causes at the target (nan: undefined)",
       USVS_FIELD_MEMBER(EpisodeScores, contour_error_position_mm)},
      {.name = "contour_error_rotation_deg", .kind = K::number, .in_results = csv, .tracking = any, .doc = "... its rotation", USVS_FIELD_MEMBER(EpisodeScores, contour_error_rotation_deg)},
      {.name = "true_image_error", .kind = K::number, .in_results = csv, .tracking = any, .doc =
       "a converged trial: the convergence measure between the true images at the final and target poses "
       "(small: another pose, same image; large: the sensing held it off)",
       USVS_FIELD_MEMBER(EpisodeScores, true_image_error)},
      {.name = "linear_image_error", .kind = K::number, .in_results = csv, .tracking = any, .doc =
       "a converged trial: the same measure of L(s*) times the final pose error (what the target's image "
       "sees of it, to first order)",
       USVS_FIELD_MEMBER(EpisodeScores, linear_image_error)},
      {.name = "min_singular_value_at_target", .kind = K::number, .in_results = summary_only, .tracking = any, .doc = "of the true L(s*), rotations scaled by 0.02 m",
       USVS_FIELD_MEMBER(EpisodeScores, min_singular_value_at_target)},
      {.name = "condition_number_at_target", .kind = K::number, .in_results = summary_only, .tracking = any, .doc = "of the true L(s*), rotations scaled",
       USVS_FIELD_MEMBER(EpisodeScores, condition_number_at_target)},
      {.name = "condition_number_final", .kind = K::number, .in_results = summary_only, .tracking = any, .doc = "of L_hat at the last servo image, rotations scaled",
       USVS_FIELD_MEMBER(EpisodeScores, condition_number_final)},
      {.name = "normal_error_median_deg", .kind = K::number, .in_results = summary_only, .tracking = any, .doc =
       "model-free, traced: the median over the servo images of the normals' median angle error",
       USVS_FIELD_MEMBER(EpisodeScores, normal_error_median_deg)},
      {.name = "normal_error_p95_deg", .kind = K::number, .in_results = summary_only, .tracking = any, .doc = "... of their 95th percentile",
       USVS_FIELD_MEMBER(EpisodeScores, normal_error_p95_deg)},
      {.name = "non_star_frames", .kind = K::integer, .in_results = summary_only, .tracking = any, .doc = "polar sensing: images where some ray crossed the contour twice",
       USVS_FIELD_MEMBER(EpisodeScores, non_star_frames)},
      {.name = "speed_limited_iterations", .kind = K::integer, .in_results = summary_only, .tracking = any, .doc = "commands scaled down by the speed limits",
       USVS_FIELD_MEMBER(EpisodeScores, speed_limited_iterations)},
      {.name = "sim_time_s", .kind = K::number, .in_results = csv, .tracking = any, .doc = "simulated time", USVS_FIELD_MEMBER(EpisodeScores, sim_time_s)},
      {.name = "wall_time_s", .kind = K::number, .in_results = csv, .tracking = any, .doc = "wall time of the trial", USVS_FIELD_MEMBER(EpisodeScores, wall_time_s)},
      {.name = "realtime_factor", .kind = K::number, .in_results = summary_only, .tracking = any, .doc = "simulated time over wall time", USVS_FIELD_MEMBER(EpisodeScores, realtime_factor)},
      {.name = "tracking_samples", .kind = K::integer, .in_results = csv, .tracking = moving, .doc = "images in the tracking window", USVS_FIELD_MEMBER(EpisodeScores, tracking.samples)},
      {.name = "tracking_rms_mm", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "the probe against the moving target, RMS", USVS_FIELD_MEMBER(EpisodeScores, tracking.rms_mm)},
      {.name = "tracking_rms_deg", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "... rotation", USVS_FIELD_MEMBER(EpisodeScores, tracking.rms_deg)},
      {.name = "tracking_p95_mm", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "... 95th percentile", USVS_FIELD_MEMBER(EpisodeScores, tracking.p95_mm)},
      {.name = "tracking_p95_deg", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "... rotation", USVS_FIELD_MEMBER(EpisodeScores, tracking.p95_deg)},
      {.name = "tracking_feature_rms", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "|s - s*| RMS over the window", USVS_FIELD_MEMBER(EpisodeScores, tracking.feature_rms)},
      {.name = "still_probe_rms_mm", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "a probe held still: the motion's own size, RMS",
       USVS_FIELD_MEMBER(EpisodeScores, tracking.still_rms_mm)},
      {.name = "still_probe_rms_deg", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "... rotation", USVS_FIELD_MEMBER(EpisodeScores, tracking.still_rms_deg)},
      {.name = "still_probe_p95_mm", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "... 95th percentile", USVS_FIELD_MEMBER(EpisodeScores, tracking.still_p95_mm)},
      {.name = "still_probe_p95_deg", .kind = K::number, .in_results = csv, .tracking = moving, .doc = "... rotation", USVS_FIELD_MEMBER(EpisodeScores, tracking.still_p95_deg)},
      {.name = "still_probe_feature_rms", .kind = K::number, .in_results = summary_only, .tracking = moving, .doc = "a probe held still: |s - s*| RMS",
       USVS_FIELD_MEMBER(EpisodeScores, tracking.still_feature_rms)},
      {.name = "still_probe_lost_frames", .kind = K::integer, .in_results = summary_only, .tracking = moving, .doc = "a probe held still: images where its plane missed the object",
       USVS_FIELD_MEMBER(EpisodeScores, tracking.still_lost_frames)},
  };
}

}  // namespace

const std::vector<ScoreField>& score_fields() {
  static const std::vector<ScoreField> fields = make_score_fields();
  return fields;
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

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::recovered: return "recovered";
    case Outcome::unobservable: return "unobservable";
    case Outcome::ambiguous: return "ambiguous";
    case Outcome::failed: return "failed";
    case Outcome::tracked: return "tracked";
    case Outcome::imprecise: return "imprecise";
  }
  return "?";
}

Outcome classify_outcome(const EpisodeResult& r, const OutcomeThresholds& t) {
  if (r.status == EpisodeStatus::tracked) return Outcome::tracked;
  if (!r.converged) return Outcome::failed;
  if (!r.pose_observable && !r.step_settled) return Outcome::unobservable;
  if (r.position_error_mm <= t.position_mm && r.rotation_error_deg <= t.rotation_deg) return Outcome::recovered;
  const double same = t.same_image_within * t.feature_tolerance;
  // Written to be false on NaN: an undefined truth does not make a miss imprecise.
  const bool true_images_differ = r.true_image_error > same;
  const bool linear_images_same = r.linear_image_error <= same;
  return true_images_differ || linear_images_same ? Outcome::imprecise : Outcome::ambiguous;
}

std::string outcome_label(const EpisodeResult& r) {
  return r.outcome == Outcome::failed ? status_name(r.status) : outcome_name(r.outcome);
}

}  // namespace usvs::bench
