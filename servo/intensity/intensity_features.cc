#include "servo/intensity/intensity_features.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace usvs::servo {
namespace {

// The smoothing footprint's half-width [pixels]: the truncated Gaussian's.
int kernel_radius(double blur_pixels) { return blur_pixels > 0 ? static_cast<int>(std::ceil(3 * blur_pixels)) : 0; }

std::vector<float> gaussian_taps(double blur_pixels) {
  const int radius = kernel_radius(blur_pixels);
  std::vector<float> taps(2 * radius + 1, 1.f);
  if (radius == 0) return taps;
  double sum = 0;
  for (int k = -radius; k <= radius; ++k) sum += std::exp(-0.5 * k * k / (blur_pixels * blur_pixels));
  for (int k = -radius; k <= radius; ++k)
    taps[k + radius] = static_cast<float>(std::exp(-0.5 * k * k / (blur_pixels * blur_pixels)) / sum);
  return taps;
}

}  // namespace

IntensityField smoothed_intensity(const GrayImage& image, double blur_pixels) {
  IntensityField out;
  out.pixel_size = image.pixel_size;
  out.x0 = image.x0, out.y0 = image.y0;
  const int rows = image.rows(), cols = image.cols();
  out.values = image.pixels.cast<float>();
  const std::vector<float> taps = gaussian_taps(blur_pixels);
  const int radius = kernel_radius(blur_pixels);
  if (radius == 0 || rows == 0 || cols == 0) return out;
  // Along the rows, then along the columns; the border pixel repeated. Each pass is a sum of
  // shifted rows (contiguous, vectorised): 2 (2 radius + 1) multiply-adds a pixel.
  Eigen::ArrayXf padded(cols + 2 * radius);
  Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> across(rows, cols);
  for (int r = 0; r < rows; ++r) {
    padded.head(radius).setConstant(out.values(r, 0));
    padded.segment(radius, cols) = out.values.row(r).transpose();
    padded.tail(radius).setConstant(out.values(r, cols - 1));
    auto row = across.row(r);
    row = taps[0] * padded.head(cols).transpose();
    for (int k = 1; k <= 2 * radius; ++k) row += taps[k] * padded.segment(k, cols).transpose();
  }
  for (int r = 0; r < rows; ++r) {
    auto row = out.values.row(r);
    row = taps[0] * across.row(std::clamp(r - radius, 0, rows - 1));
    for (int k = 1; k <= 2 * radius; ++k) row += taps[k] * across.row(std::clamp(r - radius + k, 0, rows - 1));
  }
  return out;
}

IntensityGrid::IntensityGrid(const ViewMask& view, const IntensitySampling& sampling)
    : sampling_(sampling), rows_(static_cast<int>(view.rows())), cols_(static_cast<int>(view.cols())) {
  if (sampling.stride < 1) throw std::invalid_argument("IntensityGrid: stride " + std::to_string(sampling.stride) + " < 1");
  // A pixel's features read the field within its smoothing radius and one pixel more (the
  // gradient's neighbours): all of that must be in view.
  const int reach = kernel_radius(sampling.blur_pixels) + 1;
  // In view within `reach` along the row first, then along the column: the square footprint.
  ViewMask across = ViewMask::Constant(rows_, cols_, false);
  for (int r = 0; r < rows_; ++r)
    for (int c = reach; c < cols_ - reach; ++c) {
      bool all = true;
      for (int k = -reach; k <= reach && all; ++k) all = view(r, c + k);
      across(r, c) = all;
    }
  std::vector<int> kept;
  for (int r = reach; r < rows_ - reach; r += sampling.stride)
    for (int c = reach; c < cols_ - reach; c += sampling.stride) {
      bool all = true;
      for (int k = -reach; k <= reach && all; ++k) all = across(r + k, c);
      if (all) kept.push_back(r * cols_ + c);
    }
  pixels_ = Eigen::Map<const Eigen::VectorXi>(kept.data(), static_cast<Eigen::Index>(kept.size()));
}

Eigen::VectorXd IntensityGrid::intensities(const IntensityField& field) const {
  if (field.values.rows() != rows_ || field.values.cols() != cols_)
    throw std::invalid_argument("IntensityGrid: an image of " + std::to_string(field.values.rows()) + " x " +
                                std::to_string(field.values.cols()) + " pixels, the grid's is " + std::to_string(rows_) +
                                " x " + std::to_string(cols_));
  Eigen::VectorXd out(size());
  const float* values = field.values.data();
  for (int k = 0; k < size(); ++k) out[k] = values[pixels_[k]];
  return out;
}

Eigen::MatrixXd IntensityGrid::interaction(const IntensityField& at, const IntensityField& minus,
                                           const IntensityField& plus, double offset) const {
  if (!(offset > 0)) throw std::invalid_argument("IntensityGrid::interaction: the parallel frames' offset must be > 0");
  for (const IntensityField* field : {&at, &minus, &plus})
    if (field->values.rows() != rows_ || field->values.cols() != cols_)
      throw std::invalid_argument("IntensityGrid::interaction: an image of another size than the grid's");
  Eigen::MatrixXd L(size(), 6);
  const double h = at.pixel_size;
  const float* f = at.values.data();
  const float* below = minus.values.data();
  const float* above = plus.values.data();
  for (int k = 0; k < size(); ++k) {
    const int i = pixels_[k], r = i / cols_, c = i % cols_;
    const double x = at.x0 + (c + 0.5) * h, y = at.y0 + (r + 0.5) * h;
    const double gx = (f[i + 1] - f[i - 1]) / (2 * h);
    const double gy = (f[i + cols_] - f[i - cols_]) / (2 * h);
    const double gz = (above[i] - below[i]) / (2 * offset);
    L.row(k) << gx, gy, gz, y * gz, -x * gz, x * gy - y * gx;
  }
  return L;
}

}  // namespace usvs::servo
