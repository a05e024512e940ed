// What an episode is scored by, apart from the loop that produces it: the pose error over the
// last servo images, a moving target's tracking window, and the order statistics they use. The
// truth only scores: nothing here feeds back into the servo.
#pragma once

#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "bench/loop/episode_result.h"

namespace usvs::bench {

// The q-th percentile (nearest rank) of v, reordering v; 0 for an empty v.
double percentile_in_place(std::vector<double>& v, double q);
// sqrt(mean of v^2); 0 for an empty v.
double root_mean_square(const std::vector<double>& v);

// The pose error (mm, deg) of the last `count` servo images, for EpisodeResult's *_last25.
class RecentPoseErrors {
 public:
  explicit RecentPoseErrors(int count) : count_(count) {}
  void add(double position_mm, double rotation_deg);
  void clear() { errors_.clear(); }
  // The means, or `fallback` (the final errors) when no servo image was seen.
  std::pair<double, double> mean_or(std::pair<double, double> fallback) const;

 private:
  int count_;
  std::deque<std::pair<double, double>> errors_;
};

// The tracking window of a moving target (TrackingMetrics): per image, the servoed probe against
// the moving target and a probe that does nothing (held where the target was at capture).
class TrackingRecorder {
 public:
  void clear() { *this = {}; }
  // `feature_error`: |s - s*| of the servoed probe; `still_feature_error_squared`: |s - s*|^2 of
  // the still probe, none when its plane lost the object (no features).
  void add(double position_mm, double rotation_deg, double feature_error, double still_position_mm,
           double still_rotation_deg, std::optional<double> still_feature_error_squared);
  TrackingMetrics metrics();  // reorders its samples (percentiles)

 private:
  std::vector<double> mm_, deg_, still_mm_, still_deg_;
  double feature_sq_ = 0, still_feature_sq_ = 0;
  int still_feature_samples_ = 0, still_lost_frames_ = 0;
};

}  // namespace usvs::bench
