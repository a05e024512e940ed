#include "sim/imaging/bmode_parameters.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "sim/core/input_error.h"

namespace usvs::sim {
namespace {
constexpr double kFwhmPerSigma = 2.3548200450309493;  // 2 sqrt(2 ln 2)
}  // namespace

void validate(const BmodeParameters& p, const std::string& file, const std::string& prefix, double pixel_size) {
  auto check = [&](bool ok, const std::string& field, double value, const char* expected) {
    if (!ok) throw InputError(file, prefix.empty() ? field : prefix + "." + field, InputError::number(value), expected);
  };
  check(p.centre_frequency_hz >= 5e5 && p.centre_frequency_hz <= 5e7, "centre_frequency_hz", p.centre_frequency_hz, "a frequency in [0.5, 50] MHz");
  check(p.fractional_bandwidth > 0.05 && p.fractional_bandwidth <= 2, "fractional_bandwidth", p.fractional_bandwidth, "a number in (0.05, 2]");
  check(p.speed_of_sound >= 1000 && p.speed_of_sound <= 4000, "speed_of_sound", p.speed_of_sound, "a speed in [1000, 4000] m/s");
  check(p.aperture > 1e-3 && p.aperture <= 0.1, "aperture", p.aperture, "a length in (1 mm, 10 cm]");
  check(p.min_f_number > 0.2 && p.min_f_number <= 10, "min_f_number", p.min_f_number, "a number in (0.2, 10]");
  check(p.slice_thickness >= 0 && p.slice_thickness <= 0.02, "slice_thickness", p.slice_thickness, "a length in [0, 2 cm]");
  check(p.elevation_cuts >= 1 && p.elevation_cuts <= 32, "elevation_cuts", p.elevation_cuts, "an integer in [1, 32]");
  check(p.elevation_extent >= 0.25 && p.elevation_extent <= 4, "elevation_extent", p.elevation_extent, "a number in [0.25, 4] (slice thicknesses)");
  check(p.elevation_focus_depth >= 0 && p.elevation_focus_depth <= 0.5, "elevation_focus_depth", p.elevation_focus_depth, "a depth in [0, 0.5] m (0: no focus)");
  check(p.speckle_samples_per_cut >= 1 && p.speckle_samples_per_cut <= 16, "speckle_samples_per_cut", p.speckle_samples_per_cut, "an integer in [1, 16]");
  check(p.scatterer_spacing >= 2e-5 && p.scatterer_spacing <= 5e-3, "scatterer_spacing", p.scatterer_spacing, "a length in [0.02, 5] mm");
  for (const auto* t : {&p.object, &p.medium}) {
    const char* name = t == &p.object ? "object" : "medium";
    check(t->echogenicity >= 0 && t->echogenicity <= 100, std::string(name) + ".echogenicity", t->echogenicity, "a number in [0, 100]");
    check(t->attenuation_db_cm_mhz >= 0 && t->attenuation_db_cm_mhz <= 20, std::string(name) + ".attenuation_db_cm_mhz", t->attenuation_db_cm_mhz, "a number in [0, 20]");
    check(t->impedance_mrayl > 1e-4 && t->impedance_mrayl <= 100, std::string(name) + ".impedance_mrayl", t->impedance_mrayl, "a number in (0, 100]");
  }
  for (size_t i = 0; i < p.structures.size(); ++i) {
    const TissueProperties& t = p.structures[i];
    const std::string name = "structures[" + std::to_string(i) + "].tissue";
    check(t.echogenicity >= 0 && t.echogenicity <= 100, name + ".echogenicity", t.echogenicity, "a number in [0, 100]");
    check(t.attenuation_db_cm_mhz >= 0 && t.attenuation_db_cm_mhz <= 50, name + ".attenuation_db_cm_mhz", t.attenuation_db_cm_mhz, "a number in [0, 50]");
    check(t.impedance_mrayl > 1e-5 && t.impedance_mrayl <= 100, name + ".impedance_mrayl", t.impedance_mrayl, "a number in (1e-05, 100]");
  }
  check(p.structures.size() <= 16, "structures", static_cast<double>(p.structures.size()), "at most 16 structures");
  check(p.reflection_echo >= 0 && p.reflection_echo <= 10000, "reflection_echo", p.reflection_echo, "a number in [0, 10000]");
  check(p.boundary_echo >= 0 && p.boundary_echo <= 1000, "boundary_echo", p.boundary_echo, "a number in [0, 1000]");
  check(p.specular_exponent >= 0 && p.specular_exponent <= 100, "specular_exponent", p.specular_exponent, "a number in [0, 100]");
  check(p.tgc_db_cm_mhz >= 0 && p.tgc_db_cm_mhz <= 20, "tgc_db_cm_mhz", p.tgc_db_cm_mhz, "a number in [0, 20]");
  check(p.noise_floor >= 0 && p.noise_floor <= 100, "noise_floor", p.noise_floor, "a number in [0, 100]");
  check(p.dynamic_range_db >= 10 && p.dynamic_range_db <= 120, "dynamic_range_db", p.dynamic_range_db, "a number in [10, 120]");
  check(p.max_db >= -60 && p.max_db <= 120, "max_db", p.max_db, "a number in [-60, 120]");
  check(p.convex_radius >= 5e-3 && p.convex_radius <= 0.5, "convex_radius", p.convex_radius, "a length in [5 mm, 50 cm]");
  check(p.sector_deg > 0 && p.sector_deg <= 150, "sector_deg", p.sector_deg, "an angle in (0, 150] deg");
  check(std::abs(p.steering_deg) <= 30, "steering_deg", p.steering_deg, "an angle in [-30, 30] deg");
  check(p.compound_angles >= 1 && p.compound_angles <= 15 && p.compound_angles % 2 == 1, "compound_angles",
        p.compound_angles, "an odd integer in [1, 15]");
  check(p.compound_max_deg >= 0 && p.compound_max_deg <= 30, "compound_max_deg", p.compound_max_deg, "an angle in [0, 30] deg");
  check(p.compound_angles == 1 || p.compound_max_deg > 0, "compound_max_deg", p.compound_max_deg,
        "an angle > 0 with compound_angles > 1 (frames steered apart)");
  {
    // The steering the image model represents. A beam steered by theta sees the scatterer field
    // at the spatial frequency 2 sin(theta) / lambda across it (the carrier phase against the
    // unsteered beam): it must lie within the lattice's band, 1 / (2 scatterer_spacing), or the
    // frame sees only the trilinear interpolation's images of lower frequencies; and along a grid
    // row (beams h / cos apart, a phase step of 2 k h tan) the pixels must sample it.
    const double wavelength = p.speed_of_sound / p.centre_frequency_hz;
    double limit = std::asin(std::min(1.0, wavelength / (4 * p.scatterer_spacing)));
    if (pixel_size > 0) limit = std::min(limit, std::atan(wavelength / (4 * pixel_size)));
    limit = std::min(30.0, limit * 180 / std::numbers::pi);
    const bool compound = p.compound_angles > 1;
    char expected[256];
    std::snprintf(expected, sizeof expected,
                  "|steering_deg|%s within %.1f deg, the widest steering the scatterer lattice (asin(wavelength / 4 "
                  "scatterer_spacing))%s represents",
                  compound ? " + compound_max_deg" : "", limit, pixel_size > 0 ? " and the pixels (atan(wavelength / 4 pixels))" : "");
    check(std::abs(p.steering_deg) + (compound ? p.compound_max_deg : 0) <= limit + 1e-9, compound ? "compound_max_deg" : "steering_deg",
          compound ? p.compound_max_deg : p.steering_deg, expected);
  }
  if (p.array != ProbeArray::linear) {
    check(p.steering_deg == 0, "steering_deg", p.steering_deg, "0 with a convex array (steering is a linear array's)");
    check(p.compound_angles == 1, "compound_angles", p.compound_angles, "1 with a convex array (compounding steers a linear array)");
  }
}

const std::vector<std::string>& tissue_preset_names() {
  static const std::vector<std::string> names{"soft_tissue", "fat", "blood", "bone", "gas", "water"};
  return names;
}

std::optional<TissueProperties> tissue_preset(const std::string& name) {
  // {echogenicity, attenuation [dB/(cm MHz)], impedance [MRayl]}
  if (name == "soft_tissue") return TissueProperties{1.0, 0.5, 1.63};
  if (name == "fat") return TissueProperties{1.0, 0.6, 1.38};
  if (name == "blood") return TissueProperties{0.0, 0.18, 1.61};
  if (name == "bone") return TissueProperties{1.0, 20.0, 7.8};
  if (name == "gas") return TissueProperties{0.0, 12.0, 4e-4};
  if (name == "water") return TissueProperties{0.0, 0.002, 1.48};
  return std::nullopt;
}

double reflection_coefficient(const TissueProperties& a, const TissueProperties& b) {
  return (b.impedance_mrayl - a.impedance_mrayl) / (b.impedance_mrayl + a.impedance_mrayl);
}

const std::vector<std::string>& probe_array_names() {
  static const std::vector<std::string> names{"linear", "convex"};
  return names;
}

const char* probe_array_name(ProbeArray array) { return probe_array_names()[static_cast<int>(array)].c_str(); }

ProbeArray probe_array_from_name(const std::string& name) {
  return name == probe_array_names()[1] ? ProbeArray::convex : ProbeArray::linear;
}

double axial_fwhm(const BmodeParameters& p) {
  return 0.883 * p.speed_of_sound / (2 * p.fractional_bandwidth * p.centre_frequency_hz);
}

double lateral_fwhm(const BmodeParameters& p, double depth) {
  const double wavelength = p.speed_of_sound / p.centre_frequency_hz;
  return wavelength * std::max(depth / p.aperture, p.min_f_number);
}

double elevation_fwhm(const BmodeParameters& p, double depth) {
  if (!(p.elevation_focus_depth > 0)) return p.slice_thickness;
  const double sigma = p.slice_thickness / kFwhmPerSigma;
  const double rayleigh = 4 * std::numbers::pi * sigma * sigma * p.centre_frequency_hz / p.speed_of_sound;
  const double off = (depth - p.elevation_focus_depth) / std::max(rayleigh, 1e-12);
  return p.slice_thickness * std::sqrt(1 + off * off);
}

EdgeBlur edge_blur(const BmodeParameters& p) {
  const double to_sigma = 1 / (kFwhmPerSigma * std::numbers::sqrt2);
  // lateral_fwhm is constant up to the depth aperture * min_f_number and proportional beyond it.
  const double knee = p.aperture * p.min_f_number;
  return {axial_fwhm(p) * to_sigma, lateral_fwhm(p, knee) / knee * to_sigma, lateral_fwhm(p, 0) * to_sigma};
}

}  // namespace usvs::sim
