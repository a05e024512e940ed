// A B-mode ultrasound image of the probe's plane, from the geometry: the convolution model of
// speckle (Bamber & Dickinson 1980; Gao et al. 2009, "COLE"), with the tissue labels, surface
// normals and elevational cuts the mesh slicer gives. Pure CPU, seeded, deterministic.
//
//   tissue map   each of `elevation_cuts` parallel cuts (probe z = z_c across the slice
//                thickness) is rasterised into the object's coverage of each pixel (4 scanlines a
//                row, exact along them: the boundary is not moved to the pixel centres'
//                staircase); every pixel of cut c collects w(z) * echogenicity * f(p_O) (the
//                echogenicity of a partly covered pixel mixing the two tissues' intensities) over
//                `speckle_samples_per_cut`
//                elevations z in the cut, f a complex Gaussian scatterer field fixed in the
//                object frame (value noise on a hashed lattice of spacing `scatterer_spacing`,
//                trilinearly interpolated: a small probe motion moves the speckle coherently, an
//                out-of-plane one decorrelates it over the elevational beam);
//   boundary     each contour segment of each cut is a specular reflector (deposited between the
//                four nearest samples of the grid below) of peak envelope
//                `boundary_echo` * |cos theta|^specular_exponent, theta between the beam and
//                the 3-D surface normal (Burger et al. 2013, IEEE TMI 32(3), eq. 5-6);
//   attenuation  along each beam (a grid column) exp(-2 alpha f0 y) in the labels it crosses,
//                times the time-gain compensation exp(+2 alpha_tgc f0 y), times the two-way
//                transmission (1 - Gamma^2) at each boundary crossed (acoustic shadowing behind
//                strong reflectors; Gamma from the acoustic impedances);
//   PSF          separable Gaussian pulse-echo point spread function (Jensen, Field II
//                conventions: -6 dB widths): axial FWHM 0.883 c / (2 B), B = fractional
//                bandwidth * f0; lateral FWHM lambda * F(y), F(y) = max(y / aperture, min_f_number)
//                (dynamic receive focusing with a fixed aperture): lateral then axial 1-D
//                convolutions of the complex (I/Q) tissue map;
//   display      envelope |I + jQ| (plus a per-frame electronic noise floor), normalised so that
//                echogenicity 1 has unit RMS envelope, log-compressed over `dynamic_range_db` to
//                8 bits with `max_db` mapped to 255.
//   array        linear (parallel beams down the image's columns) or convex: beams fanning out
//                from a centre of curvature `convex_radius` behind the face over `sector_deg`
//                (an abdominal C5-2: ~50-60 mm, 60-70 deg). A convex image is acquired on its beam
//                grid (one column per beam, one row per sample along it, so the attenuation runs
//                along the beam, the lateral PSF across it and the specular lobe uses the beam's
//                own direction), then scan-converted (bilinear, as scanners do) to the probe's
//                pixel grid, black outside the sector.
//   steering     a linear array's beams tilted by `steering_deg` (towards +x): acquired on the
//                sheared beam grid (beams one pixel apart across them, samples one pixel apart
//                along them) and scan-converted like the convex grid; the echo of each scatterer
//                takes the two-way carrier phase exp(-j 2 k (d - d0).q) of the beam direction d
//                against the unsteered d0, which is what decorrelates the speckle between angles.
//                That phase's spatial frequency, 2 sin(theta) / lambda, must lie within the
//                scatterer lattice's band and be sampled along the grid's rows: |steering| <=
//                min(asin(lambda / 4 scatterer_spacing), atan(lambda / 4 pixel)), 12.7 deg at the
//                defaults (validate()). Approximation: the PSF's lateral axis stays the grid rows'
//                (horizontal), not square to the tilted beam, so boundaries square to a steered
//                beam blur a little more than they should (sigma^2 + (sigma_lateral sin theta)^2).
//   compounding  `compound_angles` (odd) frames steered evenly over +-compound_max_deg about
//                steering_deg, each detected on its own, averaged in intensity where they cover
//                the pixel (spatial compound imaging: Jespersen, Wilhjelm & Sillesen 1998,
//                Ultrason. Imaging 20(2); Entrekin et al. 2001, "SonoCT", Medicamundi 45(1):
//                3-9 lines of sight within +-20 deg). Speckle of N independent looks has its
//                intensity contrast down by sqrt(N); specular boundaries are seen at N angles.
// The parameters, their units and defaults: bmode_parameters.h.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "servo/gray_image.h"
#include "servo/section.h"
#include "sim/imaging/bmode_parameters.h"
#include "sim/imaging/imager.h"
#include "sim/imaging/scatterer_field.h"

namespace usvs::sim {

// One simulated frame: the linear envelope (before compression, unit speckle RMS) and the 8-bit
// image, on the probe's pixel grid (the BinaryImage's).
struct BmodeFrame {
  Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> envelope;
  servo::GrayImage image;
  // Wall time of the stages [s]: labels (rasterising the cuts), speckle (scatterer field),
  // convolution (boundaries, attenuation, PSF), compression (envelope, noise, log, 8 bits).
  double time_labels_s = 0, time_speckle_s = 0, time_convolution_s = 0, time_compression_s = 0;
};

// The sections of one frame's elevational cuts (BmodeSimulator::cut_offsets()): the object's, and
// each structure's (BmodeParameters::structures, in order; none, or one list per structure).
struct BmodeCuts {
  std::vector<servo::Section> object;
  std::vector<std::vector<servo::Section>> structures;
};

// Read-only after construction (render() is const and may serve several threads). A B-mode
// episode builds its own (bench/loop/bmode_sensing.h), whose calibration renders one frame per angle.
class BmodeSimulator {
 public:
  using Plane = Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // row-major, as images
  BmodeSimulator(const BmodeParameters& parameters, const ProbeGeometry& probe, std::uint64_t seed);

  // The image-plane point of beam-grid sample (row r, beam c) [m]: the pixel centre for an
  // unsteered linear array; otherwise the point (r + 1/2) h along beam c from the face (a
  // compounding simulator's: its centre frame's).
  Eigen::Vector2d grid_point(int r, int c) const;
  // The beam grid's size (a linear array's is the image's).
  int grid_rows() const { return rows_; }
  int grid_beams() const { return cols_; }

  // Whether the image shows the image-plane point q [m]: inside the probe's rectangle and the
  // beam grid's reach (a convex sector; a steered frame's parallelogram; a compound's centre
  // frame decides). Outside, the image is black whatever the tissue.
  bool shows(const Eigen::Vector2d& q) const;
  // Every contour point of the section shown (the field-of-view check of a B-mode scene).
  bool section_in_view(const servo::Section& section) const;

  // Probe-frame z of the label cuts [m], symmetric about the image plane, elevation_extent x the
  // widest slice thickness in view (with a focus, at the image's top or bottom) / N apart.
  const std::vector<double>& cut_offsets() const { return cut_z_; }

  // `cuts[c]` is the section of the plane z = cut_offsets()[c] (X_OS * translation(0, 0, z_c)),
  // in that plane's coordinates (x, y as the image's; normals in the probe frame). X_OS places
  // the scatterer field; `frame` draws the electronic noise (one frame to the next differs).
  BmodeFrame render(const std::vector<servo::Section>& cuts, const Eigen::Isometry3d& X_OS, std::uint64_t frame) const;
  // The same with the structures' cuts beside the object's.
  BmodeFrame render(const BmodeCuts& cuts, const Eigen::Isometry3d& X_OS, std::uint64_t frame) const;

  // The PSF's -6 dB widths at depth y [m] (the free functions below, for this simulator's parameters).
  double axial_fwhm() const;
  double lateral_fwhm(double depth) const;
  const BmodeParameters& parameters() const { return p_; }
  const ProbeGeometry& probe() const { return probe_; }

 private:
  struct Kernel {
    int radius = 0;
    std::vector<float> taps;  // 2 radius + 1, unit L2 norm
    float sum = 0;            // sum of the taps (a line's gain)
  };
  static Kernel gaussian_kernel(double fwhm_pixels);
  // The public constructor's work, with the generator that draws the scatterers' table and then
  // the electronic noise's, in that order.
  BmodeSimulator(const BmodeParameters& parameters, const ProbeGeometry& probe, std::uint64_t seed,
                 std::mt19937_64&& rng);
  // One frame on the beam grid, without compounding: the stages below in order, each timed into
  // `out`. `grid_envelope`: when not null, the beam grid's envelope before scan conversion (the
  // calibration's).
  void render_unnormalised(const BmodeCuts& cuts, const Eigen::Isometry3d& X_OS,
                           std::uint64_t frame, bool with_noise, BmodeFrame& out, Plane* grid_envelope = nullptr) const;
  // A frame's working planes on the beam grid, handed from stage to stage.
  struct FrameBuffers {
    std::vector<Plane> covers;                           // per cut: each sample's tissue coverage in [0, 1]
    std::vector<std::vector<Plane>> structure_covers;    // per structure and cut: its coverage (the whole grid)
    std::vector<std::vector<int>> span_begin, span_end;  // per cut and row: the samples to read
    // The centre cut's labels (attenuation, shadowing): 0 the medium, 1 the object, 2 + s structure s.
    servo::BinaryImage centre_labels;
    Plane re, im;                                        // the echo signal (complex baseband)
    // The PSF's lateral pass. Kept to the frame's end with the others: freed between the stages,
    // the heap hands its pages back and the next stage faults them in again (~3 % of a frame).
    Plane lateral_re, lateral_im;
    Plane structure_lines;                               // the structures' specular lines (empty: none)
    std::vector<std::uint8_t> live;                      // per row: holds an echo (the others are never read)
    // Clears row r of re and im when it first gets an echo. Inline: the boundary stage calls it
    // for every deposit, and as a call it spilled that loop's registers (~40 us a frame).
    void make_live(int r) {
      if (live[r]) return;
      std::fill(&re(r, 0), &re(r, 0) + re.cols(), 0.f), std::fill(&im(r, 0), &im(r, 0) + im.cols(), 0.f);
      live[r] = 1;
    }
  };
  // The stages. Labels: each cut's coverage (4 exact scanlines a pixel row), scan-converted onto
  // a convex or steered grid, and the centre cut's binary labels.
  void cover_cuts(const BmodeCuts& cuts, FrameBuffers& w) const;
  // One section's coverage of a scan-converted beam grid (the image grid's exact coverage sampled
  // bilinearly) and its rows' spans.
  void grid_coverage(const servo::Section& section, Plane& cover, std::vector<int>& begin, std::vector<int>& end) const;
  // Speckle: echogenicity x elevational beam weight x the scatterer field, summed over each cut's
  // elevations (allocates re, im and live).
  void add_speckle(const Eigen::Isometry3d& X_OS, FrameBuffers& w) const;
  // The specular boundaries' coherent line echoes, |cos|^specular_exponent of the incidence.
  // The object's echo boundary_echo; a structure's reflection_echo |Gamma| against the medium.
  void add_specular_boundaries(const BmodeCuts& cuts, FrameBuffers& w) const;
  // One layer's boundaries (its cuts) into `target`, each sample's deposit scaled by gain[row].
  void add_layer_boundaries(const std::vector<servo::Section>& cuts, const float* gain, FrameBuffers& w, Plane& target) const;
  // Attenuation, shadowing at the boundaries (1 - Gamma^2) and TGC along each beam.
  void attenuate(FrameBuffers& w) const;
  // The PSF: lateral (a kernel per depth) then axial, leaving the result in re and im.
  void convolve_psf(FrameBuffers& w) const;
  // Envelope, electronic noise, log compression to 8 bits; a convex or steered grid scan-converted.
  void detect_and_compress(std::uint64_t frame, bool with_noise, const FrameBuffers& w, BmodeFrame& out,
                           Plane* grid_envelope) const;
  // The medium's [0] and the object's [1] echogenicity.
  std::array<float, 2> echogenicities() const;
  // A bilinear sample of another grid: the index of its top-left neighbour and the two fractions
  // to the next column and row (index -1: outside that grid).
  struct GridSample {
    std::int32_t index = -1;
    float fu = 0, fv = 0;
  };

  BmodeParameters p_;
  ProbeGeometry probe_;
  int rows_ = 0, cols_ = 0;              // the beam grid (a linear array's: the image)
  int image_rows_ = 0, image_cols_ = 0;  // the probe's pixel grid
  bool convex_ = false;
  bool steered_ = false;                 // a linear array's beams tilted (steering_deg != 0)
  double theta0_ = 0, dtheta_ = 0;       // convex: first beam's angle from +y, and the beam spacing [rad]
  double steer_ = 0, beam_pitch_ = 0, x_first_ = 0;  // steered: tilt [rad], beam spacing along the face and first beam's x [m]
  // Convex or steered: the beam grid is not the image's, and is scan-converted to it.
  bool scan_converted() const { return convex_ || steered_; }
  std::vector<float> grid_x_, grid_y_;   // scan-converted: each grid sample's image-plane point
  std::vector<GridSample> grid_sample_;  // scan-converted: where each grid sample falls on the image grid
  std::vector<GridSample> image_sample_; // scan-converted: where each image pixel falls on the beam grid (scan conversion)
  std::vector<float> ramp_re_, ramp_im_; // steered: each grid sample's carrier phase against the unsteered beam
  // Scan-converted: the beam-grid coordinates of an image-plane point (u: beam, v: sample along
  // it; integers at the grid's samples).
  Eigen::Vector2d beam_coordinates(const Eigen::Vector2d& q) const;
  // Compounding: the other steered frames (each a single-frame simulator on the same scatterers).
  std::vector<BmodeSimulator> other_angles_;
  ScattererField scatterers_;
  std::vector<double> cut_z_;
  std::vector<std::vector<double>> sample_z_;      // per cut: the speckle elevations
  // Per grid row (its depth's elevation profile): each cut's label weight (summing to 1 over the
  // cuts), and each cut's speckle elevations' beam weights, row-major [row][cut][sample].
  std::vector<double> row_cut_weight_;
  std::vector<float> row_sample_weight_;
  double cut_weight(int row, size_t cut) const {
    return row_cut_weight_[static_cast<size_t>(std::clamp(row, 0, rows_ - 1)) * cut_z_.size() + cut];
  }
  Kernel axial_;
  std::vector<int> lateral_of_row_;     // index into lateral_ per row
  std::vector<Kernel> lateral_;
  std::vector<float> boundary_gain_;    // per grid row: amplitude per sample of the object's normal-incidence line
  std::vector<std::vector<float>> structure_boundary_gain_;  // ... of each structure's line
  std::vector<float> tgc_gain_;         // per grid row: the time-gain compensation's amplitude gain
  std::vector<float> noise_re_, noise_im_;  // electronic noise table
  std::vector<float> row_scale_;        // per row: 1 / RMS envelope of unit echogenicity
};

// True section -> the elevational cuts render() takes: slices X_OS * translation(0, 0, z_c).
template <class Slicer>
std::vector<servo::Section> elevation_cuts(const Slicer& slicer, const Eigen::Isometry3d& X_OS,
                                           const std::vector<double>& offsets) {
  std::vector<servo::Section> cuts;
  cuts.reserve(offsets.size());
  for (double z : offsets) cuts.push_back(slicer.slice(X_OS * Eigen::Translation3d(0, 0, z)).contours);
  return cuts;
}
// ... and every structure's (`structures`: their slicers, in BmodeParameters::structures' order,
// meshes in the object frame).
template <class Slicer>
BmodeCuts bmode_cuts(const Slicer& object, const std::vector<const Slicer*>& structures, const Eigen::Isometry3d& X_OS,
                     const std::vector<double>& offsets) {
  BmodeCuts cuts{elevation_cuts(object, X_OS, offsets), {}};
  for (const Slicer* structure : structures) cuts.structures.push_back(elevation_cuts(*structure, X_OS, offsets));
  return cuts;
}

}  // namespace usvs::sim
