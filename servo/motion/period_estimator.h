// The period of a periodic feature disturbance (a breathing organ seen through the image
// features), estimated from the disturbance itself: no respiratory sensor, no knowledge of the
// motion. The normalized autocorrelation of the last `window_s` of samples, summed over the
// features (each made dimensionless by the caller), is searched over lags in [min_period_s,
// max_period_s] (at most half the samples held); the period is the first lag whose correlation
// is a local maximum within 10 % of the best, refined by a parabola through its neighbours.
// A breathing disturbance has its fundamental at the period and its harmonics at fractions of it
// (Lujan's cos^2n), which correlate negatively or weakly at those fractions: the first strong
// peak is the period, not a harmonic or a multiple.
#pragma once

#include <deque>
#include <optional>

#include "servo/features.h"

namespace usvs::servo {

struct PeriodEstimatorSettings {
  double min_period_s = 1.5;      // breathing: 7.5 to 40 breaths a minute
  double max_period_s = 8;
  double window_s = 16;           // the samples searched
  double min_correlation = 0.5;   // weaker: no period (noise, or no periodic motion)
};

class PeriodEstimator {
 public:
  // `dt`: the time between samples [s].
  PeriodEstimator(const PeriodEstimatorSettings& settings, double dt);
  void add(const FeatureVector& sample);
  // The estimate from the samples so far; none until two periods of the shortest are held, or
  // when no lag correlates at min_correlation.
  std::optional<double> period() const;
  // The normalized autocorrelation at a lag of `lag` samples (for tests and diagnostics).
  double correlation(int lag) const;

 private:
  PeriodEstimatorSettings settings_;
  double dt_;
  std::size_t capacity_;
  std::deque<FeatureVector> samples_;
};

}  // namespace usvs::servo
