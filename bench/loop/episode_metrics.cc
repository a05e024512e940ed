#include "bench/loop/episode_metrics.h"

#include <algorithm>
#include <cmath>

namespace usvs::bench {

double percentile_in_place(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const size_t k = static_cast<size_t>(std::lround(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

double root_mean_square(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x * x;
  return v.empty() ? 0 : std::sqrt(sum / v.size());
}

void RecentPoseErrors::add(double position_mm, double rotation_deg) {
  errors_.emplace_back(position_mm, rotation_deg);
  if (static_cast<int>(errors_.size()) > count_) errors_.pop_front();
}

std::pair<double, double> RecentPoseErrors::mean_or(std::pair<double, double> fallback) const {
  if (errors_.empty()) return fallback;
  double position = 0, rotation = 0;
  for (const auto& [mm, deg] : errors_) position += mm, rotation += deg;
  const double rows = static_cast<double>(errors_.size());
  return {position / rows, rotation / rows};
}

void TrackingRecorder::add(double position_mm, double rotation_deg, double feature_error, double still_position_mm,
                           double still_rotation_deg, std::optional<double> still_feature_error_squared) {
  mm_.push_back(position_mm);
  deg_.push_back(rotation_deg);
  feature_sq_ += feature_error * feature_error;
  still_mm_.push_back(still_position_mm);
  still_deg_.push_back(still_rotation_deg);
  if (still_feature_error_squared) {
    still_feature_sq_ += *still_feature_error_squared;
    ++still_feature_samples_;
  } else {
    ++still_lost_frames_;
  }
}

TrackingMetrics TrackingRecorder::metrics() {
  TrackingMetrics m;
  m.samples = static_cast<int>(mm_.size());
  m.rms_mm = root_mean_square(mm_), m.rms_deg = root_mean_square(deg_);
  m.still_rms_mm = root_mean_square(still_mm_), m.still_rms_deg = root_mean_square(still_deg_);
  m.feature_rms = m.samples ? std::sqrt(feature_sq_ / m.samples) : 0;
  m.still_feature_rms = still_feature_samples_ ? std::sqrt(still_feature_sq_ / still_feature_samples_) : 0;
  m.still_lost_frames = still_lost_frames_;
  m.p95_mm = percentile_in_place(mm_, 0.95), m.p95_deg = percentile_in_place(deg_, 0.95);
  m.still_p95_mm = percentile_in_place(still_mm_, 0.95), m.still_p95_deg = percentile_in_place(still_deg_, 0.95);
  return m;
}

}  // namespace usvs::bench
