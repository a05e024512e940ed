// The random draws of the procedural shape families (organ_shape.h, shape_families.h): the same
// doubles on every platform for the same seed. std::uniform_real_distribution's algorithm is left
// to the library; std::mt19937_64's output is fixed by the standard.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace usvs::sim {

class ShapeDraws {
 public:
  explicit ShapeDraws(std::uint64_t seed) : engine_(seed) {}
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(engine_() >> 11) * 0x1.0p-53);
  }
  // Uniform on the unit sphere (Archimedes: z uniform in [-1, 1], longitude uniform).
  Eigen::Vector3d direction() {
    const double z = uniform(-1, 1);
    const double longitude = uniform(0, 2 * std::numbers::pi);
    const double ring = std::sqrt(std::max(0.0, 1 - z * z));
    return {ring * std::cos(longitude), ring * std::sin(longitude), z};
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace usvs::sim
