#include "sim/imaging/contour_noise.h"

#include <cmath>

namespace usvs::sim {

ContourNoise::ContourNoise(const ContourNoiseSettings& settings, std::uint64_t seed, int angle_count)
    : settings_(settings), rng_(seed), jitter_(angle_count) {
  // Start the jitter in its stationary distribution rather than at zero.
  for (double& j : jitter_) j = settings_.jitter_sigma * normal_(rng_);
}

void ContourNoise::apply(servo::PolarContour& contour) {
  if (!settings_.any()) return;
  const double c = settings_.jitter_correlation;
  const double innovation = settings_.jitter_sigma * std::sqrt(1 - c * c);
  for (size_t k = 0; k < contour.samples.size(); ++k) {
    servo::PolarSample& s = contour.samples[k];
    // Every draw happens whether or not the sample is valid, so that one sample's validity never
    // shifts the random sequence of the others.
    jitter_[k] = c * jitter_[k] + innovation * normal_(rng_);
    const double offset = settings_.sigma * normal_(rng_) + jitter_[k];
    const bool dropped = uniform_(rng_) < settings_.dropout;
    if (!s.valid) continue;
    s.point += offset * s.outward;
    if (dropped) s.valid = false;
  }
}

}  // namespace usvs::sim
