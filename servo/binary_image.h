// A binary (segmented) ultrasound image and its moments by pixel sums: what a real system that
// thresholds its image computes instead of the exact polygon moments of eq. 24.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "servo/moments.h"

namespace usvs::servo {

// Pixel (row r, column c) covers x in [x0 + c h, x0 + (c+1) h], y in [y0 + r h, y0 + (r+1) h]
// of the image plane (probe frame, metres); row 0 is nearest the transducer.
struct BinaryImage {
  Eigen::Array<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> pixels;  // 0 or 1
  double pixel_size = 3e-4;   // h [m]
  double x0 = 0, y0 = 0;      // corner of pixel (0, 0) [m]
  Eigen::Vector2d pixel_centre(int row, int col) const {
    return {x0 + (col + 0.5) * pixel_size, y0 + (row + 0.5) * pixel_size};
  }
};

// m_ij = sum over set pixels of x^i y^j h^2 (pixel centres): converges to eq. 1 as h -> 0.
Moments moments_from_pixels(const BinaryImage& image);

}  // namespace usvs::servo
