// floor(x) as an int, for grid lookups in inner loops. std::floor is a libm call on baseline
// x86-64 (its inline form, roundss, needs SSE4.1, which Debian's default target does not assume):
// in the B-mode image's scatterer field (three per sample) and the snake's bilinear samples it was
// a tenth of a frame's time. Exact for -2^31 <= x < 2^31 (the truncation is x's integer part, one
// less below zero when x was not already an integer). A NaN or an x outside that range has no
// defined result, as with static_cast<int>(std::floor(x)): callers check their range first.
#pragma once

namespace usvs::servo {

inline int floor_to_int(float x) {
  const int truncated = static_cast<int>(x);
  return truncated - (x < static_cast<float>(truncated));
}

inline int floor_to_int(double x) {
  const int truncated = static_cast<int>(x);
  return truncated - (x < static_cast<double>(truncated));
}

}  // namespace usvs::servo
