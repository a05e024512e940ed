#include "bench/loop/episode_result.h"

namespace usvs::bench {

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
