#include "sim/imaging/bmode.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>

namespace usvs::sim {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kFwhmPerSigma = 2.3548200450309493;  // 2 sqrt(2 ln 2)
constexpr int kNoiseBits = 16;
constexpr int kCoverageLines = 4;                     // scanlines per pixel row of the tissue coverage
constexpr std::uint32_t kNoiseMask = (1u << kNoiseBits) - 1;
// The electronic noise's draw for pixel (r, col) strides through its table by these (mod 2^16).
constexpr std::uint32_t kNoiseRowStride = 7919u, kNoiseColumnStride = 31u;
constexpr std::uint32_t kInverseNoiseColumnStride = 31711u;  // 31 x 31711 = 1 mod 2^16
static_assert(((kNoiseColumnStride * kInverseNoiseColumnStride) & kNoiseMask) == 1);

// dB/(cm MHz) at f0 -> one-way amplitude attenuation [Np/m].
double nepers_per_metre(double db_cm_mhz, double f0_hz) { return db_cm_mhz * (f0_hz * 1e-6) * 100.0 / 8.685889638; }

// log2 by the float's exponent and a quartic in its mantissa (error ~1e-4, 5e-4 dB): the
// compression of ~10^5 pixels a frame would otherwise cost as much as the convolution.
inline float fast_log2(float x) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 0xff) - 127);
  const float m = std::bit_cast<float>((bits & 0x007fffffu) | 0x3f800000u);
  return e + (-1.7417939f + (2.8212026f + (-1.4699568f + (0.44717955f - 0.056570851f * m) * m) * m) * m);
}

using Plane = BmodeSimulator::Plane;

// The display's log compression of an echo power (squared envelope) to 8 bits:
// 255 (10 log10(E^2) - (max - DR)) / DR, with 10 log10 = (10 log10 2) log2.
class LogCompression {
 public:
  explicit LogCompression(const BmodeParameters& p)
      : per_log2_(static_cast<float>(255 * 10 * std::log10(2.0) / p.dynamic_range_db)),
        offset_(static_cast<float>(-255 * (p.max_db - p.dynamic_range_db) / p.dynamic_range_db)) {}
  // Black unless the power is positive (also a NaN power, which an extreme TGC can make: its
  // fast_log2 would be bright). Written as selects of values computed for any power, so that a
  // loop of it vectorises.
  std::uint8_t operator()(float power) const {
    float shown = per_log2_ * fast_log2(power) + offset_;
    shown = shown < 0.f ? 0.f : shown;  // std::clamp's
    shown = 255.f < shown ? 255.f : shown;
    shown = power > 0.f ? shown : 0.f;
    return static_cast<std::uint8_t>(shown);
  }

 private:
  float per_log2_, offset_;
};

// The bilinear sample at continuous index (u, v) of a rows x cols grid (integers at the samples):
// its top-left sample and fractions, or index -1 outside [0, cols - 1] x [0, rows - 1]. The last
// row and column are inside (their fraction is 1 against the one before).
template <class Sample>
Sample bilinear_at(double u, double v, int rows, int cols) {
  Sample g;
  if (!(u >= 0 && v >= 0 && u <= cols - 1 && v <= rows - 1) || rows < 2 || cols < 2) return g;
  const int c = std::min(static_cast<int>(u), cols - 2), r = std::min(static_cast<int>(v), rows - 2);
  g.index = r * cols + c;
  g.fu = static_cast<float>(u - c), g.fv = static_cast<float>(v - r);
  return g;
}

// `data` (row stride `cols`) interpolated at a bilinear sample.
template <class Sample>
float interpolate(const float* data, int cols, const Sample& g) {
  const float* q = data + g.index;
  const float top = q[0] + g.fu * (q[1] - q[0]), bottom = q[cols] + g.fu * (q[cols + 1] - q[cols]);
  return top + g.fv * (bottom - top);
}

// The fraction of each pixel inside `section` (non-zero winding), from `sub` scanlines per pixel
// row, each covering its pixels by the exact length of its inside intervals: the tissue map's
// boundary sits where the section's is, not on the pixel centres' staircase (the binary labels'
// half-pixel steps would move the B-mode edge, and the contour found in it, by up to 0.15 mm as
// the section slides under the pixel grid). `begin`/`end`: each row's span of covered columns.
// Only the rows with a span are set unless `zero_all` (a caller reading only the spans skips
// clearing the rest: most of the frame, for an object in an anechoic medium).
void coverage(const servo::Section& section, int rows, int cols, double h, double x0, int sub, bool zero_all,
              Plane& cover, std::vector<int>& begin, std::vector<int>& end) {
  cover.resize(rows, cols);
  if (zero_all) cover.setZero();
  begin.assign(rows, cols), end.assign(rows, 0);
  const float w = 1.f / static_cast<float>(sub);
  for (const ScanlineSpan& span : inside_spans(section, h / sub, rows * sub)) {
    const int r = span.line / sub;
    float* row = &cover(r, 0);
    const double ua = std::clamp((span.x_begin - x0) / h, 0.0, double(cols)),
                 ub = std::clamp((span.x_end - x0) / h, 0.0, double(cols));
    if (!(ub > ua)) continue;
    if (!zero_all && begin[r] == cols && end[r] == 0) std::fill(row, row + cols, 0.f);  // the row's first span
    const int ca = std::min(cols - 1, static_cast<int>(ua)), cb = static_cast<int>(ub);
    if (ca == cb || cb >= cols) {
      if (ca == cb) row[ca] += w * static_cast<float>(ub - ua);
      else {
        row[ca] += w * static_cast<float>(ca + 1 - ua);
        for (int c = ca + 1; c < cols; ++c) row[c] += w;
      }
    } else {
      row[ca] += w * static_cast<float>(ca + 1 - ua);
      for (int c = ca + 1; c < cb; ++c) row[c] += w;
      row[cb] += w * static_cast<float>(ub - cb);
    }
    begin[r] = std::min(begin[r], ca);
    end[r] = std::max(end[r], std::min(cols, cb + 1));
  }
}

}  // namespace

BmodeSimulator::Kernel BmodeSimulator::gaussian_kernel(double fwhm_pixels) {
  Kernel k;
  const double sigma = std::max(fwhm_pixels, 1e-3) / kFwhmPerSigma;
  k.radius = std::max(1, static_cast<int>(std::ceil(3 * sigma)));
  k.taps.resize(2 * k.radius + 1);
  double energy = 0;
  for (int i = -k.radius; i <= k.radius; ++i) {
    const double v = std::exp(-0.5 * i * i / (sigma * sigma));
    k.taps[i + k.radius] = static_cast<float>(v);
    energy += v * v;
  }
  // Unit L2 norm: white input keeps its variance, so speckle of any PSF width has the same RMS.
  const float scale = static_cast<float>(1 / std::sqrt(energy));
  k.sum = 0;
  for (float& t : k.taps) t *= scale, k.sum += t;
  return k;
}

double BmodeSimulator::axial_fwhm() const { return sim::axial_fwhm(p_); }

double BmodeSimulator::lateral_fwhm(double depth) const { return sim::lateral_fwhm(p_, depth); }

BmodeSimulator::BmodeSimulator(const BmodeParameters& parameters, const ProbeGeometry& probe, std::uint64_t seed)
    : BmodeSimulator(parameters, probe, seed, std::mt19937_64(seed)) {}

BmodeSimulator::BmodeSimulator(const BmodeParameters& parameters, const ProbeGeometry& probe, std::uint64_t seed,
                               std::mt19937_64&& rng)
    : p_(parameters), probe_(probe), scatterers_(seed, rng) {
  validate(p_, "", "bmode", probe.pixel_size);
  image_rows_ = static_cast<int>(std::lround(probe.depth / probe.pixel_size));
  image_cols_ = static_cast<int>(std::lround(probe.width / probe.pixel_size));
  const double h = probe.pixel_size;
  convex_ = p_.array == ProbeArray::convex;
  steered_ = !convex_ && p_.steering_deg != 0;
  rows_ = image_rows_;
  cols_ = image_cols_;
  if (steered_) {
    // Beams one pixel apart across them (h / cos along the face, over the face's width), each
    // long enough to reach the image's depth.
    steer_ = p_.steering_deg * std::numbers::pi / 180;
    beam_pitch_ = h / std::cos(steer_);
    cols_ = std::max(2, static_cast<int>(std::lround(probe.width / beam_pitch_)));
    x_first_ = -0.5 * (cols_ - 1) * beam_pitch_;
    rows_ = static_cast<int>(std::ceil(image_rows_ / std::cos(steer_) - 1e-9));
  }
  if (convex_) {
    // Beams a pixel apart at mid-depth: at the deepest rows ~0.45 mm apart (the lateral PSF is
    // 2.6 mm wide there), at the face ~0.15 mm.
    const double sector = p_.sector_deg * std::numbers::pi / 180;
    cols_ = std::max(2, static_cast<int>(std::ceil(sector * (p_.convex_radius + 0.5 * probe.depth) / h)));
    dtheta_ = sector / cols_;
    theta0_ = -0.5 * sector + 0.5 * dtheta_;
  }
  if (scan_converted()) {
    const double x0 = -0.5 * probe.width;
    grid_x_.resize(static_cast<size_t>(rows_) * cols_), grid_y_.resize(grid_x_.size());
    grid_sample_.resize(grid_x_.size());
    for (int r = 0; r < rows_; ++r)
      for (int c = 0; c < cols_; ++c) {
        const Eigen::Vector2d q = grid_point(r, c);
        const size_t i = static_cast<size_t>(r) * cols_ + c;
        grid_x_[i] = static_cast<float>(q.x()), grid_y_[i] = static_cast<float>(q.y());
        grid_sample_[i] = bilinear_at<GridSample>((q.x() - x0) / h - 0.5, q.y() / h - 0.5, image_rows_, image_cols_);
      }
    // Scan conversion: every image pixel centre's place on the beam grid.
    image_sample_.resize(static_cast<size_t>(image_rows_) * image_cols_);
    for (int r = 0; r < image_rows_; ++r)
      for (int c = 0; c < image_cols_; ++c) {
        const Eigen::Vector2d uv = beam_coordinates(Eigen::Vector2d(x0 + (c + 0.5) * h, (r + 0.5) * h));
        image_sample_[static_cast<size_t>(r) * image_cols_ + c] = bilinear_at<GridSample>(uv.x(), uv.y(), rows_, cols_);
      }
  }
  if (steered_) {
    // The two-way carrier phase of a steered beam against the unsteered one at each grid sample:
    // the scatterer field is the unsteered beam's baseband field.
    const double k2 = 4 * std::numbers::pi * p_.centre_frequency_hz / p_.speed_of_sound;
    const double dx = std::sin(steer_), dy = std::cos(steer_) - 1;
    ramp_re_.resize(grid_x_.size()), ramp_im_.resize(grid_x_.size());
    for (size_t i = 0; i < grid_x_.size(); ++i) {
      const double phase = -k2 * (dx * grid_x_[i] + dy * grid_y_[i]);
      ramp_re_[i] = static_cast<float>(std::cos(phase)), ramp_im_[i] = static_cast<float>(std::sin(phase));
    }
  }

  // The elevational beam: a Gaussian of FWHM slice_thickness (at every depth, or at the lens's
  // focus, widening away from it: elevation_fwhm), sampled over +-elevation_extent FWHM/2 of its
  // widest row by the cuts (labels) and, inside each cut, by the speckle elevations; each row
  // weighs them by its own profile.
  const int n = p_.elevation_cuts, m = p_.speckle_samples_per_cut;
  // The widest over every depth any steered grid reaches (steering up to 30 deg, validate()): one
  // span for all of a compound's views, which are handed the same cuts.
  double widest = p_.slice_thickness;
  if (p_.elevation_focus_depth > 0)
    for (double depth : {0.0, probe.depth / std::cos(std::numbers::pi / 6) + h})
      widest = std::max(widest, sim::elevation_fwhm(p_, depth));
  const double spacing = p_.elevation_extent * widest / n;
  for (int c = 0; c < n; ++c) {
    const double zc = (c - 0.5 * (n - 1)) * spacing;
    cut_z_.push_back(zc);
    std::vector<double> zs;
    for (int s = 0; s < m; ++s) zs.push_back(zc + (s - 0.5 * (m - 1)) * spacing / m);
    sample_z_.push_back(zs);
  }
  row_sample_weight_.resize(static_cast<size_t>(rows_) * n * m);
  row_cut_weight_.resize(static_cast<size_t>(rows_) * n);
  for (int r = 0; r < rows_; ++r) {
    const double fwhm = p_.elevation_focus_depth > 0 ? sim::elevation_fwhm(p_, (r + 0.5) * h) : p_.slice_thickness;
    const double sigma_e = std::max(fwhm, 1e-9) / kFwhmPerSigma;
    double total = 0;
    for (int c = 0; c < n; ++c) {
      double cut_total = 0;
      for (int s = 0; s < m; ++s) {
        const double z = sample_z_[c][s];
        const double w = p_.slice_thickness > 0 ? std::exp(-0.5 * z * z / (sigma_e * sigma_e)) : 1.0;
        row_sample_weight_[(static_cast<size_t>(r) * n + c) * m + s] = static_cast<float>(w);
        cut_total += w;
      }
      row_cut_weight_[static_cast<size_t>(r) * n + c] = cut_total;
      total += cut_total;
    }
    for (int c = 0; c < n; ++c) row_cut_weight_[static_cast<size_t>(r) * n + c] /= total;
  }

  axial_ = gaussian_kernel(axial_fwhm() / h);
  // Lateral kernels by row, shared between rows whose widths agree to a tenth of a pixel.
  std::map<long, int> by_width;
  lateral_of_row_.resize(rows_);
  for (int r = 0; r < rows_; ++r) {
    // The kernel runs across the grid's columns: pixels, or beams (r dtheta apart at radius r).
    const double spacing = convex_ ? (p_.convex_radius + (r + 0.5) * h) * dtheta_ : h;
    const long key = std::lround(10 * lateral_fwhm((r + 0.5) * h) / spacing);
    auto [it, inserted] = by_width.emplace(key, static_cast<int>(lateral_.size()));
    if (inserted) lateral_.push_back(gaussian_kernel(key / 10.0));
    lateral_of_row_[r] = it->second;
  }

  // After the scatterers' table (an even number of draws, so none is left in a distribution).
  std::normal_distribution<float> normal(0.f, 1.f);
  // Complex noise of unit RMS modulus (each part of variance 1/2). Pixel (r, col) of a frame takes
  // draw (offset + kNoiseRowStride r + kNoiseColumnStride col) mod 2^16; stored at that index times
  // the column stride's inverse, so a row's draws are consecutive entries (loads the compression
  // loop vectorises, not a cache line per pixel).
  noise_re_.resize(kNoiseMask + 1), noise_im_.resize(kNoiseMask + 1);
  for (std::uint32_t i = 0; i <= kNoiseMask; ++i) {
    const std::uint32_t at = (i * kInverseNoiseColumnStride) & kNoiseMask;
    noise_re_[at] = normal(rng) * static_cast<float>(M_SQRT1_2), noise_im_[at] = normal(rng) * static_cast<float>(M_SQRT1_2);
  }

  // Calibration: unit-echogenicity tissue over the whole view, no attenuation, boundaries or
  // noise; its mean squared envelope away from the edges sets the scale (unit speckle RMS).
  BmodeParameters flat = p_;
  flat.object = {1.0, 0.0, 1.0};
  flat.medium = flat.object;
  flat.structures.clear();
  flat.tgc_db_cm_mhz = 0;
  flat.boundary_echo = 0;
  servo::Contour all;
  const double margin = 0.01;
  all.points = {{-0.5 * probe.width - margin, -margin}, {0.5 * probe.width + margin, -margin},
                {0.5 * probe.width + margin, probe.depth + margin}, {-0.5 * probe.width - margin, probe.depth + margin}};
  all.normals.assign(4, Eigen::Vector3d::UnitZ());
  const BmodeCuts cuts{std::vector<servo::Section>(n, servo::section_of(all)), {}};
  boundary_gain_.assign(rows_, 0.f);
  row_scale_.assign(rows_, 1.f);
  tgc_gain_.assign(rows_, 1.f);
  BmodeFrame frame;
  Plane grid_envelope;
  std::swap(p_, flat);
  render_unnormalised(cuts, Eigen::Isometry3d::Identity(), 0, false, frame, &grid_envelope);
  std::swap(p_, flat);
  // Per row, since the scatterer lattice's own correlation makes the speckle power depend a little
  // on the lateral PSF's width (so on depth); averaged over +-15 rows (the speckle of one row
  // would leave ~15 % noise), the rows within the axial kernel of the top and bottom edges taking
  // their nearest interior row's value.
  int edge = 0;  // the widest lateral kernel's reach (a convex grid's is near the face)
  for (const Kernel& k : lateral_) edge = std::max(edge, k.radius);
  std::vector<double> row_power(rows_, 0);
  for (int r = 0; r < rows_; ++r) {
    double power = 0;
    for (int c = edge; c < cols_ - edge; ++c) power += double(grid_envelope(r, c)) * grid_envelope(r, c);
    row_power[r] = power / std::max(1, cols_ - 2 * edge);
  }
  const int first = std::min(axial_.radius, rows_ - 1), last = std::max(first, rows_ - 1 - axial_.radius);
  row_scale_.resize(rows_);
  for (int r = 0; r < rows_; ++r) {
    const int centre = std::clamp(r, first, last);
    const int lo = std::max(first, centre - 15), hi = std::min(last, centre + 15);
    double sum = 0;
    for (int q = lo; q <= hi; ++q) sum += row_power[q];
    const double mean = sum / (hi - lo + 1);
    row_scale_[r] = mean > 0 ? static_cast<float>(1 / std::sqrt(mean)) : 1.f;
  }
  if (scan_converted()) {
    // The scan conversion's interpolation averages neighbouring samples that are only partly
    // alike, which darkens speckle by ~5 %: each grid row is brightened by the ratio of its power
    // on the grid to the power of the image pixels it feeds (over +-15 rows, as above), measured
    // on the same calibration frame. A boundary line keeps its peak (boundary_gain_ below divides
    // by the same scale).
    std::vector<double> image_power(rows_, 0);
    std::vector<int> image_count(rows_, 0);
    for (size_t i = 0; i < image_sample_.size(); ++i) {
      const GridSample& g = image_sample_[i];
      if (g.index < 0) continue;
      const int r = g.index / cols_, c = g.index - r * cols_;
      if (c < edge || c + 1 >= cols_ - edge) continue;
      image_power[r] += double(frame.envelope.data()[i]) * frame.envelope.data()[i], ++image_count[r];
    }
    for (int r = 0; r < rows_; ++r) {
      const int lo = std::max(0, r - 15), hi = std::min(rows_ - 1, r + 15);
      double grid = 0, image = 0;
      int count = 0;
      for (int q = lo; q <= hi; ++q)
        if (image_count[q] > 0) grid += row_power[q], image += image_power[q] / image_count[q], ++count;
      if (count > 0 && image > 0 && grid > 0) row_scale_[r] *= static_cast<float>(std::sqrt(grid / image));
    }
  }
  // A normal-incidence line of amplitude a per pixel peaks at a * lateral sum * axial centre tap.
  std::vector<float> unit_boundary_gain(rows_);  // ... of a line of unit peak envelope
  for (int r = 0; r < rows_; ++r) {
    const float peak = row_scale_[r] * lateral_[lateral_of_row_[r]].sum * axial_.taps[axial_.radius];
    boundary_gain_[r] = static_cast<float>(p_.boundary_echo) / peak;
    unit_boundary_gain[r] = 1.f / peak;
  }
  for (const TissueProperties& structure : p_.structures) {
    const float echo = static_cast<float>(p_.reflection_echo * std::abs(reflection_coefficient(p_.medium, structure)));
    structure_boundary_gain_.emplace_back(rows_);
    for (int r = 0; r < rows_; ++r) structure_boundary_gain_.back()[r] = echo * unit_boundary_gain[r];
  }
  // The TGC's gain by depth (a convex grid's rows are depths along its beams).
  const double tgc = 2 * nepers_per_metre(p_.tgc_db_cm_mhz, p_.centre_frequency_hz);
  for (int r = 0; r < rows_; ++r) tgc_gain_[r] = static_cast<float>(std::exp(tgc * (r + 0.5) * h));

  // Compounding: the other angles, evenly over +-compound_max_deg (this simulator is the centre one).
  const int angles = p_.compound_angles;
  for (int a = 0; a < angles; ++a) {
    if (2 * a == angles - 1) continue;
    BmodeParameters view = p_;
    view.compound_angles = 1, view.compound_max_deg = 0;
    view.steering_deg = p_.steering_deg + (2.0 * a / (angles - 1) - 1) * p_.compound_max_deg;
    other_angles_.emplace_back(view, probe, seed);
  }
}

BmodeFrame BmodeSimulator::render(const std::vector<servo::Section>& cuts, const Eigen::Isometry3d& X_OS,
                                  std::uint64_t frame) const {
  return render(BmodeCuts{cuts, {}}, X_OS, frame);
}

BmodeFrame BmodeSimulator::render(const BmodeCuts& cuts, const Eigen::Isometry3d& X_OS, std::uint64_t frame) const {
  BmodeFrame out;
  // Each angle's transmit has its own electronic noise: frame numbers angles apart.
  const std::uint64_t angles = other_angles_.size() + 1;
  render_unnormalised(cuts, X_OS, frame * angles, true, out);
  if (other_angles_.empty()) return out;
  // Compounding: the mean echo intensity of the angles that cover each pixel (a steered frame's
  // parallelogram leaves the image's lower corners on one side uncovered; an unsteered one covers all).
  const auto t0 = Clock::now();
  Plane power = Plane::Zero(image_rows_, image_cols_), looks = Plane::Zero(image_rows_, image_cols_);
  auto add = [&](const BmodeSimulator& view, const BmodeFrame& f) {
    const float* e = f.envelope.data();
    float* sum = power.data();
    float* n = looks.data();
    const Eigen::Index pixels = power.size();
    if (!view.scan_converted()) {
      for (Eigen::Index i = 0; i < pixels; ++i) sum[i] += e[i] * e[i], n[i] += 1;
    } else {
      for (Eigen::Index i = 0; i < pixels; ++i)
        if (view.image_sample_[i].index >= 0) sum[i] += e[i] * e[i], n[i] += 1;
    }
  };
  add(*this, out);
  out.time_compression_s += seconds_since(t0);
  for (size_t a = 0; a < other_angles_.size(); ++a) {
    const BmodeSimulator& view = other_angles_[a];
    BmodeFrame f;
    view.render_unnormalised(cuts, X_OS, frame * angles + a + 1, true, f);
    out.time_labels_s += f.time_labels_s, out.time_speckle_s += f.time_speckle_s;
    out.time_convolution_s += f.time_convolution_s, out.time_compression_s += f.time_compression_s;
    const auto t1 = Clock::now();
    add(view, f);
    out.time_compression_s += seconds_since(t1);
  }
  const auto t2 = Clock::now();
  const LogCompression grey(p_);
  power /= looks.max(1.f);  // no look: black
  out.envelope = power.sqrt();
  for (Eigen::Index i = 0; i < power.size(); ++i) out.image.pixels.data()[i] = grey(power.data()[i]);
  out.time_compression_s += seconds_since(t2);
  return out;
}

Eigen::Vector2d BmodeSimulator::beam_coordinates(const Eigen::Vector2d& q) const {
  if (steered_) {
    const double along = q.y() / std::cos(steer_);  // the path from the face along the beam
    return Eigen::Vector2d((q.x() - along * std::sin(steer_) - x_first_) / beam_pitch_, along / probe_.pixel_size - 0.5);
  }
  const double radius = p_.convex_radius, rho = std::hypot(q.x(), q.y() + radius);
  return Eigen::Vector2d((std::atan2(q.x(), q.y() + radius) - theta0_) / dtheta_, (rho - radius) / probe_.pixel_size - 0.5);
}

bool BmodeSimulator::shows(const Eigen::Vector2d& q) const {
  if (!probe_.contains(q)) return false;
  if (!scan_converted()) return true;
  const Eigen::Vector2d uv = beam_coordinates(q);
  return bilinear_at<GridSample>(uv.x(), uv.y(), rows_, cols_).index >= 0;
}

bool BmodeSimulator::section_in_view(const servo::Section& section) const {
  for (const servo::Contour& contour : section)
    for (const Eigen::Vector2d& q : contour.points)
      if (!shows(q)) return false;
  return true;
}

Eigen::Vector2d BmodeSimulator::grid_point(int r, int c) const {
  const double h = probe_.pixel_size;
  if (steered_) {
    const double along = (r + 0.5) * h;
    return Eigen::Vector2d(x_first_ + c * beam_pitch_ + along * std::sin(steer_), along * std::cos(steer_));
  }
  if (!convex_) return Eigen::Vector2d(-0.5 * probe_.width + (c + 0.5) * h, (r + 0.5) * h);
  const double theta = theta0_ + c * dtheta_, rho = p_.convex_radius + (r + 0.5) * h;
  return Eigen::Vector2d(rho * std::sin(theta), rho * std::cos(theta) - p_.convex_radius);
}

void BmodeSimulator::render_unnormalised(const BmodeCuts& cuts, const Eigen::Isometry3d& X_OS,
                                         std::uint64_t frame, bool with_noise, BmodeFrame& out,
                                         Plane* grid_envelope) const {
  if (static_cast<int>(cuts.object.size()) != p_.elevation_cuts)
    throw std::invalid_argument("BmodeSimulator::render: expected " + std::to_string(p_.elevation_cuts) +
                                " elevational cuts, got " + std::to_string(cuts.object.size()));
  if (!cuts.structures.empty() && cuts.structures.size() != p_.structures.size())
    throw std::invalid_argument("BmodeSimulator::render: expected the cuts of " + std::to_string(p_.structures.size()) +
                                " structures, got " + std::to_string(cuts.structures.size()));
  for (const std::vector<servo::Section>& structure : cuts.structures)
    if (static_cast<int>(structure.size()) != p_.elevation_cuts)
      throw std::invalid_argument("BmodeSimulator::render: expected " + std::to_string(p_.elevation_cuts) +
                                  " elevational cuts of each structure, got " + std::to_string(structure.size()));
  FrameBuffers w;
  auto t0 = Clock::now();
  cover_cuts(cuts, w);
  out.time_labels_s = seconds_since(t0);
  t0 = Clock::now();
  add_speckle(X_OS, w);
  out.time_speckle_s = seconds_since(t0);
  t0 = Clock::now();
  add_specular_boundaries(cuts, w);
  attenuate(w);
  convolve_psf(w);
  out.time_convolution_s = seconds_since(t0);
  t0 = Clock::now();
  detect_and_compress(frame, with_noise, w, out, grid_envelope);
  out.time_compression_s = seconds_since(t0);
}

std::array<float, 2> BmodeSimulator::echogenicities() const {
  return {static_cast<float>(p_.medium.echogenicity), static_cast<float>(p_.object.echogenicity)};
}

void BmodeSimulator::grid_coverage(const servo::Section& section, Plane& cover, std::vector<int>& span_begin,
                                   std::vector<int>& span_end) const {
  const double h = probe_.pixel_size;
  const double x0 = -0.5 * probe_.width;
  const int rows = rows_, cols = cols_;
  Plane image_cover;
  std::vector<int> image_begin, image_end;
  coverage(section, image_rows_, image_cols_, h, x0, kCoverageLines, true, image_cover, image_begin, image_end);
  cover.setZero(rows, cols);
  span_begin.assign(rows, cols), span_end.assign(rows, 0);
  // Only the grid rows and beams that can reach the covered pixels' bounding box (one pixel
  // wider): theta is extreme at its corners, rho at its corners or nearest the axis.
  int r_lo = image_rows_, r_hi = -1, c_lo = image_cols_, c_hi = -1;
  for (int r = 0; r < image_rows_; ++r)
    if (image_begin[r] < image_end[r])
      r_lo = std::min(r_lo, r), r_hi = r, c_lo = std::min(c_lo, image_begin[r]), c_hi = std::max(c_hi, image_end[r]);
  // An empty cut leaves the grid uncovered (no rows: an empty loop below).
  const bool empty = r_hi < 0;
  if (empty) r_lo = r_hi = c_lo = c_hi = 0;
  const double bx0 = x0 + (c_lo - 1) * h, bx1 = x0 + (c_hi + 1) * h, by0 = (r_lo - 1) * h, by1 = (r_hi + 2) * h;
  double u_lo = 1e9, u_hi = -1e9, v_hi = -1e9;
  for (double bx : {bx0, bx1})
    for (double by : {by0, by1}) {
      const Eigen::Vector2d uv = beam_coordinates(Eigen::Vector2d(bx, by));
      u_lo = std::min(u_lo, uv.x()), u_hi = std::max(u_hi, uv.x()), v_hi = std::max(v_hi, uv.y());
    }
  const double v_lo = beam_coordinates(Eigen::Vector2d(std::clamp(0.0, bx0, bx1), by0)).y();
  const int g_r0 = std::max(0, static_cast<int>(std::floor(v_lo)) - 1),
            g_r1 = empty ? -1 : std::min(rows - 1, static_cast<int>(std::ceil(v_hi)) + 1);
  const int g_b0 = std::max(0, static_cast<int>(std::floor(u_lo)) - 1),
            g_b1 = std::min(cols - 1, static_cast<int>(std::ceil(u_hi)) + 1);
  for (int r = g_r0; r <= g_r1; ++r) {
    float* row = &cover(r, 0);
    for (int b = g_b0; b <= g_b1; ++b) {
      const GridSample& g = grid_sample_[static_cast<size_t>(r) * cols + b];
      if (g.index < 0) continue;
      const float f = interpolate(image_cover.data(), image_cols_, g);
      if (f <= 0) continue;
      row[b] = f;
      span_begin[r] = std::min(span_begin[r], b);
      span_end[r] = b + 1;
    }
  }
}

void BmodeSimulator::cover_cuts(const BmodeCuts& cuts, FrameBuffers& w) const {
  const double h = probe_.pixel_size;
  const double x0 = -0.5 * probe_.width;
  const int rows = rows_, cols = cols_;
  // Each cut's tissue coverage and its rows' spans of covered pixels (in an anechoic medium, the
  // object's and the structures' chords); labels of the centre cut for the attenuation.
  const std::array<float, 2> echo = echogenicities();
  const size_t n = cuts.object.size(), structures = cuts.structures.size();
  std::vector<Plane>& covers = w.covers;
  std::vector<std::vector<int>>& span_begin = w.span_begin;
  std::vector<std::vector<int>>& span_end = w.span_end;
  covers.resize(n), span_begin.resize(n), span_end.resize(n);
  w.structure_covers.assign(structures, std::vector<Plane>(n));
  std::vector<int> begin, end;
  for (size_t c = 0; c < n; ++c) {
    if (!scan_converted()) {
      // Read only within the spans, unless the medium echoes too (then every row, whole); with
      // structures the spans widen to theirs, so the object's coverage is cleared everywhere.
      coverage(cuts.object[c], rows, cols, h, x0, kCoverageLines, echo[0] != 0 || structures > 0, covers[c],
               span_begin[c], span_end[c]);
    } else {
      grid_coverage(cuts.object[c], covers[c], span_begin[c], span_end[c]);
    }
    for (size_t s = 0; s < structures; ++s) {
      Plane& cover = w.structure_covers[s][c];
      if (!scan_converted()) coverage(cuts.structures[s][c], rows, cols, h, x0, kCoverageLines, true, cover, begin, end);
      else grid_coverage(cuts.structures[s][c], cover, begin, end);
      for (int r = 0; r < rows; ++r)
        if (begin[r] < end[r])
          span_begin[c][r] = std::min(span_begin[c][r], begin[r]), span_end[c][r] = std::max(span_end[c][r], end[r]);
    }
    if (echo[0] != 0) span_begin[c].assign(rows, 0), span_end[c].assign(rows, cols);
  }
  const size_t centre = n / 2;
  if (!scan_converted()) {
    w.centre_labels = rasterize(cuts.object[centre], probe_);
    for (size_t s = 0; s < structures; ++s) {
      const servo::BinaryImage inside = rasterize(cuts.structures[s][centre], probe_);
      w.centre_labels.pixels = (inside.pixels != 0).select(static_cast<std::uint8_t>(2 + s), w.centre_labels.pixels);
    }
  } else {
    w.centre_labels.pixels = (covers[centre] >= 0.5f).cast<std::uint8_t>();
    for (size_t s = 0; s < structures; ++s)
      w.centre_labels.pixels =
          (w.structure_covers[s][centre] >= 0.5f).select(static_cast<std::uint8_t>(2 + s), w.centre_labels.pixels);
  }
}

USVS_SPECKLE_CLONES void BmodeSimulator::add_speckle(const Eigen::Isometry3d& X_OS, FrameBuffers& w) const {
  const double h = probe_.pixel_size;
  const double x0 = -0.5 * probe_.width;
  const int rows = rows_, cols = cols_;
  w.re.resize(rows, cols), w.im.resize(rows, cols);
  w.live.assign(rows, 0);
  const Eigen::Matrix3f R = X_OS.linear().cast<float>();
  const float inv_s = static_cast<float>(1 / p_.scatterer_spacing);
  const Eigen::Vector3f step = R.col(0) * static_cast<float>(h) * inv_s;
  // Rows holding any echo (tissue or boundary, `live`): the PSF of the others is zero and is skipped.
  // Speckle amplitude of a pixel of coverage f: the two tissues' intensities mix linearly.
  const std::array<float, 2> echo = echogenicities();
  const float e0 = echo[0] * echo[0], e1 = echo[1] * echo[1];
  // Per row of a cut: its pixels' speckle amplitude, and the pixels that echo, in order (the
  // same for every elevation of the cut; a pixel's sums still take the elevations in order).
  std::vector<float> amplitude(cols);
  std::vector<int> echoing(cols);
  constexpr int kBatch = ScattererField::kBatch;
  float px[kBatch], py[kBatch], pz[kBatch], fr[kBatch], fi[kBatch];
  for (size_t c = 0; c < w.covers.size(); ++c) {
    for (int r = 0; r < rows; ++r) {
      const int begin = w.span_begin[c][r], end = w.span_end[c][r];
      if (begin >= end) continue;
      const float* frow = &w.covers[c](r, 0);
      for (int col = begin; col < end; ++col) {
        const float f = frow[col];
        amplitude[col] = f >= 1.f ? echo[1] : f <= 0.f ? echo[0] : std::sqrt(f * e1 + (1 - f) * e0);
      }
      // A structure's tissue over what lies under it (painted in order; intensities mix linearly).
      for (size_t s = 0; s < w.structure_covers.size(); ++s) {
        const float* grow = &w.structure_covers[s][c](r, 0);
        const float es = static_cast<float>(p_.structures[s].echogenicity);
        for (int col = begin; col < end; ++col) {
          const float g = grow[col];
          if (g > 0.f) amplitude[col] = g >= 1.f ? es : std::sqrt(g * es * es + (1 - g) * amplitude[col] * amplitude[col]);
        }
      }
      int echoes = 0;
      for (int col = begin; col < end; ++col) echoing[echoes] = col, echoes += amplitude[col] != 0;
      w.make_live(r);
      float* rr = &w.re(r, 0);
      float* ri = &w.im(r, 0);
      // Along a linear array's grid row the samples lie on a line; along a convex or steered one
      // they follow an arc or a sheared line, each point from the grid's table.
      const float* gx = scan_converted() ? &grid_x_[static_cast<size_t>(r) * cols] : nullptr;
      const float* gy = scan_converted() ? &grid_y_[static_cast<size_t>(r) * cols] : nullptr;
      const float* cr = steered_ ? &ramp_re_[static_cast<size_t>(r) * cols] : nullptr;
      const float* ci = steered_ ? &ramp_im_[static_cast<size_t>(r) * cols] : nullptr;
      const Eigen::Vector3f ex = R.col(0) * inv_s, ey = R.col(1) * inv_s;
      const float* row_weights = &row_sample_weight_[(static_cast<size_t>(r) * w.covers.size() + c) * sample_z_[c].size()];
      for (size_t s = 0; s < sample_z_[c].size(); ++s) {
        const float weight = row_weights[s];
        // In lattice units: the row's first pixel (linear), or the plane's origin (the grid's table).
        const Eigen::Vector3d p_S = gx ? Eigen::Vector3d(0, 0, sample_z_[c][s])
                                       : Eigen::Vector3d(x0 + 0.5 * h, (r + 0.5) * h, sample_z_[c][s]);
        const Eigen::Vector3f origin = (X_OS * p_S).cast<float>() * inv_s;
        // The echoing pixels a batch at a time: their points, the field at all of them, the sums.
        for (int first = 0; first < echoes; first += kBatch) {
          const int count = std::min(kBatch, echoes - first);
          const int* batch = &echoing[first];
          if (!gx) {
            for (int t = 0; t < count; ++t) {
              const float along = static_cast<float>(batch[t]);
              px[t] = origin.x() + along * step.x(), py[t] = origin.y() + along * step.y(), pz[t] = origin.z() + along * step.z();
            }
          } else {
            for (int t = 0; t < count; ++t) {
              const float a = gx[batch[t]], b = gy[batch[t]];
              px[t] = origin.x() + a * ex.x() + b * ey.x(), py[t] = origin.y() + a * ex.y() + b * ey.y();
              pz[t] = origin.z() + a * ex.z() + b * ey.z();
            }
          }
          scatterers_.sample(px, py, pz, count, fr, fi);
          if (cr) {
            for (int t = 0; t < count; ++t) {
              const float a = fr[t], b = fi[t];
              fr[t] = a * cr[batch[t]] - b * ci[batch[t]], fi[t] = a * ci[batch[t]] + b * cr[batch[t]];
            }
          }
          for (int t = 0; t < count; ++t) {
            const int at = batch[t];
            rr[at] += weight * amplitude[at] * fr[t];
            ri[at] += weight * amplitude[at] * fi[t];
          }
        }
      }
    }
  }
}

void BmodeSimulator::add_specular_boundaries(const BmodeCuts& cuts, FrameBuffers& w) const {
  if (p_.boundary_echo > 0) add_layer_boundaries(cuts.object, boundary_gain_.data(), w, w.re);
  // The structures' lines in a plane of their own: attenuate() gives each the gain of the beam
  // as it reaches its boundary, before the boundary's own transmission (a rib's bright front
  // face is not dimmed by its passing into the bone).
  if (cuts.structures.empty() || p_.reflection_echo <= 0) return;
  w.structure_lines.setZero(rows_, cols_);
  for (size_t s = 0; s < cuts.structures.size(); ++s)
    add_layer_boundaries(cuts.structures[s], structure_boundary_gain_[s].data(), w, w.structure_lines);
}

void BmodeSimulator::add_layer_boundaries(const std::vector<servo::Section>& cuts, const float* gain, FrameBuffers& w,
                                          Plane& target) const {
  const double h = probe_.pixel_size;
  const double x0 = -0.5 * probe_.width;
  const int rows = rows_, cols = cols_;
  const double ds_max = 0.5 * h;
  for (size_t c = 0; c < cuts.size(); ++c) {
    for (const servo::Contour& contour : cuts[c]) {
      const size_t n = contour.points.size();
      for (size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d& a = contour.points[k];
        const Eigen::Vector2d& b = contour.points[k + 1 == n ? 0 : k + 1];
        const Eigen::Vector3d& normal = contour.normals[k];
        const double norm = normal.norm();
        if (!(norm > 0)) continue;
        const double length = (b - a).norm();
        const int steps = std::max(1, static_cast<int>(std::ceil(length / ds_max)));
        // Linear: every beam runs along +y (steered: along (sin, cos) of the tilt), one lobe per
        // segment (a convex array's, per sample below).
        const double cos_beam = steered_ ? std::abs(normal.x() * std::sin(steer_) + normal.y() * std::cos(steer_)) / norm
                                         : std::abs(normal.y()) / norm;
        const double lobe = convex_ ? 1.0 : std::pow(cos_beam, p_.specular_exponent);
        if (lobe < 1e-4) continue;
        for (int i = 0; i < steps; ++i) {
          // Shared bilinearly between the four nearest pixel centres (grid samples): the line's
          // centroid is the boundary's, not its pixel's centre.
          const Eigen::Vector2d q = a + (i + 0.5) / steps * (b - a);
          double u = (q.x() - x0) / h - 0.5, v = q.y() / h - 0.5;
          double weight = lobe * cut_weight(static_cast<int>(std::lround(v)), c) * (length / steps) / h;
          if (convex_) {
            // The beam through q, from the centre of curvature: its angle, depth and direction.
            const Eigen::Vector2d from_apex(q.x(), q.y() + p_.convex_radius);
            const double rho = from_apex.norm();
            const double cos_beam = std::abs(normal.x() * from_apex.x() + normal.y() * from_apex.y()) / (norm * rho);
            const double lobe_beam = std::pow(cos_beam, p_.specular_exponent);
            if (lobe_beam < 1e-4) continue;
            const Eigen::Vector2d uv = beam_coordinates(q);
            u = uv.x(), v = uv.y();
            // Per grid sample across the beams, rho dtheta apart.
            weight = lobe_beam * cut_weight(static_cast<int>(std::lround(v)), c) * (length / steps) / (rho * dtheta_);
          } else if (steered_) {
            // Its place on the sheared grid, whose cells (h / cos along the face, h along the
            // beam) have the pixels' area h^2; its cut weights are its grid row's.
            const Eigen::Vector2d uv = beam_coordinates(q);
            u = uv.x(), v = uv.y();
            weight = lobe * cut_weight(static_cast<int>(std::lround(v)), c) * (length / steps) / h;
          }
          const int c0 = static_cast<int>(std::floor(u)), r0 = static_cast<int>(std::floor(v));
          const double fu = u - c0, fv = v - r0;
          for (int dr = 0; dr < 2; ++dr)
            for (int dc = 0; dc < 2; ++dc) {
              const int row = r0 + dr, col = c0 + dc;
              if (row < 0 || row >= rows || col < 0 || col >= cols) continue;
              const double share = (dr ? fv : 1 - fv) * (dc ? fu : 1 - fu);
              w.make_live(row);
              target(row, col) += static_cast<float>(weight * share) * gain[row];
            }
        }
      }
    }
  }
}

void BmodeSimulator::attenuate(FrameBuffers& w) const {
  const double h = probe_.pixel_size;
  const int rows = rows_, cols = cols_;
  const auto& lab = w.centre_labels.pixels;
  const double f0 = p_.centre_frequency_hz;
  // Per label (0 the medium, 1 the object, 2 + s structure s): the two-way loss through a pixel,
  // and between two labels the two-way amplitude transmission of their boundary, 1 - Gamma^2.
  std::vector<const TissueProperties*> tissues{&p_.medium, &p_.object};
  for (const TissueProperties& t : p_.structures) tissues.push_back(&t);
  const size_t labels = tissues.size();
  std::vector<float> loss(labels), half_loss(labels), transmission(labels * labels, 1.f);
  for (size_t a = 0; a < labels; ++a) {
    loss[a] = static_cast<float>(std::exp(-2 * nepers_per_metre(tissues[a]->attenuation_db_cm_mhz, f0) * h));
    // A pixel's own echo travelled through half of it each way.
    half_loss[a] = std::sqrt(loss[a]);
    for (size_t b = 0; b < labels; ++b) {
      const double gamma = reflection_coefficient(*tissues[a], *tissues[b]);
      if (a != b) transmission[a * labels + b] = static_cast<float>(1 - gamma * gamma);
    }
  }
  // Along each beam (a grid column), row by row: a boundary crossed into the row, the row's echoes,
  // the loss through the row. The structures' specular lines take the gain that reaches their
  // row before its crossing (a rib's front face is not dimmed by its own transmission).
  const bool lines = w.structure_lines.rows() == rows;
  std::vector<float> gain(cols, 1.f), before(lines ? cols : 0);
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* lrow = &lab(r, 0);
    const float g_tgc = tgc_gain_[r];
    float* rr = &w.re(r, 0);
    float* ri = &w.im(r, 0);
    if (lines) std::copy(gain.begin(), gain.end(), before.begin());
    if (r > 0) {
      const std::uint8_t* above = &lab(r - 1, 0);
      for (int col = 0; col < cols; ++col) gain[col] *= transmission[above[col] * labels + lrow[col]];
    }
    if (w.live[r]) {
      for (int col = 0; col < cols; ++col) {
        const float g = gain[col] * half_loss[lrow[col]] * g_tgc;
        rr[col] *= g;
        ri[col] *= g;
      }
      if (lines) {
        const float* line = &w.structure_lines(r, 0);
        for (int col = 0; col < cols; ++col) rr[col] += line[col] * before[col] * g_tgc;
      }
    }
    for (int col = 0; col < cols; ++col) gain[col] *= loss[lrow[col]];
  }
}

void BmodeSimulator::convolve_psf(FrameBuffers& w) const {
  const int rows = rows_, cols = cols_;
  // Lateral (per-row kernel) then axial, 1-D convolutions with zero padding. Each output row is
  // cleared just before it is summed (and only the live rows of the lateral pass, the axial pass
  // reading no other).
  Plane& lre = w.lateral_re;
  Plane& lim = w.lateral_im;
  lre.resize(rows, cols), lim.resize(rows, cols);
  for (int r = 0; r < rows; ++r) {
    if (!w.live[r]) continue;
    const Kernel& k = lateral_[lateral_of_row_[r]];
    const float* sr = &w.re(r, 0);
    const float* si = &w.im(r, 0);
    float* dr = &lre(r, 0);
    float* di = &lim(r, 0);
    std::fill(dr, dr + cols, 0.f), std::fill(di, di + cols, 0.f);
    for (int t = -k.radius; t <= k.radius; ++t) {
      const float tap = k.taps[t + k.radius];
      const int begin = std::max(0, -t), end = std::min(cols, cols - t);
      for (int col = begin; col < end; ++col) dr[col] += tap * sr[col + t], di[col] += tap * si[col + t];
    }
  }
  // The axial pass back into re and im (every row: the blur reaches rows without an echo).
  for (int r = 0; r < rows; ++r) {
    float* dr = &w.re(r, 0);
    float* di = &w.im(r, 0);
    std::fill(dr, dr + cols, 0.f), std::fill(di, di + cols, 0.f);
    for (int t = -axial_.radius; t <= axial_.radius; ++t) {
      const int src = r + t;
      if (src < 0 || src >= rows || !w.live[src]) continue;
      const float tap = axial_.taps[t + axial_.radius];
      const float* sr = &lre(src, 0);
      const float* si = &lim(src, 0);
      for (int col = 0; col < cols; ++col) dr[col] += tap * sr[col], di[col] += tap * si[col];
    }
  }
}

void BmodeSimulator::detect_and_compress(std::uint64_t frame, bool with_noise, const FrameBuffers& w, BmodeFrame& out,
                                         Plane* grid_envelope) const {
  const double h = probe_.pixel_size;
  const double x0 = -0.5 * probe_.width;
  const int rows = rows_, cols = cols_;
  out.image.pixel_size = h;
  out.image.x0 = x0;
  out.image.y0 = 0;
  const float noise = with_noise ? static_cast<float>(p_.noise_floor) : 0.f;
  const LogCompression grey(p_);
  std::uint32_t noise_offset = static_cast<std::uint32_t>((frame + 1) * 0x9e3779b97f4a7c15ull >> 40);
  // The unsteered linear array's grid is the image: detected and compressed in one pass.
  Plane beam_envelope;
  Plane& env_grid = scan_converted() ? beam_envelope : out.envelope;
  env_grid.resize(rows, cols);
  if (!scan_converted()) out.image.pixels.resize(rows, cols);
  std::vector<float> power(cols);
  for (int r = 0; r < rows; ++r) {
    const float* sr = &w.re(r, 0);
    const float* si = &w.im(r, 0);
    const float scale = row_scale_[r];
    // A receiver's noise enters before the TGC, which amplifies it with depth.
    const float row_noise = p_.noise_before_tgc ? noise * tgc_gain_[r] : noise;
    float* env = &env_grid(r, 0);
    // The row's noise draws: consecutive table entries from `first`, in two runs when they wrap.
    const std::uint32_t first = ((noise_offset + static_cast<std::uint32_t>(r) * kNoiseRowStride) * kInverseNoiseColumnStride) & kNoiseMask;
    for (int col = 0; col < cols;) {
      const std::uint32_t at = (first + static_cast<std::uint32_t>(col)) & kNoiseMask;
      const int run = std::min(cols - col, static_cast<int>(kNoiseMask + 1 - at));
      const float* nr = &noise_re_[at];
      const float* ni = &noise_im_[at];
      float* pw = &power[col];
      float* e = &env[col];
      const float* ar = sr + col;
      const float* ai = si + col;
      for (int t = 0; t < run; ++t) {
        const float zr = scale * ar[t] + row_noise * nr[t];
        const float zi = scale * ai[t] + row_noise * ni[t];
        pw[t] = zr * zr + zi * zi;
        e[t] = std::sqrt(pw[t]);
      }
      col += run;
    }
    if (!scan_converted()) {
      std::uint8_t* pix = &out.image.pixels(r, 0);
      for (int col = 0; col < cols; ++col) pix[col] = grey(power[col]);
    }
  }
  if (grid_envelope) *grid_envelope = env_grid;
  if (scan_converted()) {
    // Scan conversion: each pixel the bilinear envelope of its four grid neighbours; outside the
    // sector (a steered grid's parallelogram), black.
    out.envelope.setZero(image_rows_, image_cols_);
    out.image.pixels.setZero(image_rows_, image_cols_);
    const float* src = beam_envelope.data();
    for (int r = 0; r < image_rows_; ++r)
      for (int c = 0; c < image_cols_; ++c) {
        const GridSample& g = image_sample_[static_cast<size_t>(r) * image_cols_ + c];
        if (g.index < 0) continue;
        const float e = interpolate(src, cols, g);
        out.envelope(r, c) = e;
        out.image.pixels(r, c) = grey(e * e);
      }
  }
}

}  // namespace usvs::sim
