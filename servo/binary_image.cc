#include "servo/binary_image.h"

namespace usvs::servo {

Moments moments_from_pixels(const BinaryImage& image) {
  Moments out;
  const double area = image.pixel_size * image.pixel_size;
  for (int r = 0; r < image.pixels.rows(); ++r) {
    // Sum the row's x powers first: one y power per row.
    Eigen::Vector4d row_sums = Eigen::Vector4d::Zero();
    for (int c = 0; c < image.pixels.cols(); ++c) {
      if (!image.pixels(r, c)) continue;
      const double x = image.pixel_centre(r, c).x();
      row_sums += Eigen::Vector4d(1, x, x * x, x * x * x);
    }
    if (row_sums[0] == 0) continue;
    const double y = image.pixel_centre(r, 0).y();
    const double yp[4] = {1, y, y * y, y * y * y};
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j) out.m[moment_index(i, j)] += area * row_sums[i] * yp[j];
  }
  return out;
}

}  // namespace usvs::servo
