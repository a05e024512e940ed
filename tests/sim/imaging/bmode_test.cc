#include "sim/imaging/bmode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "servo/features.h"
#include "servo/moments.h"
#include "servo/measurement.h"
#include "servo/observability.h"
#include "servo/segmentation/polar_snake.h"
#include "tests/test_support.h"

namespace usvs::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// A square of tissue larger than the field of view: every pixel inside the object.
servo::Section everywhere(const ProbeGeometry& probe) {
  servo::Contour c;
  const double m = 0.01;
  c.points = {{-0.5 * probe.width - m, -m}, {0.5 * probe.width + m, -m}, {0.5 * probe.width + m, probe.depth + m},
              {-0.5 * probe.width - m, probe.depth + m}};
  c.normals.assign(4, Eigen::Vector3d::UnitZ());
  return servo::section_of(c);
}

// A disc of radius r at (0, yc): the section of a cylinder along the probe's z (normals in plane).
servo::Section disc(double r, double yc, int n = 720, double xc = 0) {
  servo::Contour c;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n, b = 2 * kPi * (k + 0.5) / n;
    c.points.emplace_back(xc + r * std::cos(a), yc + r * std::sin(a));
    c.normals.emplace_back(std::cos(b), std::sin(b), 0);
  }
  return servo::section_of(c);
}

// Uniform tissue, nothing but speckle and the PSF: no attenuation, boundary or noise.
BmodeParameters speckle_only() {
  BmodeParameters p;
  p.object = {1.0, 0.0, 1.6};
  p.medium = p.object;
  p.tgc_db_cm_mhz = 0;
  p.boundary_echo = 0;
  p.noise_floor = 0;
  return p;
}

BmodeFrame render_uniform(const BmodeSimulator& sim, const Eigen::Isometry3d& X_OS = Eigen::Isometry3d::Identity()) {
  const std::vector<servo::Section> cuts(sim.cut_offsets().size(), everywhere(sim.probe()));
  return sim.render(cuts, X_OS, 0);
}

// Normalised autocovariance of the intensity (envelope^2) at a lateral (dc) or axial (dr) lag,
// over rows [r0, r1).
double intensity_correlation(const BmodeFrame& f, int r0, int r1, int dr, int dc) {
  const int cols = static_cast<int>(f.envelope.cols());
  double s = 0, ss = 0;
  long n = 0;
  for (int r = r0; r < r1; ++r)
    for (int c = 20; c < cols - 20; ++c) {
      const double i = double(f.envelope(r, c)) * f.envelope(r, c);
      s += i, ss += i * i, ++n;
    }
  const double mean = s / n, var = ss / n - mean * mean;
  double cov = 0;
  long m = 0;
  for (int r = r0; r < r1; ++r)
    for (int c = 20; c < cols - 20 - dc; ++c) {
      const double a = double(f.envelope(r, c)) * f.envelope(r, c) - mean;
      const double b = double(f.envelope(r + dr, c + dc)) * f.envelope(r + dr, c + dc) - mean;
      cov += a * b, ++m;
    }
  return cov / m / var;
}

// Full width at half maximum of the intensity autocorrelation along one axis [pixels].
double grain_fwhm_pixels(const BmodeFrame& f, int r0, int r1, bool axial) {
  double previous = 1;
  for (int d = 1; d < 40; ++d) {
    const double c = axial ? intensity_correlation(f, r0, r1, d, 0) : intensity_correlation(f, r0, r1, 0, d);
    if (c < 0.5) return 2 * (d - 1 + (previous - 0.5) / (previous - c));
    previous = c;
  }
  return 80;
}

double correlation(const BmodeFrame& a, const BmodeFrame& b) {
  const Eigen::ArrayXf x = a.envelope.reshaped(), y = b.envelope.reshaped();
  const double mx = x.mean(), my = y.mean();
  const double cov = ((x - mx) * (y - my)).cast<double>().mean();
  return cov / std::sqrt((x - mx).square().cast<double>().mean() * (y - my).square().cast<double>().mean());
}

TEST(Bmode, EnvelopeInAUniformRegionIsRayleigh) {
  const BmodeSimulator sim(speckle_only(), ProbeGeometry{}, 3);
  const BmodeFrame f = render_uniform(sim);
  std::vector<double> a;
  for (int r = 30; r < f.envelope.rows() - 30; ++r)
    for (int c = 30; c < f.envelope.cols() - 30; ++c) a.push_back(f.envelope(r, c));
  double s = 0, ss = 0;
  for (double v : a) s += v, ss += v * v;
  const double mean = s / a.size(), power = ss / a.size();
  // Rayleigh: mean^2 / E[A^2] = pi / 4, and the calibration makes E[A^2] = 1.
  EXPECT_NEAR(mean * mean / power, kPi / 4, 0.015);
  EXPECT_NEAR(power, 1.0, 0.05);
  // Kolmogorov-Smirnov distance to the Rayleigh law of the same second moment, F = 1 - exp(-a^2 / E[A^2]).
  std::sort(a.begin(), a.end());
  double d = 0;
  for (size_t i = 0; i < a.size(); i += 7) {
    const double F = 1 - std::exp(-a[i] * a[i] / power);
    d = std::max(d, std::abs(F - double(i) / a.size()));
  }
  EXPECT_LT(d, 0.02);
  // ... and not, say, Gaussian or constant: the speckle SNR mean / std of a Rayleigh law is 1.91.
  EXPECT_NEAR(mean / std::sqrt(power - mean * mean), std::sqrt(kPi / (4 - kPi)), 0.06);
}

TEST(Bmode, SpeckleGrainFollowsThePsf) {
  // A fine lattice (the field nearly white at the pixel scale) so the grain is the PSF's: the
  // intensity autocorrelation of speckle from a Gaussian PSF has the PSF's amplitude FWHM. The
  // lattice's linear interpolation widens it by a triangle of variance s^2 / 6.
  for (double aperture : {0.02, 0.01}) {
    BmodeParameters p = speckle_only();
    p.aperture = aperture;
    p.fractional_bandwidth = 0.25;  // an axial grain of ~2.5 pixels, measurable
    p.scatterer_spacing = 1.5e-4;
    const ProbeGeometry probe;
    const BmodeSimulator sim(p, probe, 11);
    const BmodeFrame f = render_uniform(sim);
    const double h = probe.pixel_size;
    const double lattice_fwhm = 2.3548 * p.scatterer_spacing / std::sqrt(6.0);
    const int r0 = 180, r1 = 220;  // 54-66 mm deep
    const double lateral = std::hypot(sim.lateral_fwhm(0.06), lattice_fwhm) / h;
    const double axial = std::hypot(sim.axial_fwhm(), lattice_fwhm) / h;
    EXPECT_NEAR(grain_fwhm_pixels(f, r0, r1, false) / lateral, 1.0, 0.15) << "aperture " << aperture;
    EXPECT_NEAR(grain_fwhm_pixels(f, r0, r1, true) / axial, 1.0, 0.15) << "aperture " << aperture;
  }
}

TEST(Bmode, AttenuationSlopeAndItsCompensation) {
  // Round trip: the echo power falls by 2 alpha f0 dB per cm of depth; TGC at the same alpha undoes it.
  for (double tgc : {0.0, 0.5}) {
    BmodeParameters p = speckle_only();
    p.object.attenuation_db_cm_mhz = 0.5;
    p.medium = p.object;
    p.tgc_db_cm_mhz = tgc;
    const BmodeSimulator sim(p, ProbeGeometry{}, 5);
    const BmodeFrame f = render_uniform(sim);
    // Least-squares slope of 10 log10(mean power of a row) against depth [cm].
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (int r = 20; r < f.envelope.rows() - 20; ++r) {
      const double y = 10 * std::log10(f.envelope.row(r).square().cast<double>().mean());
      const double x = (r + 0.5) * 0.03;
      sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double expected = -2 * (0.5 - tgc) * 3.5;  // dB/cm
    EXPECT_NEAR(slope, expected, 0.15) << "tgc " << tgc;
  }
}

TEST(Bmode, SpeckleMovesWithTheTissueInPlane) {
  // One pixel of lateral probe motion shifts the image by exactly one column: the scatterers are
  // fixed in the object, not in the probe.
  const ProbeGeometry probe;
  const BmodeSimulator sim(speckle_only(), probe, 7);
  const BmodeFrame a = render_uniform(sim);
  const Eigen::Isometry3d moved(Eigen::Translation3d(probe.pixel_size, 0, 0));
  const BmodeFrame b = render_uniform(sim, moved);
  const int rows = static_cast<int>(a.envelope.rows()), cols = static_cast<int>(a.envelope.cols());
  const Eigen::ArrayXXf left = b.envelope.block(0, 20, rows, cols - 40);
  const Eigen::ArrayXXf right = a.envelope.block(0, 21, rows, cols - 40);
  EXPECT_LT((left - right).abs().maxCoeff(), 1e-3f * a.envelope.maxCoeff());
}

TEST(Bmode, ElevationalMotionDecorrelatesGrowingWithDistance) {
  const BmodeSimulator sim(speckle_only(), ProbeGeometry{}, 9);
  const BmodeFrame still = render_uniform(sim);
  double previous = 1.0;
  std::vector<double> rho;
  for (double dz : {0.00025, 0.0005, 0.001, 0.0015, 0.002, 0.003}) {
    const BmodeFrame moved = render_uniform(sim, Eigen::Isometry3d(Eigen::Translation3d(0, 0, dz)));
    rho.push_back(correlation(still, moved));
    std::printf("elevation %.2f mm: correlation %.3f\n", 1e3 * dz, rho.back());
    EXPECT_LT(rho.back(), previous) << "dz " << dz;
    previous = rho.back();
  }
  // Within the 3 mm beam the speckle stays partly correlated; two beam widths away it is new.
  EXPECT_GT(rho[1], 0.5);
  EXPECT_LT(rho.back(), 0.1);
}

// Normalised covariance of two frames' intensities (envelope^2) over the rows [r0, r1) (-1: the
// frame's but its 20 edge rows), away from the side edges.
double intensity_correlation_between(const BmodeFrame& a, const BmodeFrame& b, int r0 = 20, int r1 = -1) {
  const int cols = static_cast<int>(a.envelope.cols());
  if (r1 < 0) r1 = static_cast<int>(a.envelope.rows()) - 20;
  const Eigen::ArrayXXd x = a.envelope.block(r0, 20, r1 - r0, cols - 40).cast<double>().square();
  const Eigen::ArrayXXd y = b.envelope.block(r0, 20, r1 - r0, cols - 40).cast<double>().square();
  const double mx = x.mean(), my = y.mean();
  return ((x - mx) * (y - my)).mean() / std::sqrt((x - mx).square().mean() * (y - my).square().mean());
}

TEST(Bmode, ElevationalDecorrelationIsTheGaussianBeamsWhenItsTailsAreSampled) {
  // Speckle of a Gaussian elevation profile (sigma = FWHM / 2.355) seen from planes d apart: the
  // complex echoes correlate as exp(-d^2 / 4 sigma^2), their intensities as its square,
  // exp(-d^2 / 2 sigma^2) (Wagner et al. 1983 for the lateral case; the same integral across the slice).
  BmodeParameters p = speckle_only();
  p.elevation_extent = 2.2;
  p.elevation_cuts = 5;
  p.speckle_samples_per_cut = 3;  // 0.44 mm apart, within the 0.5 mm lattice
  const BmodeSimulator sim(p, ProbeGeometry{}, 9);
  const BmodeFrame still = render_uniform(sim);
  const double sigma = p.slice_thickness / 2.3548200450309493;
  for (double d : {0.0005, 0.001, 0.0015, 0.002}) {
    const BmodeFrame moved = render_uniform(sim, Eigen::Isometry3d(Eigen::Translation3d(0, 0, d)));
    EXPECT_NEAR(intensity_correlation_between(still, moved), std::exp(-d * d / (2 * sigma * sigma)), 0.05) << "d " << d;
  }
  // The default samples only +-FWHM/2: the tails are cut off and the speckle decorrelates faster.
  const BmodeSimulator narrow(speckle_only(), ProbeGeometry{}, 9);
  const double rho = intensity_correlation_between(render_uniform(narrow),
                                                   render_uniform(narrow, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.001))));
  EXPECT_LT(rho, std::exp(-1e-6 / (2 * sigma * sigma)) - 0.15);
}

TEST(Bmode, AnElevationFocusNarrowsTheSliceAtItsDepthAndWidensItAway) {
  // A lens focus at 40 mm: the slice is 3 mm there and sqrt(2) wider one Rayleigh range deeper
  // (z_R = 4 pi sigma^2 / lambda = 46 mm), so the speckle decorrelates slower out of plane there:
  // intensity correlation exp(-d^2 / 2 sigma(y)^2) at each depth.
  BmodeParameters p = speckle_only();
  p.elevation_focus_depth = 0.04;
  p.elevation_extent = 2.2;
  p.elevation_cuts = 9;
  p.speckle_samples_per_cut = 3;
  const double sigma = p.slice_thickness / 2.3548200450309493;
  const double rayleigh = 4 * kPi * sigma * sigma * p.centre_frequency_hz / p.speed_of_sound;
  EXPECT_NEAR(elevation_fwhm(p, 0.04), 0.003, 1e-12);
  EXPECT_NEAR(elevation_fwhm(p, 0.04 + rayleigh), 0.003 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(elevation_fwhm(p, 0.04 - rayleigh), 0.003 * std::sqrt(2.0), 1e-12);
  const ProbeGeometry probe;
  const BmodeSimulator sim(p, probe, 9);
  const BmodeFrame still = render_uniform(sim);
  const double d = 0.001;
  const BmodeFrame moved = render_uniform(sim, Eigen::Isometry3d(Eigen::Translation3d(0, 0, d)));
  const double h = probe.pixel_size;
  for (const double depth : {0.04, 0.04 + rayleigh}) {
    const int r = static_cast<int>(depth / h);
    const double s = sigma * elevation_fwhm(p, depth) / p.slice_thickness;
    EXPECT_NEAR(intensity_correlation_between(still, moved, r - 17, r + 17), std::exp(-d * d / (2 * s * s)), 0.06)
        << "depth " << depth;
  }
}

TEST(Bmode, DeterministicPerSeed) {
  const BmodeParameters p;
  const ProbeGeometry probe;
  const std::vector<servo::Section> cuts(p.elevation_cuts, disc(0.015, 0.06));
  const Eigen::Isometry3d X(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const BmodeFrame a = BmodeSimulator(p, probe, 42).render(cuts, X, 3);
  const BmodeFrame b = BmodeSimulator(p, probe, 42).render(cuts, X, 3);
  const BmodeFrame c = BmodeSimulator(p, probe, 43).render(cuts, X, 3);
  EXPECT_TRUE((a.image.pixels == b.image.pixels).all());
  EXPECT_FALSE((a.image.pixels == c.image.pixels).all());
  // The electronic noise is new each frame; the tissue's speckle is not.
  const BmodeFrame d = BmodeSimulator(p, probe, 42).render(cuts, X, 4);
  EXPECT_FALSE((a.image.pixels == d.image.pixels).all());
}

TEST(Bmode, SpecularBoundaryIsBrightAtNormalIncidenceOnly) {
  BmodeParameters p;
  p.noise_floor = 0;
  p.object.echogenicity = 0;  // the boundary alone
  // An isotropic PSF at the disc's depth (axial FWHM = lateral), so that a line's peak does not
  // also depend on its direction through the PSF's shape.
  p.fractional_bandwidth = 0.883 * p.speed_of_sound / (2 * p.centre_frequency_hz * BmodeSimulator(p, ProbeGeometry{}, 0).lateral_fwhm(0.047));
  p.object.attenuation_db_cm_mhz = p.medium.attenuation_db_cm_mhz;
  p.tgc_db_cm_mhz = p.medium.attenuation_db_cm_mhz;
  const ProbeGeometry probe;
  const BmodeSimulator sim(p, probe, 1);
  const double r = 0.015, yc = 0.06, h = probe.pixel_size;
  const BmodeFrame f = sim.render(std::vector<servo::Section>(p.elevation_cuts, disc(r, yc)), Eigen::Isometry3d::Identity(), 0);
  auto peak_near = [&](double x, double y) {
    float best = 0;
    const int c0 = static_cast<int>((x + 0.5 * probe.width) / h), r0 = static_cast<int>(y / h);
    for (int dr = -4; dr <= 4; ++dr)
      for (int dc = -4; dc <= 4; ++dc) best = std::max(best, f.envelope(r0 + dr, c0 + dc));
    return best;
  };
  // The top of the disc faces the beam: peak envelope = boundary_echo (its definition), less the
  // curvature's defocus; the sides are parallel to the beam: dark.
  const float top = peak_near(0, yc - r);
  EXPECT_NEAR(top, p.boundary_echo, 0.25 * p.boundary_echo);
  EXPECT_LT(peak_near(r, yc), 0.05 * top);
  // 45 degrees: cos^2 = 1/2 of the peak.
  EXPECT_NEAR(peak_near(r * std::cos(kPi / 4), yc - r * std::sin(kPi / 4)) / top, 0.5, 0.15);
}

// A rectangle x0..x1, y0..y1 [m] of the image plane (normals in plane, outward).
servo::Section slab(double x0, double x1, double y0, double y1) {
  servo::Contour c;
  c.points = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  c.normals = {Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(-1, 0, 0)};
  return servo::section_of(c);
}

// Mean echo power of the envelope over x0..x1, y0..y1 [m].
double mean_power(const BmodeFrame& f, const ProbeGeometry& probe, double x0, double x1, double y0, double y1) {
  const double h = probe.pixel_size;
  const int c0 = static_cast<int>((x0 + 0.5 * probe.width) / h), c1 = static_cast<int>((x1 + 0.5 * probe.width) / h);
  const int r0 = static_cast<int>(y0 / h), r1 = static_cast<int>(y1 / h);
  return f.envelope.block(r0, c0, r1 - r0, c1 - c0).square().cast<double>().mean();
}

// Tissue everywhere and one structure, a slab from x = -30 to -10 mm at 20-30 mm depth, whose
// boundaries do not echo (reflection_echo 0): what reaches the tissue below it.
BmodeFrame under_a_slab(const TissueProperties& structure, BmodeParameters p, const ProbeGeometry& probe) {
  p.reflection_echo = 0;
  p.structures = {structure};
  const BmodeSimulator sim(p, probe, 4);
  const int n = p.elevation_cuts;
  const BmodeCuts cuts{std::vector<servo::Section>(n, everywhere(probe)),
                       {std::vector<servo::Section>(n, slab(-0.03, -0.01, 0.02, 0.03))}};
  return sim.render(cuts, Eigen::Isometry3d::Identity(), 0);
}

TEST(Bmode, AStructureTransmitsOneMinusGammaSquaredEachWayAtEachBoundary) {
  // A lossless slab of the tissue's echogenicity and 5 MRayl in 1.6 MRayl tissue: each boundary
  // passes 1 - Gamma^2 of the amplitude both ways, so below the slab the echo power is
  // (1 - Gamma^2)^4 of the power beside it: -5.4 dB.
  const ProbeGeometry probe;
  const BmodeParameters p = speckle_only();
  const BmodeFrame f = under_a_slab({1.0, 0.0, 5.0}, p, probe);
  const double gamma = (5.0 - 1.6) / (5.0 + 1.6);
  const double expected_db = 40 * std::log10(1 - gamma * gamma);
  const double below = mean_power(f, probe, -0.027, -0.013, 0.04, 0.11), beside = mean_power(f, probe, 0.013, 0.027, 0.04, 0.11);
  EXPECT_NEAR(10 * std::log10(below / beside), expected_db, 0.6);
  // Inside the slab its own speckle, one boundary in: (1 - Gamma^2)^2.
  const double inside = mean_power(f, probe, -0.027, -0.013, 0.0225, 0.0275);
  const double level = mean_power(f, probe, 0.013, 0.027, 0.0225, 0.0275);
  EXPECT_NEAR(10 * std::log10(inside / level), 20 * std::log10(1 - gamma * gamma), 1.0);
}

TEST(Bmode, ABoneShadowsTheTissueBehindItByMoreThan20dB) {
  // Cortical bone (7.8 MRayl, 20 dB/(cm MHz)) 10 mm thick in soft tissue with a soft-tissue TGC:
  // behind it only the electronic noise is left.
  const ProbeGeometry probe;
  BmodeParameters p;
  p.object = *tissue_preset("soft_tissue");
  p.medium = p.object;
  p.tgc_db_cm_mhz = p.object.attenuation_db_cm_mhz;
  const BmodeFrame f = under_a_slab(*tissue_preset("bone"), p, probe);
  const double below = mean_power(f, probe, -0.027, -0.013, 0.04, 0.08), beside = mean_power(f, probe, 0.013, 0.027, 0.04, 0.08);
  EXPECT_LT(10 * std::log10(below / beside), -20);
  // What is left is the electronic noise (added after the TGC: its floor, the same at every depth).
  EXPECT_NEAR(below / std::pow(p.noise_floor, 2), 1.0, 0.3);
}

TEST(Bmode, ABonesFrontFaceEchoesReflectionEchoTimesGammaWhereverItFallsOnThePixels) {
  // A bone slab (anechoic inside, to see its line alone) in water, its top at sub-pixel offsets,
  // against the same line drawn as the object's boundary with boundary_echo = reflection_echo
  // |Gamma| and nothing to cross (the object's impedance and loss the water's): the same peak at
  // every offset. The half of the line that falls in the bone's first row is not dimmed by the
  // bone's own transmission (0.54) and loss.
  const ProbeGeometry probe;
  BmodeParameters p;
  p.noise_floor = 0;
  p.tgc_db_cm_mhz = p.medium.attenuation_db_cm_mhz;
  p.object.echogenicity = 0;
  TissueProperties bone = *tissue_preset("bone");
  bone.echogenicity = 0;
  BmodeParameters reference = p;
  reference.object = {0.0, p.medium.attenuation_db_cm_mhz, p.medium.impedance_mrayl};
  reference.boundary_echo = p.reflection_echo * std::abs(reflection_coefficient(p.medium, bone));
  p.structures = {bone};
  const BmodeSimulator sim(p, probe, 4), line_only(reference, probe, 4);
  const int n = p.elevation_cuts;
  for (const double offset : {0.0, 0.075, 0.15, 0.225}) {
    const double top = 0.03 + 1e-3 * offset;
    const servo::Section bone_slab = slab(-0.03, 0.03, top, top + 0.01);
    const BmodeFrame f = sim.render(BmodeCuts{std::vector<servo::Section>(n), {std::vector<servo::Section>(n, bone_slab)}},
                                    Eigen::Isometry3d::Identity(), 0);
    const BmodeFrame g = line_only.render(std::vector<servo::Section>(n, bone_slab), Eigen::Isometry3d::Identity(), 0);
    const int r = static_cast<int>(top / probe.pixel_size), c = static_cast<int>(0.5 * probe.width / probe.pixel_size);
    const float peak = f.envelope.block(r - 4, c - 20, 9, 41).maxCoeff(), expected = g.envelope.block(r - 4, c - 20, 9, 41).maxCoeff();
    EXPECT_NEAR(peak / expected, 1.0, 0.03) << "top at " << top;
  }
}

TEST(Bmode, AStructuresBoundaryEchoesReflectionEchoTimesGamma) {
  // A blood vessel (1.61 MRayl, anechoic) in water: its top faces the beam, the peak envelope is
  // reflection_echo |Gamma|, Gamma from the two impedances.
  BmodeParameters p;
  p.noise_floor = 0;
  p.fractional_bandwidth = 0.883 * p.speed_of_sound / (2 * p.centre_frequency_hz * BmodeSimulator(p, ProbeGeometry{}, 0).lateral_fwhm(0.047));
  p.tgc_db_cm_mhz = p.medium.attenuation_db_cm_mhz;
  const TissueProperties blood = *tissue_preset("blood");
  p.structures = {blood};
  const ProbeGeometry probe;
  const BmodeSimulator sim(p, probe, 1);
  const double r = 0.015, yc = 0.06, h = probe.pixel_size;
  const int n = p.elevation_cuts;
  const servo::Section nothing;
  const BmodeFrame f = sim.render(BmodeCuts{std::vector<servo::Section>(n, nothing), {std::vector<servo::Section>(n, disc(r, yc))}},
                                  Eigen::Isometry3d::Identity(), 0);
  float top = 0;
  const int c0 = static_cast<int>(0.5 * probe.width / h), r0 = static_cast<int>((yc - r) / h);
  for (int dr = -4; dr <= 4; ++dr)
    for (int dc = -4; dc <= 4; ++dc) top = std::max(top, f.envelope(r0 + dr, c0 + dc));
  const double gamma = std::abs(reflection_coefficient(p.medium, blood));
  EXPECT_NEAR(top, p.reflection_echo * gamma, 0.25 * p.reflection_echo * gamma);
  // Inside the vessel: anechoic, nothing but (here no) noise.
  EXPECT_LT(f.envelope.block(static_cast<int>(yc / h) - 5, c0 - 5, 10, 10).maxCoeff(), 0.05 * top);
}

TEST(Bmode, NoiseBeforeTheTgcSetsAPenetrationDepth) {
  // Tissue attenuating as the TGC assumes: the compensated speckle has unit RMS at every depth,
  // while a receiver's noise (before the TGC) grows as the TGC's gain, exp(2 alpha f0 y): the two
  // meet at the penetration depth ln(1 / noise_floor) / (2 alpha f0).
  const ProbeGeometry probe;
  BmodeParameters p = speckle_only();
  p.object.attenuation_db_cm_mhz = 1.0;
  p.medium = p.object;
  p.tgc_db_cm_mhz = 1.0;
  p.noise_floor = 0.01;
  p.noise_before_tgc = true;
  const double alpha = 1.0 * 3.5 * 100 / 8.685889638;  // Np/m at 3.5 MHz
  const double penetration = std::log(1 / p.noise_floor) / (2 * alpha);  // 57 mm
  ASSERT_LT(penetration + 0.03, probe.depth);
  // Noise alone (anechoic tissue): its power follows the TGC's gain squared.
  BmodeParameters noise_only = p;
  noise_only.object.echogenicity = noise_only.medium.echogenicity = 0;
  const BmodeFrame n = render_uniform(BmodeSimulator(noise_only, probe, 3));
  for (double y : {0.02, 0.05, 0.08}) {
    const double expected = std::pow(p.noise_floor * std::exp(2 * alpha * y), 2);
    EXPECT_NEAR(mean_power(n, probe, -0.03, 0.03, y - 0.002, y + 0.002) / expected, 1.0, 0.12) << "depth " << y;
  }
  // With the tissue: signal-to-noise 1 (twice the speckle's power) at the penetration depth, and the
  // image is the noise's beyond it.
  const BmodeFrame f = render_uniform(BmodeSimulator(p, probe, 3));
  EXPECT_NEAR(mean_power(f, probe, -0.03, 0.03, penetration - 0.002, penetration + 0.002), 2.0, 0.3);
  EXPECT_NEAR(mean_power(f, probe, -0.03, 0.03, 0.02, 0.024), 1.0, 0.12);
  // After the TGC (the default) the noise is the same at every depth.
  BmodeParameters after = noise_only;
  after.noise_before_tgc = false;
  const BmodeFrame a = render_uniform(BmodeSimulator(after, probe, 3));
  for (double y : {0.02, 0.08}) EXPECT_NEAR(mean_power(a, probe, -0.03, 0.03, y - 0.002, y + 0.002), std::pow(p.noise_floor, 2), 2e-5);
}

TEST(Bmode, WaterShowsOnlyTheNoiseFloor) {
  const BmodeParameters p;
  const BmodeSimulator sim(p, ProbeGeometry{}, 2);
  const BmodeFrame f = sim.render(std::vector<servo::Section>(p.elevation_cuts, disc(0.01, 0.06)), Eigen::Isometry3d::Identity(), 0);
  // Far from the disc (top-left corner): noise only, RMS noise_floor.
  const double rms = std::sqrt(f.envelope.block(0, 0, 100, 60).square().cast<double>().mean());
  EXPECT_NEAR(rms, p.noise_floor, 0.1 * p.noise_floor);
  // Inside: speckle of unit RMS (the gelatin's attenuation compensated by the TGC).
  const double inside = std::sqrt(f.envelope.block(190, 120, 20, 26).square().cast<double>().mean());
  EXPECT_GT(inside, 0.5);
  EXPECT_LT(inside, 2.0);
}

// The snake's likelihood locator is told the probe's edge blur: its settings' defaults are the
// default probe's (sim::edge_blur), which is the PSF's in intensity, FWHM / (2 sqrt(2 ln 2) sqrt 2).
TEST(Bmode, AnEnvelopeThatIsNotANumberIsShownBlack) {
  // The strongest TGC validate() admits at 5 MHz overflows the gain below ~4 cm (float exp), and
  // an anechoic pixel's 0 times it is not a number: the display shows such a pixel black (the
  // branch-free compression keeps the select on a positive power for it).
  BmodeParameters p;
  p.centre_frequency_hz = 5e6;
  p.tgc_db_cm_mhz = 20;
  const ProbeGeometry probe;
  const std::vector<servo::Section> cuts(p.elevation_cuts, disc(0.01, 0.06));
  const BmodeFrame f = BmodeSimulator(p, probe, 5).render(cuts, Eigen::Isometry3d::Identity(), 0);
  int not_a_number = 0, shown = 0;
  for (Eigen::Index i = 0; i < f.envelope.size(); ++i)
    if (std::isnan(f.envelope.data()[i])) ++not_a_number, shown += f.image.pixels.data()[i] != 0;
  EXPECT_GT(not_a_number, 1000);
  EXPECT_EQ(shown, 0);
}

TEST(Bmode, EdgeBlurIsThePsfsInIntensityAndTheSnakesDefault) {
  const BmodeParameters p;
  const BmodeSimulator sim(p, ProbeGeometry{}, 0);
  const EdgeBlur blur = edge_blur(p);
  const double to_sigma = 1 / (2 * std::sqrt(2 * std::log(2.0)) * std::sqrt(2.0));
  EXPECT_NEAR(blur.axial, sim.axial_fwhm() * to_sigma, 1e-12);
  EXPECT_NEAR(blur.lateral_per_depth * 0.06, sim.lateral_fwhm(0.06) * to_sigma, 1e-12);  // beyond the knee
  EXPECT_NEAR(blur.min_lateral, sim.lateral_fwhm(0.005) * to_sigma, 1e-12);              // within it
  const servo::PolarSnakeSettings s;
  EXPECT_NEAR(s.axial_blur, blur.axial, 1e-4 * blur.axial);
  EXPECT_NEAR(s.lateral_blur_per_depth, blur.lateral_per_depth, 1e-4 * blur.lateral_per_depth);
  EXPECT_NEAR(s.min_lateral_blur, blur.min_lateral, 1e-4 * blur.min_lateral);
}

// The polar snake (servo/segmentation/polar_snake.h) from a seed point on the B-mode image of a disc (a
// cylinder's section, 12 mm): the largest and the mean distance of its found rays to the true
// boundary, and the snake's result.
struct SnakeOnDisc {
  double worst = 0, mean = 0, bias = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // of the snake's polygon, minus the disc's centre
  servo::SnakeResult result;
};
// The snake on a 12 mm disc 55 mm deep, seeded 2.2 mm off its centre. `compounded` > 1 averages
// the echo intensity of that many frames of independent scatterer fields (incoherent compounding,
// as spatial or frequency compounding does on a scanner) before the log compression: the speckle's
// contrast falls as 1/sqrt(compounded) and what remains is the PSF's blur of the edge.
SnakeOnDisc snake_on_disc(const BmodeParameters& p, std::uint64_t seed, int compounded = 1, double xc = 0, double yc = 0.055,
                          servo::PolarSnakeSettings s = {}) {
  const ProbeGeometry probe;
  const double radius = 0.012;
  const std::vector<servo::Section> cuts(p.elevation_cuts, disc(radius, yc, 720, xc));
  servo::GrayImage image;
  if (compounded <= 1) {
    image = BmodeSimulator(p, probe, seed).render(cuts, Eigen::Isometry3d::Identity(), 0).image;
  } else {
    Eigen::ArrayXXf power;
    for (int i = 0; i < compounded; ++i) {
      const BmodeFrame f = BmodeSimulator(p, probe, seed + i).render(cuts, Eigen::Isometry3d::Identity(), i);
      if (i == 0) power = Eigen::ArrayXXf::Zero(f.envelope.rows(), f.envelope.cols()), image = f.image;
      power += f.envelope.square();
    }
    power /= static_cast<float>(compounded);
    for (int r = 0; r < image.rows(); ++r)
      for (int c = 0; c < image.cols(); ++c) {
        const double db = 10 * std::log10(std::max(power(r, c), 1e-30f));
        image.pixels(r, c) = static_cast<std::uint8_t>(
            std::clamp(255 * (db - (p.max_db - p.dynamic_range_db)) / p.dynamic_range_db, 0.0, 255.0));
      }
  }
  s.dynamic_range_db = p.dynamic_range_db;
  s.max_db = p.max_db;
  SnakeOnDisc out;
  out.result = servo::fit_polar_snake(image, servo::PolarRays(360), Eigen::Vector2d(xc + 0.002, yc + 0.001), {}, s);
  int n = 0;
  for (const servo::PolarSample& q : out.result.contour.samples)
    if (q.valid) {
      const double e = (q.point - Eigen::Vector2d(xc, yc)).norm() - radius;
      out.worst = std::max(out.worst, std::abs(e)), out.mean += std::abs(e), out.bias += e, ++n;
    }
  out.mean /= n, out.bias /= n;
  const Eigen::Vector3d m = servo::area_moments(servo::section_of(out.result.contour.polygon()));
  out.centroid = Eigen::Vector2d(m[1] / m[0] - xc, m[2] / m[0] - yc);
  std::printf("snake on B-mode: worst %.3f mm, mean %.3f mm, bias %+.3f mm over %d rays\n", 1e3 * out.worst,
              1e3 * out.mean, 1e3 * out.bias, n);
  return out;
}

TEST(Bmode, SnakeOnACleanImageIsWithinHalfAPixelOnAverage) {
  // High SNR: no electronic noise, and 32 independent speckle realisations compounded in
  // intensity. (Scatterer planes summed within one beam do not do it: that sum is coherent, still
  // fully developed speckle, which is why a thick slice alone left 0.7 mm ray errors.) Measured:
  // mean 0.11 mm, bias +0.01 mm, worst ray 0.35 mm (1.2 pixels; 128 realisations: 0.34 mm). The
  // worst rays are systematic, not speckle: where the boundary is 20-45 deg off facing the beam the
  // specular line is not taken and the step detector sits on its outer flank (+0.3 mm), and at the
  // top's oblique flanks (-0.3 mm). The "every ray within a pixel" is not met by these rays.
  BmodeParameters p;
  p.noise_floor = 0;
  const SnakeOnDisc r = snake_on_disc(p, 21, 32);
  EXPECT_EQ(r.result.status, servo::SnakeStatus::ok);
  EXPECT_EQ(r.result.lost_rays, 0);
  EXPECT_LT(r.mean, 1e-4 * 1.5);          // half a 0.3 mm pixel
  EXPECT_LT(std::abs(r.bias), 5e-5);
  EXPECT_LT(r.worst, 4e-4);               // 4/3 pixel
  EXPECT_NEAR(r.result.area, kPi * 0.012 * 0.012, 0.01 * kPi * 0.012 * 0.012);
}

// The goal for the clean image, every ray within a pixel, met by the likelihood locator
// with the specular line in its model, told the probe's PSF (the settings' defaults are the
// default probe's, sim::edge_blur): the line, which the step detector's maximum and the plain
// likelihood sit on the outer flank of where the boundary is 20-45 deg from facing the beam, is
// then where the boundary is. Measured: worst ray 0.225 mm, mean 0.061 mm, bias +0.003 mm (the
// line's first version, its levels not solved: 0.153, 0.059, +0.016 mm; seeds 100 and 200: 0.176
// and 0.168 mm). Without the line, the likelihood's worst ray is 0.33 mm (and the step's 0.35 mm,
// above).
TEST(Bmode, SnakeOnACleanImageHasEveryRayWithinAPixelWithTheLineInTheLikelihood) {
  BmodeParameters p;
  p.noise_floor = 0;
  servo::PolarSnakeSettings s;
  s.edge_locator = servo::EdgeLocator::likelihood;
  s.likelihood_line = true;
  const SnakeOnDisc r = snake_on_disc(p, 21, 32, 0, 0.055, s);
  EXPECT_EQ(r.result.status, servo::SnakeStatus::ok);
  EXPECT_EQ(r.result.lost_rays, 0);
  EXPECT_LT(r.worst, 3e-4);
  EXPECT_LT(r.mean, 1e-4);
  EXPECT_LT(std::abs(r.bias), 5e-5);
}

// The snake's contour error on the default phantom (the 12 mm disc, 32 speckle seeds): its RMS,
// and its integral scale along the contour (the sum of the ray errors' autocorrelation over lags
// times the ray spacing, so that sigma^2 * scale is the error's spectral density, the "independent
// over pieces of length l" of servo::contour_error_effect). That model, fed the measured sigma and
// scale, must predict the features' spread over the seeds: the snake's error propagates to the
// moments as the model says, and EpisodeResult::contour_error_* (for 0.1 mm over 1 mm) can be
// scaled to the snake by sigma * sqrt(scale). Measured: RMS 0.28 mm, scale 1.6 mm.
TEST(Bmode, SnakeErrorPropagatesToTheFeaturesAsTheContourErrorModelSays) {
  const ProbeGeometry probe;
  const BmodeParameters p;
  const double radius = 0.012, yc = 0.055;
  const std::vector<servo::Section> cuts(p.elevation_cuts, disc(radius, yc));
  const int n = 360, seeds = 32, max_lag = 40;  // lags up to 8.4 mm of arc: the autocorrelation is gone by 2.5 mm
  const servo::Section truth = disc(radius, yc, 3600);
  const servo::ShapeInvariants invariants = servo::ShapeInvariants::bounded;
  const servo::FeatureVector s_true = servo::compute_features(servo::compute_moments(truth), invariants).s;
  std::vector<std::vector<double>> ray_errors;
  std::vector<servo::FeatureVector> feature_errors;
  for (int seed = 0; seed < seeds; ++seed) {
    const servo::GrayImage image =
        BmodeSimulator(p, probe, 100 + seed).render(cuts, Eigen::Isometry3d::Identity(), 0).image;
    const servo::PolarRays rays(n);
    const Eigen::Vector2d seed_point(0.002, yc + 0.001);
    const servo::SnakeResult r = servo::fit_polar_snake(image, rays, seed_point, {}, servo::PolarSnakeSettings{});
    ASSERT_EQ(r.status, servo::SnakeStatus::ok);
    // Every ray's radius (a lost ray's is the ring's, filled by the smoothness); the features
    // from the found rays only, as the servo takes them.
    std::vector<double>& e = ray_errors.emplace_back(n);
    for (int k = 0; k < n; ++k) e[k] = (seed_point + r.radius[k] * rays.direction(k) - Eigen::Vector2d(0, yc)).norm() - radius;
    const servo::Section found = servo::section_of(r.contour.polygon());
    const servo::FeatureVector s_found = servo::compute_features(servo::compute_moments(found), invariants).s;
    feature_errors.push_back(servo::feature_error(s_found, s_true));
  }
  // About the mean over all seeds, not each seed's own: a seed's mean error is the lowest spatial
  // frequency of its error, and it moves sqrt_a.
  double mean = 0, square_sum = 0;
  for (const std::vector<double>& e : ray_errors)
    for (double x : e) mean += x / (n * seeds), square_sum += x * x / (n * seeds);
  std::vector<double> autocovariance(max_lag + 1, 0.0);
  for (const std::vector<double>& e : ray_errors)
    for (int lag = 0; lag <= max_lag; ++lag)
      for (int k = 0; k < n; ++k) autocovariance[lag] += (e[k] - mean) * (e[(k + lag) % n] - mean) / (n * seeds);
  const double ray_spacing = 2 * kPi * radius / n;
  double scale = autocovariance[0] * ray_spacing;
  for (int lag = 1; lag <= max_lag; ++lag) scale += 2 * autocovariance[lag] * ray_spacing;
  scale /= autocovariance[0];
  const double rms = std::sqrt(square_sum);
  servo::FeatureMask mask;  // the disc's alpha and shape invariants carry no information
  mask.set(servo::kXg), mask.set(servo::kYg), mask.set(servo::kSqrtA);
  servo::SectionMeasurement measured = servo::measure_section(truth, invariants);
  measured.L = servo::Matrix6d::Identity();  // the feature covariance is the point, not the pose's
  const servo::ContourErrorEffect predicted = servo::contour_error_effect(truth, measured, mask, rms, scale);
  ASSERT_TRUE(predicted.defined);
  double measured_variance = 0, predicted_variance = 0;
  std::printf("snake error: RMS %.3f mm, integral scale %.2f mm; feature SD measured / predicted:", 1e3 * rms,
              1e3 * scale);
  for (int k : {servo::kXg, servo::kYg, servo::kSqrtA}) {
    double mean = 0, variance = 0;
    for (const servo::FeatureVector& d : feature_errors) mean += d[k] / seeds;
    for (const servo::FeatureVector& d : feature_errors) variance += (d[k] - mean) * (d[k] - mean) / (seeds - 1);
    measured_variance += variance, predicted_variance += predicted.feature_covariance(k, k);
    std::printf(" %s %.4f / %.4f mm", servo::kFeatureNames[k], 1e3 * std::sqrt(variance),
                1e3 * std::sqrt(predicted.feature_covariance(k, k)));
  }
  std::printf("\n");
  // 93 degrees of freedom pooled: the variance ratio's standard error is about 15 %.
  EXPECT_NEAR(measured_variance / predicted_variance, 1.0, 0.35);
  // The error is correlated over about the lateral speckle grain (a PSF FWHM of 0.4-1.3 mm), and
  // the +-1.2 mm averaging across rays: neither white nor a constant offset.
  EXPECT_GT(scale, 3e-4);
  EXPECT_LT(scale, 3e-3);
}

// The snake's edge locators on the default phantom (the 12 mm disc, the same 32 speckle seeds):
// the features' spread about their mean over the seeds, pooled over x_g, y_g and sqrt_a (what the
// servo sees: a bias the same at every pose cancels in s - s*), and the rays' mean error. The
// likelihood locator weighs each sample by how much it says about the edge under the PSF's
// blurred step, the darkening tail outside most, so its spread must be well below the step
// contrast's, with or without the specular line in its model. Told the probe's own blur (the
// settings' defaults, sim::edge_blur), its rays must be unbiased: a blur told too narrow puts the
// edge outside, into the tail the model says is darker than it is (told the earlier defaults,
// 0.15 mm axially and 0.30 mm laterally at this depth, the sampling included, +0.065 mm; the
// probe's PSF and the sampling make 0.16 and 0.38 mm). Measured: step 0.058 / 0.044 / 0.059 mm,
// ray bias +0.035 mm; likelihood 0.028 / 0.033 / 0.035 mm, -0.006 mm; with the line 0.027 /
// 0.025 / 0.035 mm, -0.016 mm (facing the beam -0.0006, along it -0.0296: at the bound below).
TEST(Bmode, SnakeLikelihoodLocatorNarrowsTheFeaturesSpread) {
  const ProbeGeometry probe;
  const BmodeParameters p;
  const double radius = 0.012, yc = 0.055;
  const std::vector<servo::Section> cuts(p.elevation_cuts, disc(radius, yc));
  const servo::ShapeInvariants invariants = servo::ShapeInvariants::bounded;
  const servo::FeatureVector s_true = servo::compute_features(servo::compute_moments(disc(radius, yc, 3600)), invariants).s;
  const int seeds = 32, n = 360;
  const char* names[3] = {"step", "likelihood", "likelihood with the line"};
  double pooled[3] = {0, 0, 0}, ray_bias[3] = {0, 0, 0};
  // The bias where the boundary faces the beam (|normal.y| >= 0.7, the snake's line_min_cos) and
  // where it runs along it (|normal.x| >= 0.7): the axial and lateral blurs differ 2-3 times, so
  // one direction's bias could hide the other's of opposite sign in the mean over all rays.
  double facing_bias[3] = {0, 0, 0}, along_bias[3] = {0, 0, 0};
  int facing_rays[3] = {0, 0, 0}, along_rays[3] = {0, 0, 0};
  for (int m = 0; m < 3; ++m) {
    servo::PolarSnakeSettings settings;
    settings.edge_locator = m ? servo::EdgeLocator::likelihood : servo::EdgeLocator::step;
    settings.likelihood_line = m == 2;
    std::vector<servo::FeatureVector> errors;
    const servo::PolarRays rays(n);
    const Eigen::Vector2d seed_point(0.002, yc + 0.001);
    for (int seed = 0; seed < seeds; ++seed) {
      const servo::GrayImage image =
          BmodeSimulator(p, probe, 100 + seed).render(cuts, Eigen::Isometry3d::Identity(), 0).image;
      const servo::SnakeResult r = servo::fit_polar_snake(image, rays, seed_point, {}, settings);
      ASSERT_EQ(r.status, servo::SnakeStatus::ok);
      const servo::Section found = servo::section_of(r.contour.polygon());
      errors.push_back(servo::feature_error(servo::compute_features(servo::compute_moments(found), invariants).s, s_true));
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d from_centre = seed_point + r.radius[k] * rays.direction(k) - Eigen::Vector2d(0, yc);
        const double error = from_centre.norm() - radius;
        ray_bias[m] += error / (n * seeds);
        const Eigen::Vector2d normal = from_centre.normalized();
        if (std::abs(normal.y()) >= 0.7) facing_bias[m] += error, ++facing_rays[m];
        if (std::abs(normal.x()) >= 0.7) along_bias[m] += error, ++along_rays[m];
      }
    }
    facing_bias[m] /= std::max(1, facing_rays[m]), along_bias[m] /= std::max(1, along_rays[m]);
    std::printf("%s locator: feature SD", names[m]);
    for (int k : {servo::kXg, servo::kYg, servo::kSqrtA}) {
      double mean = 0, variance = 0;
      for (const servo::FeatureVector& d : errors) mean += d[k] / seeds;
      for (const servo::FeatureVector& d : errors) variance += (d[k] - mean) * (d[k] - mean) / (seeds - 1);
      pooled[m] += variance / 3;
      std::printf(" %s %.4f", servo::kFeatureNames[k], 1e3 * std::sqrt(variance));
    }
    std::printf(" mm, ray bias %+.4f mm (facing the beam %+.4f, along it %+.4f)\n", 1e3 * ray_bias[m],
                1e3 * facing_bias[m], 1e3 * along_bias[m]);
  }
  for (int m = 1; m < 3; ++m) {
    EXPECT_LT(std::sqrt(pooled[m] / pooled[0]), 0.7) << names[m];
    EXPECT_LT(std::abs(ray_bias[m]), 3e-5) << names[m];
    // Measured: the likelihood +0.0004 mm facing the beam and -0.009 along it; with the line
    // -0.0006 and -0.0296 (its first version's +0.019 and -0.022 were opposite, which the mean
    // over all rays hid); the step +0.080 facing the beam (where the line rule moves its edge),
    // -0.007 along it.
    EXPECT_LT(std::abs(facing_bias[m]), 3e-5) << names[m];
    EXPECT_LT(std::abs(along_bias[m]), 3e-5) << names[m];
    EXPECT_GT(facing_rays[m], n * seeds / 3) << names[m];
    EXPECT_GT(along_rays[m], n * seeds / 3) << names[m];
  }
}

TEST(Bmode, SnakeOnTheDefaultPhantomImageIsUnbiased) {
  // Full speckle: single rays err by a few pixels, but the contour is within a pixel on average
  // and unbiased, so moments (sums over the contour) see a fraction of a pixel.
  const SnakeOnDisc r = snake_on_disc(BmodeParameters{}, 21);
  EXPECT_EQ(r.result.status, servo::SnakeStatus::ok);
  EXPECT_LT(r.mean, 3e-4);
  EXPECT_LT(std::abs(r.bias), 1.5e-4);
}

// Nothing but the boundaries' specular lines (peak 3 x unit speckle at normal incidence) in one
// cut, with a long pulse (axial FWHM 2.4 mm), so that the 0.3 mm pixels sample a line's peak
// wherever it falls (within 2 %).
BmodeParameters specular_lines_only() {
  BmodeParameters p = speckle_only();
  p.object.echogenicity = 0;
  p.medium.echogenicity = 0;
  p.boundary_echo = 3;
  p.elevation_cuts = 1;
  p.slice_thickness = 0;
  p.fractional_bandwidth = 0.08;
  return p;
}

// A convex array: 60 deg sector, 50 mm radius of curvature, apex at (0, -50 mm).
BmodeParameters convex(BmodeParameters p = {}) {
  p.array = ProbeArray::convex;
  p.convex_radius = 0.05;
  p.sector_deg = 60;
  return p;
}

TEST(Bmode, ConvexImageIsTheSectorOfUnitSpeckle) {
  // Tissue everywhere: inside the sector unit-RMS speckle at every depth (the calibration holds on
  // the beam grid), outside it black.
  const ProbeGeometry probe;
  const BmodeSimulator sim(convex(speckle_only()), probe, 3);
  const BmodeFrame f = render_uniform(sim);
  ASSERT_EQ(f.image.rows(), 400);
  ASSERT_EQ(f.image.cols(), 267);
  // The beam grid: 400 samples along 384 beams (a pixel apart at mid-depth, 60 deg x 110 mm).
  EXPECT_EQ(sim.grid_rows(), 400);
  EXPECT_EQ(sim.grid_beams(), 384);
  double power_shallow = 0, power_deep = 0;
  int n_shallow = 0, n_deep = 0, lit_outside = 0;
  for (int r = 0; r < f.image.rows(); ++r)
    for (int c = 0; c < f.image.cols(); ++c) {
      const double x = -0.04 + (c + 0.5) * 3e-4, y = (r + 0.5) * 3e-4;
      const double angle = std::atan2(x, y + 0.05) * 180 / kPi, depth = std::hypot(x, y + 0.05) - 0.05;
      const double e2 = double(f.envelope(r, c)) * f.envelope(r, c);
      if ((std::abs(angle) > 30.5 && depth > 1e-3) || depth > 0.1201) lit_outside += f.image.pixels(r, c) > 0;
      if (std::abs(angle) < 25 && std::abs(x) < 0.035) {
        if (depth > 0.01 && depth < 0.04) power_shallow += e2, ++n_shallow;
        if (depth > 0.08 && depth < 0.11) power_deep += e2, ++n_deep;
      }
    }
  EXPECT_EQ(lit_outside, 0);
  // Unit speckle after the scan conversion too (its interpolation would darken it by ~5 %).
  std::printf("convex speckle power: %.3f at 1-4 cm, %.3f at 8-11 cm\n", power_shallow / n_shallow, power_deep / n_deep);
  EXPECT_NEAR(power_shallow / n_shallow, 1.0, 0.03);
  EXPECT_NEAR(power_deep / n_deep, 1.0, 0.03);
}

TEST(Bmode, ConvexSpecularLobeFollowsEachBeam) {
  // A circle about the convex array's centre of curvature meets every beam at normal incidence:
  // its echo is the same along the arc (the normal-incidence peak, boundary_echo, as the linear
  // array's on its axis), where a linear array, whose beams all run along +y, sees the arc 20 deg
  // off its axis dimmer (0.93).
  const BmodeParameters p = specular_lines_only();
  const ProbeGeometry probe;
  for (const double rho0 : {0.1, 0.13}) {  // 50 and 80 mm deep on the axis
    servo::Contour arc;
    const int n = 3600;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * kPi * k / n, b = 2 * kPi * (k + 0.5) / n;
      arc.points.emplace_back(rho0 * std::sin(a), -0.05 + rho0 * std::cos(a));
      arc.normals.emplace_back(std::sin(b), std::cos(b), 0);
    }
    const std::vector<servo::Section> cuts{servo::section_of(arc)};
    // The envelope's peak within 3 mm of the arc along the beam at `deg` from the apex.
    auto peak = [&](const BmodeFrame& f, double deg) {
      const double t = deg * kPi / 180;
      float best = 0;
      for (double rho = rho0 - 0.003; rho <= rho0 + 0.003; rho += 5e-5) {
        const int c = static_cast<int>(std::floor((rho * std::sin(t) + 0.04) / 3e-4));
        const int r = static_cast<int>(std::floor((rho * std::cos(t) - 0.05) / 3e-4));
        best = std::max(best, f.envelope(r, c));
      }
      return best;
    };
    const BmodeFrame fc = BmodeSimulator(convex(p), probe, 1).render(cuts, Eigen::Isometry3d::Identity(), 0);
    const BmodeFrame fl = BmodeSimulator(p, probe, 1).render(cuts, Eigen::Isometry3d::Identity(), 0);
    const double off = rho0 < 0.11 ? 20 : 12;  // off-axis beam still inside the 80 mm wide image
    std::printf("arc %.0f mm deep: convex %.2f at 0 deg, %.2f at %.0f deg; linear %.2f, %.2f\n", 1e3 * (rho0 - 0.05),
                peak(fc, 0), peak(fc, off), off, peak(fl, 0), peak(fl, off));
    // The same normal-incidence echo as the linear array's on the axis, and along the arc.
    EXPECT_NEAR(peak(fc, 0) / peak(fl, 0), 1.0, 0.03) << rho0;
    EXPECT_NEAR(peak(fc, off) / peak(fc, 0), 1.0, 0.03) << rho0;
    EXPECT_NEAR(peak(fl, 0), 3.0, 0.3) << rho0;
    // The linear array's beams meet the arc `off` deg from its normal: the |cos|^2 lobe, times the
    // longer path of the tilted line through each column (1 / cos) as far as the pulse is long
    // against the line's tilt across the lateral PSF: between cos^2 and cos.
    const double cos_off = std::cos(off * kPi / 180);
    EXPECT_GT(peak(fl, off) / peak(fl, 0), cos_off * cos_off - 0.02) << rho0;
    EXPECT_LT(peak(fl, off) / peak(fl, 0), cos_off + 0.02) << rho0;
  }
}

TEST(Bmode, ConvexAttenuationRunsAlongEachBeam) {
  // On the beams 20-28 deg off the axis the echo power falls by 2 alpha f0 dB per cm of path along
  // the beam (3.5 dB/cm), not per cm of depth below the face (which would give ~3.2 dB/cm of path).
  BmodeParameters p = convex(speckle_only());
  p.object.attenuation_db_cm_mhz = 0.5;
  p.medium = p.object;
  const BmodeSimulator sim(p, ProbeGeometry{}, 5);
  const BmodeFrame f = render_uniform(sim);
  std::vector<double> power(120, 0);
  std::vector<int> count(120, 0);
  for (int r = 0; r < f.envelope.rows(); ++r)
    for (int c = 0; c < f.envelope.cols(); ++c) {
      const double x = -0.04 + (c + 0.5) * 3e-4, y = (r + 0.5) * 3e-4;
      const double angle = std::abs(std::atan2(x, y + 0.05)) * 180 / kPi;
      const int bin = static_cast<int>((std::hypot(x, y + 0.05) - 0.05) / 1e-3);  // mm of path
      if (angle < 20 || angle > 28 || bin < 5 || bin >= 120) continue;
      power[bin] += double(f.envelope(r, c)) * f.envelope(r, c), ++count[bin];
    }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (int b = 0; b < 120; ++b) {
    if (count[b] < 50) continue;
    const double x = (b + 0.5) * 0.1, y = 10 * std::log10(power[b] / count[b]);
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
  }
  ASSERT_GT(n, 40);
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_NEAR(slope, -2 * 0.5 * 3.5, 0.15) << "measured " << slope;
  std::printf("convex attenuation along the beams: %.3f dB/cm\n", slope);
}

TEST(Bmode, SnakeOnAConvexImageIsUnbiased) {
  // The default phantom seen by the convex array: the snake on the scan-converted image as good as
  // on the linear one (mean within a pixel, no bias), on the axis and 17 deg off it (a disc at
  // x = 25, y = 30 mm), where a misplaced scan conversion would shift the whole outline.
  for (const double xc : {0.0, 0.025}) {
    const SnakeOnDisc r = snake_on_disc(convex(), 21, 1, xc, xc == 0 ? 0.055 : 0.03);
    EXPECT_EQ(r.result.status, servo::SnakeStatus::ok) << xc;
    EXPECT_LT(r.mean, 3e-4) << xc;
    EXPECT_LT(std::abs(r.bias), 1.5e-4) << xc;
    EXPECT_LT(r.centroid.norm(), 1e-4) << xc << ": centroid off by " << r.centroid.transpose();
  }
}

// A linear array steered by `deg` (towards +x), and compounding over +-max_deg.
BmodeParameters steered(double deg, BmodeParameters p = speckle_only()) {
  p.steering_deg = deg;
  return p;
}
BmodeParameters compounded(int angles, double max_deg, BmodeParameters p = {}) {
  p.compound_angles = angles;
  p.compound_max_deg = max_deg;
  return p;
}

// Whether the image point (x, y) [m] of the 80 x 120 mm probe lies in the parallelogram that beams
// steered `deg` sweep, `inset` inside its edges (negative: outside them).
bool in_parallelogram(double x, double y, double deg, double inset) {
  const double t = std::tan(deg * kPi / 180);
  return x - y * t > -0.04 + inset && x - y * t < 0.04 - inset && y > inset && y < 0.12 - inset;
}

TEST(Bmode, SteeredImageIsUnitSpeckleInItsParallelogram) {
  // Tissue everywhere, beams tilted 12 deg: the face's beams sweep a parallelogram; inside it unit
  // speckle at every depth (the calibration holds on the sheared grid), outside it black.
  const double deg = 12;
  const BmodeSimulator sim(steered(deg), ProbeGeometry{}, 3);
  EXPECT_EQ(sim.grid_beams(), 261);  // 80 mm cos 12 deg / 0.3 mm
  EXPECT_EQ(sim.grid_rows(), 409);   // 120 mm / cos 12 deg / 0.3 mm
  // Sample (r, c)'s point (r + 1/2) h along the tilted beam c.
  const Eigen::Vector2d q = sim.grid_point(100, 0);
  EXPECT_NEAR(q.y(), 100.5 * 3e-4 * std::cos(deg * kPi / 180), 1e-12);
  const BmodeFrame f = render_uniform(sim);
  double shallow = 0, deep = 0;
  int n_shallow = 0, n_deep = 0, lit_outside = 0;
  for (int r = 0; r < f.image.rows(); ++r)
    for (int c = 0; c < f.image.cols(); ++c) {
      const double x = -0.04 + (c + 0.5) * 3e-4, y = (r + 0.5) * 3e-4;
      const double e2 = double(f.envelope(r, c)) * f.envelope(r, c);
      if (!in_parallelogram(x, y, deg, -6e-4)) lit_outside += f.image.pixels(r, c) > 0;
      if (!in_parallelogram(x, y, deg, 4e-3)) continue;
      if (y > 0.01 && y < 0.04) shallow += e2, ++n_shallow;
      if (y > 0.08 && y < 0.11) deep += e2, ++n_deep;
    }
  std::printf("steered speckle power: %.3f at 1-4 cm, %.3f at 8-11 cm\n", shallow / n_shallow, deep / n_deep);
  EXPECT_EQ(lit_outside, 0);
  EXPECT_GT(n_deep, 10000);
  EXPECT_NEAR(shallow / n_shallow, 1.0, 0.03);
  EXPECT_NEAR(deep / n_deep, 1.0, 0.03);
}

TEST(Bmode, SteeredSpecularLobeFollowsTheTilt) {
  // A flat boundary 50 mm deep whose normal is tilted 12 deg from +y: beams steered 12 deg meet it
  // at normal incidence (boundary_echo), unsteered beams at 12 deg (the cos^2 lobe and the line's
  // tilt across the PSF: between cos^2 and cos of 12 deg), beams steered -12 deg at 24 deg.
  const BmodeParameters p = specular_lines_only();
  const double t = 12 * kPi / 180;
  const Eigen::Vector2d normal(-std::sin(t), -std::cos(t)), along(std::cos(t), -std::sin(t));
  const Eigen::Vector2d centre(0, 0.05);
  servo::Contour half;  // a 60 mm wide slab below the line, normals outward
  const Eigen::Vector2d a = centre - 0.03 * along, b = centre + 0.03 * along;
  half.points = {a, a - 0.02 * normal, b - 0.02 * normal, b};
  const Eigen::Vector3d n3(normal.x(), normal.y(), 0);
  half.normals = {-Eigen::Vector3d(along.x(), along.y(), 0), -n3, Eigen::Vector3d(along.x(), along.y(), 0), n3};
  const std::vector<servo::Section> cuts{servo::section_of(half)};
  auto peak = [&](double deg) {
    const BmodeFrame f = BmodeSimulator(steered(deg, p), ProbeGeometry{}, 1).render(cuts, Eigen::Isometry3d::Identity(), 0);
    float best = 0;  // over the line's middle 20 mm
    for (double s = -0.01; s <= 0.01; s += 3e-4)
      for (double d = -0.003; d <= 0.003; d += 5e-5) {
        const Eigen::Vector2d q = centre + s * along + d * normal;
        best = std::max(best, f.envelope(static_cast<int>(q.y() / 3e-4), static_cast<int>((q.x() + 0.04) / 3e-4)));
      }
    return best;
  };
  const double facing = peak(12), straight = peak(0), away = peak(-12);
  std::printf("tilted line: steered 12 deg %.2f, unsteered %.2f, steered -12 deg %.2f\n", facing, straight, away);
  EXPECT_NEAR(facing, 3.0, 0.3);
  const double c1 = std::cos(t), c2 = std::cos(2 * t);
  EXPECT_GT(straight / facing, c1 * c1 - 0.02);
  EXPECT_LT(straight / facing, c1 + 0.02);
  EXPECT_GT(away / facing, c2 * c2 - 0.03);
  EXPECT_LT(away / facing, c2 + 0.02);
}

// The correlation of two frames' intensities over the pixels every steering in +-12 deg covers.
double common_correlation(const BmodeFrame& a, const BmodeFrame& b) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  long n = 0;
  for (int r = 0; r < a.envelope.rows(); ++r)
    for (int c = 0; c < a.envelope.cols(); ++c) {
      const double x = -0.04 + (c + 0.5) * 3e-4, y = (r + 0.5) * 3e-4;
      if (!in_parallelogram(x, y, 12, 4e-3) || !in_parallelogram(x, y, -12, 4e-3)) continue;
      const double i = double(a.envelope(r, c)) * a.envelope(r, c), j = double(b.envelope(r, c)) * b.envelope(r, c);
      sa += i, sb += j, saa += i * i, sbb += j * j, sab += i * j, ++n;
    }
  const double ma = sa / n, mb = sb / n;
  return (sab / n - ma * mb) / std::sqrt((saa / n - ma * ma) * (sbb / n - mb * mb));
}

TEST(Bmode, CompoundingAveragesDecorrelatedSpeckle) {
  // The same scatterers seen along beams steered apart: the speckle decorrelates with the angle
  // (the two-way carrier phase and the PSF's orientation change), so the compound of 5 angles over
  // +-10 deg has its intensity contrast (std / mean: 1 for fully developed speckle) below 1, its
  // mean intensity still the unit speckle's. Measured: intensity correlation 0.81 at 2.5 deg, 0.55
  // at 5, 0.31 at 10, 0.18 at 20 (the floor is the near field, where F = 1 and the PSF's lateral
  // band is widest: the k-space shift 2 k sin(angle) decorrelates a band of width ~k / F); the
  // compound's contrast 0.65, i.e. 2.4 independent looks of the 5.
  const ProbeGeometry probe;
  const BmodeFrame f0 = render_uniform(BmodeSimulator(steered(0), probe, 4));
  const double c5 = common_correlation(f0, render_uniform(BmodeSimulator(steered(5), probe, 4)));
  const double c10 = common_correlation(f0, render_uniform(BmodeSimulator(steered(10), probe, 4)));
  const BmodeFrame fc = render_uniform(BmodeSimulator(compounded(5, 10, speckle_only()), probe, 4));
  double s = 0, ss = 0;
  long n = 0;
  for (int r = 0; r < fc.envelope.rows(); ++r)
    for (int c = 0; c < fc.envelope.cols(); ++c) {
      const double x = -0.04 + (c + 0.5) * 3e-4, y = (r + 0.5) * 3e-4;
      if (!in_parallelogram(x, y, 10, 4e-3) || !in_parallelogram(x, y, -10, 4e-3)) continue;
      const double i = double(fc.envelope(r, c)) * fc.envelope(r, c);
      s += i, ss += i * i, ++n;
    }
  const double mean = s / n, contrast = std::sqrt(ss / n - mean * mean) / mean;
  std::printf("speckle correlation with the unsteered frame: %.3f at 5 deg, %.3f at 10 deg; "
              "5-angle compound: mean intensity %.3f, contrast %.3f (1 / sqrt(5) = %.3f)\n",
              c5, c10, mean, contrast, 1 / std::sqrt(5.0));
  EXPECT_LT(c10, c5);
  EXPECT_LT(c5, 0.7);
  EXPECT_LT(c10, 0.45);
  EXPECT_NEAR(mean, 1.0, 0.03);
  EXPECT_LT(contrast, 0.75);
  EXPECT_GT(contrast, 1 / std::sqrt(5.0) - 0.02);  // five looks at most
}

TEST(Bmode, ACompoundAveragesTheLooksEachPixelHas) {
  // Steered 5 deg, 3 angles over +-5 deg: frames at 0, 5 and 10 deg. The bottom-left corner
  // outside the 5 deg frame's parallelogram is seen by the unsteered frame alone: unit speckle
  // there too, neither dimmed by the frames that miss it nor dropped because its frame is unsteered.
  const BmodeFrame f = render_uniform(BmodeSimulator(compounded(3, 5, steered(5)), ProbeGeometry{}, 6));
  double corner = 0, middle = 0;
  int n_corner = 0, n_middle = 0;
  for (int r = 0; r < f.envelope.rows(); ++r)
    for (int c = 0; c < f.envelope.cols(); ++c) {
      const double x = -0.04 + (c + 0.5) * 3e-4, y = (r + 0.5) * 3e-4;
      const double e2 = double(f.envelope(r, c)) * f.envelope(r, c);
      if (y > 0.06 && !in_parallelogram(x, y, 5, -1e-3) && x > -0.039) corner += e2, ++n_corner;
      if (in_parallelogram(x, y, 10, 4e-3) && in_parallelogram(x, y, 0, 4e-3)) middle += e2, ++n_middle;
    }
  std::printf("compound 0/5/10 deg: unit speckle %.3f where all three look, %.3f where only 0 deg does (%d pixels)\n",
              middle / n_middle, corner / n_corner, n_corner);
  ASSERT_GT(n_corner, 2000);
  EXPECT_NEAR(middle / n_middle, 1.0, 0.03);
  EXPECT_NEAR(corner / n_corner, 1.0, 0.1);
}

TEST(Bmode, SnakeOnACompoundedImageErrsLess) {
  // The default phantom, one frame against the 5-angle compound: the snake's rays err less where
  // the speckle is averaged, without a bias.
  const SnakeOnDisc one = snake_on_disc(BmodeParameters{}, 21);
  const SnakeOnDisc five = snake_on_disc(compounded(5, 10), 21);
  EXPECT_EQ(five.result.status, servo::SnakeStatus::ok);
  EXPECT_LT(five.mean, 0.75 * one.mean);
  EXPECT_LT(std::abs(five.bias), 1e-4);
  EXPECT_LT(five.centroid.norm(), 1e-4);
}

TEST(Bmode, TheFieldOfViewIsWhatTheBeamsReach) {
  // shows() is exactly the lit part of the image: every pixel centre of a uniform-tissue frame is
  // shown iff it has an echo, for the linear, convex and steered grids.
  const ProbeGeometry probe;
  for (const BmodeParameters& p : {speckle_only(), convex(speckle_only()), steered(12)}) {
    const BmodeSimulator sim(p, probe, 2);
    const BmodeFrame f = render_uniform(sim);
    int disagree = 0, shown = 0;
    for (int r = 0; r < f.envelope.rows(); ++r)
      for (int c = 0; c < f.envelope.cols(); ++c) {
        const bool lit = f.envelope(r, c) > 0, in = sim.shows(Eigen::Vector2d(-0.04 + (c + 0.5) * 3e-4, (r + 0.5) * 3e-4));
        disagree += lit != in, shown += in;
      }
    EXPECT_EQ(disagree, 0) << probe_array_name(p.array) << " steered " << p.steering_deg;
    EXPECT_GT(shown, 50000);
  }
  // A disc in the top corner: inside the rectangle, outside the convex sector (its beams reach
  // +-30 deg from the apex 50 mm behind the face; the disc is 34 deg off the axis).
  const servo::Section corner = disc(0.0025, 0.004, 72, -0.037);
  EXPECT_TRUE(section_in_view(corner, probe));
  EXPECT_TRUE(BmodeSimulator(speckle_only(), probe, 2).section_in_view(corner));
  EXPECT_FALSE(BmodeSimulator(convex(speckle_only()), probe, 2).section_in_view(corner));
  EXPECT_TRUE(BmodeSimulator(convex(speckle_only()), probe, 2).section_in_view(disc(0.01, 0.05)));
  EXPECT_FALSE(BmodeSimulator(speckle_only(), probe, 2).shows(Eigen::Vector2d(0.041, 0.05)));
}

}  // namespace
}  // namespace usvs::sim
