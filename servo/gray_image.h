// An 8-bit grey-level ultrasound image (B-mode, after log compression) on the probe's pixel grid:
// what a real system's polar snake reads (servo/segmentation/polar_snake.h).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <array>
#include <cstdint>

#include "servo/floor_to_int.h"

namespace usvs::servo {

// Pixel (row r, column c) covers x in [x0 + c h, x0 + (c+1) h], y in [y0 + r h, y0 + (r+1) h]
// of the image plane (probe frame, metres); row 0 is nearest the transducer (as BinaryImage).
struct GrayImage {
  Eigen::Array<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> pixels;  // 0..255
  double pixel_size = 3e-4;  // h [m]
  double x0 = 0, y0 = 0;     // corner of pixel (0, 0) [m]
  int rows() const { return static_cast<int>(pixels.rows()); }
  int cols() const { return static_cast<int>(pixels.cols()); }
  // Bilinear grey level at an image-plane point [m]; 0 outside the image.
  float sample(double x, double y) const {
    const double u = (x - x0) / pixel_size - 0.5, v = (y - y0) / pixel_size - 0.5;
    // Inside: the four neighbours exist (and a NaN or infinite point is outside).
    if (!(u >= 0 && v >= 0 && u < cols() - 1 && v < rows() - 1)) return 0;
    const int c = floor_to_int(u), r = floor_to_int(v);
    const float fu = static_cast<float>(u - c), fv = static_cast<float>(v - r);
    const float top = (1 - fu) * pixels(r, c) + fu * pixels(r, c + 1);
    const float bottom = (1 - fu) * pixels(r + 1, c) + fu * pixels(r + 1, c + 1);
    return (1 - fv) * top + fv * bottom;
  }
  // Bilinear in table[grey] (e.g. the echo intensity a grey level displays) instead of the grey
  // level: the mean of a quantity is kept where the grey level's would not be (log compression).
  float sample_through(double x, double y, const std::array<float, 256>& table) const {
    const double u = (x - x0) / pixel_size - 0.5, v = (y - y0) / pixel_size - 0.5;
    if (!(u >= 0 && v >= 0 && u < cols() - 1 && v < rows() - 1)) return table[0];
    const int c = floor_to_int(u), r = floor_to_int(v);
    const float fu = static_cast<float>(u - c), fv = static_cast<float>(v - r);
    const float top = (1 - fu) * table[pixels(r, c)] + fu * table[pixels(r, c + 1)];
    const float bottom = (1 - fu) * table[pixels(r + 1, c)] + fu * table[pixels(r + 1, c + 1)];
    return (1 - fv) * top + fv * bottom;
  }
};

}  // namespace usvs::servo
