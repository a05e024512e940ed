// Intensity features of a 2-D ultrasound image: the grey levels of a grid of pixels, each a
// feature, and their interaction matrix, for direct visual servoing on the image (Nadeau & Krupa,
// "Intensity-based ultrasound visual servoing: modeling and validation with 2-D and 3-D probes",
// IEEE T-RO 29(4), 2013).
//
// A pixel at p = (x, y, 0) of the image plane (probe frame) reads the tissue's intensity V there.
// A point fixed in the tissue moves in the probe frame as p_dot = -v + p x w (method.md, eq. 8-9),
// so at a fixed pixel, with g = grad V in the probe frame,
//   I_dot = g . v + (p x g) . w,   L_I = [gx  gy  gz  y gz  -x gz  x gy - y gx].
// (gx, gy) is the image's own gradient, central differences of the smoothed image; gz, the
// gradient out of the plane, is not in one image: it is the central difference of two parallel
// frames, the plane moved by -d and +d along its normal z (an elevation sweep of a 2-D probe, or
// the neighbouring planes of a 3-D one).
//
// The images are smoothed by a Gaussian first: a speckle pattern decorrelates within a speckle
// grain (about a millimetre), so the raw grey levels are linear in the pose only that close; the
// smoothed image keeps the larger structures (an organ's echogenicity against its surroundings)
// whose intensity changes over centimetres. Only pixels whose smoothing footprint lies inside the
// field of view are features: the field's border is fixed in the probe, not in the tissue.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "servo/gray_image.h"

namespace usvs::servo {

struct IntensitySampling {
  double blur_pixels = 3;  // the Gaussian's standard deviation [pixels]; 0: none
  int stride = 2;          // every stride-th pixel in each direction is a feature
};

// Which pixels of an image can be features: in the field of view (row-major, the image's shape).
using ViewMask = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The grey levels of an image, smoothed, as floats on its pixel grid.
struct IntensityField {
  Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> values;
  double pixel_size = 3e-4;  // h [m]
  double x0 = 0, y0 = 0;     // corner of pixel (0, 0) [m] (GrayImage's layout)
};

// The image smoothed by a separable Gaussian of `blur_pixels` (truncated at 3 sigma; the border
// pixels repeated beyond the image).
IntensityField smoothed_intensity(const GrayImage& image, double blur_pixels);

// The features' pixels: every stride-th pixel whose smoothing footprint (3 sigma and the
// gradient's neighbour) lies inside `view`. Row-major order; each entry is r * cols + c.
class IntensityGrid {
 public:
  IntensityGrid() = default;
  IntensityGrid(const ViewMask& view, const IntensitySampling& sampling);
  int size() const { return static_cast<int>(pixels_.size()); }
  const Eigen::VectorXi& pixels() const { return pixels_; }
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  const IntensitySampling& sampling() const { return sampling_; }

  // The smoothed grey levels at the grid's pixels.
  Eigen::VectorXd intensities(const IntensityField& field) const;
  // L_I at the grid's pixels (n x 6, probe twist): the in-plane gradient from `at`, the
  // out-of-plane one from the parallel frames `minus` and `plus` at -offset and +offset [m].
  Eigen::MatrixXd interaction(const IntensityField& at, const IntensityField& minus, const IntensityField& plus,
                              double offset) const;

 private:
  IntensitySampling sampling_;
  int rows_ = 0, cols_ = 0;
  Eigen::VectorXi pixels_;
};

}  // namespace usvs::servo
