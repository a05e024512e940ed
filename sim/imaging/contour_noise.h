// The probe's sensing errors on a polar-sampled contour: what a segmented ultrasound image adds to
// the true section. Seeded: one ContourNoise per episode, so the same seed gives the same noise.
//   - white noise: each point moved along the contour normal by N(0, sigma^2) (about one pixel:
//     0.3 mm for a 0.3 mm image);
//   - jitter: a low-pass (first-order autoregressive) offset per angle, correlated from frame to
//     frame: j <- c j + sqrt(1 - c^2) N(0, jitter_sigma^2);
//   - dropouts: each point missing with probability `dropout` (speckle, shadowing).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "servo/polar_contour.h"

namespace usvs::sim {

struct ContourNoiseSettings {
  double sigma = 0;               // m
  double jitter_sigma = 0;        // m
  double jitter_correlation = 0.9;  // per image, in [0, 1)
  double dropout = 0;             // probability per point and image
  bool any() const { return sigma > 0 || jitter_sigma > 0 || dropout > 0; }
};

class ContourNoise {
 public:
  ContourNoise(const ContourNoiseSettings& settings, std::uint64_t seed, int angle_count);
  // Perturbs the valid samples in place (their points only; the truth normals are kept).
  void apply(servo::PolarContour& contour);

 private:
  ContourNoiseSettings settings_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::vector<double> jitter_;
};

}  // namespace usvs::sim
