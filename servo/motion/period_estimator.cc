#include "servo/motion/period_estimator.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace usvs::servo {

PeriodEstimator::PeriodEstimator(const PeriodEstimatorSettings& settings, double dt)
    : settings_(settings), dt_(dt),
      capacity_(static_cast<std::size_t>(std::max(2.0, std::ceil(settings.window_s / dt)))) {}

void PeriodEstimator::add(const FeatureVector& sample) {
  samples_.push_back(sample);
  if (samples_.size() > capacity_) samples_.pop_front();
}

double PeriodEstimator::correlation(int lag) const {
  const int n = static_cast<int>(samples_.size());
  if (lag <= 0 || lag >= n) return 0;
  FeatureVector mean = FeatureVector::Zero();
  for (const FeatureVector& x : samples_) mean += x;
  mean /= n;
  double cross = 0, early = 0, late = 0;
  for (int t = 0; t + lag < n; ++t) {
    const FeatureVector a = samples_[t] - mean, b = samples_[t + lag] - mean;
    cross += a.dot(b);
    early += a.squaredNorm();
    late += b.squaredNorm();
  }
  return early > 0 && late > 0 ? cross / std::sqrt(early * late) : 0;
}

std::optional<double> PeriodEstimator::period() const {
  const int n = static_cast<int>(samples_.size());
  const int first = std::max(2, static_cast<int>(std::floor(settings_.min_period_s / dt_)));
  const int last = std::min(static_cast<int>(std::ceil(settings_.max_period_s / dt_)), n / 2);
  if (last < first + 2) return std::nullopt;
  std::vector<double> r(last + 2, 0.0);
  for (int lag = first - 1; lag <= last + 1 && lag < n; ++lag) r[lag] = correlation(lag);
  double best = -1;
  for (int lag = first; lag <= last; ++lag) best = std::max(best, r[lag]);
  if (best < settings_.min_correlation) return std::nullopt;
  for (int lag = first; lag <= last; ++lag) {
    if (r[lag] < 0.9 * best || r[lag] < r[lag - 1] || r[lag] < r[lag + 1]) continue;
    // The parabola through the peak and its neighbours.
    const double curvature = r[lag - 1] - 2 * r[lag] + r[lag + 1];
    const double offset = curvature < 0 ? 0.5 * (r[lag - 1] - r[lag + 1]) / curvature : 0.0;
    return (lag + std::clamp(offset, -0.5, 0.5)) * dt_;
  }
  return std::nullopt;  // the best lies at the range's end: not a peak inside it
}

}  // namespace usvs::servo
