// The B-mode image model's parameters (sim/imaging/bmode.h draws the image from them): the
// transducer array, the pulse and its point spread function, the tissues' acoustic properties,
// the display. Units: SI (m, Hz, m/s); attenuation in dB/(cm MHz) and impedances in MRayl as the
// literature quotes them. Defaults: the paper's phantom (gelatin object in water, section VI-E)
// seen by a 3.5 MHz abdominal probe.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace usvs::sim {

// One tissue class of the label map.
struct TissueProperties {
  // Backscatter amplitude relative to unit-echogenicity speckle (dimensionless; 0: anechoic).
  double echogenicity = 1.0;
  // Attenuation slope [dB/(cm MHz)]: soft tissue ~0.5, gelatin phantoms 0.1-0.6, water ~0.002
  // (Szabo, Diagnostic Ultrasound Imaging, 2nd ed. 2014, table 4.1; Culjat et al. 2010, UMB 36(6)).
  double attenuation_db_cm_mhz = 0.5;
  // Acoustic impedance [MRayl]: water 1.48, gelatin ~1.52-1.60, soft tissue 1.63 (Szabo table B.1).
  double impedance_mrayl = 1.6;
};

// Named tissues, as the literature quotes them (Szabo 2014, tables 4.1 and B.1; Culjat et al.
// 2010, UMB 36(6)): soft_tissue, fat, blood (anechoic), bone (cortical: a strong reflector that
// attenuates ~20 dB/(cm MHz), so it shadows what lies behind it), gas (air: |Gamma| ~ 1, nothing
// passes), water. Echogenicity is relative to unit speckle, a display choice: the presets' are the
// typical look (blood and gas anechoic, tissues 1).
const std::vector<std::string>& tissue_preset_names();
std::optional<TissueProperties> tissue_preset(const std::string& name);
// The amplitude reflection coefficient (Z2 - Z1) / (Z2 + Z1) of a boundary from tissue a into b.
double reflection_coefficient(const TissueProperties& a, const TissueProperties& b);

// The transducer array's geometry (BmodeParameters::array).
enum class ProbeArray { linear, convex };
const char* probe_array_name(ProbeArray array);
// Every array's name, in enum order (for the callers' checks of a user's choice).
const std::vector<std::string>& probe_array_names();
// The array named `name` (one of probe_array_names(); any other is linear).
ProbeArray probe_array_from_name(const std::string& name);

struct BmodeParameters {
  ProbeArray array = ProbeArray::linear;  // linear: the binary image's rectangular field of view
  double convex_radius = 0.05;         // convex: radius of curvature of the face [m] (apex at y = -radius)
  double sector_deg = 60;              // convex: the sector's angle [deg] (beams at its centre and +-(sector - one beam spacing)/2)
  double steering_deg = 0;             // linear: every beam tilted by this from +y towards +x [deg]
  int compound_angles = 1;             // linear: steered frames compounded (odd; 1: no compounding)
  double compound_max_deg = 10;        // ... the outermost ones' steering from steering_deg [deg]
  double centre_frequency_hz = 3.5e6;  // f0: 2-5 MHz abdominal probe
  double fractional_bandwidth = 0.6;   // -6 dB pulse-echo bandwidth / f0 (typical 0.5-0.8)
  double speed_of_sound = 1540;        // c [m/s], soft tissue (the scanner's assumption)
  double aperture = 0.02;              // active receive aperture [m] (dynamic focusing)
  double min_f_number = 1.0;           // near-field limit of the receive F-number
  double slice_thickness = 0.003;      // elevational beam FWHM [m] (2-4 mm at 3.5 MHz)
  int elevation_cuts = 3;              // parallel label cuts across the sampled elevation
  int speckle_samples_per_cut = 2;     // scatterer-field elevations per cut (<= lattice spacing apart)
  // The sampled elevation, in slice thicknesses: the cuts span +-elevation_extent * FWHM / 2 of the
  // Gaussian beam profile. 1 (+-FWHM/2, +-1.18 sigma) leaves out the profile's tails, so speckle
  // decorrelates out of plane faster than a Gaussian beam's (intensity correlation 0.52 at 1 mm
  // of a 3 mm beam, against exp(-d^2 / 2 sigma^2) = 0.74); 2.2 (+-2.6 sigma) follows the closed
  // form, with cuts and samples enough to keep the samples <= scatterer_spacing apart (e.g. 5 x 3).
  double elevation_extent = 1.0;
  // The elevation lens's focal depth [m]: 0, a slice of slice_thickness at every depth; > 0, a
  // Gaussian beam whose FWHM is slice_thickness at this depth and widens away from it
  // (elevation_fwhm). The cuts then span the widest depth's profile: raise elevation_cuts (or
  // speckle_samples_per_cut) to keep the samples <= scatterer_spacing apart.
  double elevation_focus_depth = 0;
  double scatterer_spacing = 5e-4;     // lattice of the scatterer field [m], object frame
  TissueProperties object{1.0, 0.5, 1.60};    // gelatin with scatterers (the paper's phantom)
  TissueProperties medium{0.0, 0.002, 1.48};  // water: anechoic
  double boundary_echo = 3.0;          // the object's specular peak envelope at normal incidence (x unit speckle RMS)
  // Other tissues in the image (vessels, bone, gas), each a label of its own painted over the
  // object's in this order; their sections are BmodeCuts::structures. Their boundaries echo
  // reflection_echo * |Gamma| against the medium, and shadow what lies behind them by the two-way
  // transmission (1 - Gamma^2) at every boundary and their attenuation.
  std::vector<TissueProperties> structures;
  // Specular peak envelope of a boundary of |Gamma| = 1 at normal incidence (x unit speckle RMS):
  // 77 makes the phantom's gelatin/water boundary (|Gamma| = 0.039) echo its boundary_echo, 3.
  double reflection_echo = 77.0;
  double specular_exponent = 2.0;      // lobe of |cos theta|^n (Burger et al. 2013)
  // Time-gain compensation's assumed attenuation [dB/(cm MHz)]: set for the water tank (0.5, the
  // soft-tissue preset, would brighten the phantom by 17 dB at 5 cm of water).
  double tgc_db_cm_mhz = 0.002;
  double noise_floor = 0.03;           // electronic noise RMS (x unit speckle RMS), new every frame
  // Where the electronic noise enters: false, after the time-gain compensation (a display floor,
  // the same at every depth); true, before it, as a receiver's does, so that the TGC amplifies it
  // with depth and the image fades into noise at the penetration depth
  // ln(1 / noise_floor) / (2 alpha_tgc f0) (alpha_tgc f0 in nepers per metre), where the
  // compensated echo falls to the noise.
  bool noise_before_tgc = false;
  double dynamic_range_db = 50;        // log compression (40-60 dB on scanners)
  double max_db = 25;                  // envelope level (dB re unit speckle RMS) shown as 255
};

// Throws usvs::InputError naming `file` and `prefix`.field for an inadmissible value. With the
// probe's pixel size, also the steering the pixels can sample.
void validate(const BmodeParameters& p, const std::string& file, const std::string& prefix, double pixel_size = 0);

// The PSF's -6 dB widths of a probe with parameters p [m]: axial 0.883 c / (2 B), lateral
// lambda * max(depth / aperture, min_f_number) (the header's PSF model).
double axial_fwhm(const BmodeParameters& p);
double lateral_fwhm(const BmodeParameters& p, double depth);

// The elevational beam's FWHM at depth y [m]: slice_thickness without a focus; with one, a
// Gaussian beam's pulse-echo profile, slice_thickness * sqrt(1 + ((y - focus) / z_R)^2), z_R =
// 4 pi sigma^2 / lambda the Rayleigh range of its one-way waist w0 = 2 sigma (sigma =
// slice_thickness / 2.355; Siegman, Lasers, 1986, ch. 17): 46 mm at 3 mm and 3.5 MHz.
double elevation_fwhm(const BmodeParameters& p, double depth);

// The mean echo intensity's blur across an ideal edge: the standard deviation of |PSF|^2, the PSF's
// FWHM / (2 sqrt(2 ln 2) sqrt(2)) (speckle's mean intensity is the tissue map blurred by |PSF|^2),
// axially, and laterally in lateral_fwhm's two regimes: per metre of depth, and its near-field
// floor. The snake's likelihood locator is told these (servo::PolarSnakeSettings::axial_blur,
// lateral_blur_per_depth, min_lateral_blur).
struct EdgeBlur {
  double axial = 0;              // m
  double lateral_per_depth = 0;  // m per m of depth
  double min_lateral = 0;        // m
};
EdgeBlur edge_blur(const BmodeParameters& p);

}  // namespace usvs::sim
