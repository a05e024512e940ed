#include "bench/scene/bmode_settings.h"

#include <type_traits>
#include <vector>

#include "sim/core/input_error.h"

namespace usvs::bench {

namespace {


using B = BmodeSensingSettings;

// A tissue's three properties under `block` (object or medium).
#define USVS_TISSUE(block, what)                                                                                     \
  {.key = "bmode." #block ".echogenicity", .kind = FieldKind::number,                                                \
   .doc = what ": backscatter amplitude relative to unit speckle (0: anechoic)", .low = 0, .high = 100,              \
   USVS_FIELD_MEMBER(B, image.block.echogenicity)},                                                                        \
  {.key = "bmode." #block ".attenuation_db_cm_mhz", .kind = FieldKind::number, .unit = "dB/(cm MHz)",                \
   .doc = what ": attenuation slope", .low = 0, .high = 20, USVS_FIELD_MEMBER(B, image.block.attenuation_db_cm_mhz)},      \
  {.key = "bmode." #block ".impedance_mrayl", .kind = FieldKind::number, .unit = "MRayl",                            \
   .doc = what ": acoustic impedance", .low = 1e-4, .high = 100, .low_open = true,                                   \
   USVS_FIELD_MEMBER(B, image.block.impedance_mrayl)}

std::vector<Field<B>> bmode_fields() {
  using K = FieldKind;
  return {
      {.key = "bmode.array", .kind = K::choice, .doc = "linear (the binary image's rectangle) or convex (a sector)",
       .choices = sim::probe_array_names(),
       .get_choice = [](const B& c) -> std::string { return sim::probe_array_name(c.image.array); },
       .set_choice = [](B& c, const std::string& v) { c.image.array = sim::probe_array_from_name(v); }},
      {.key = "bmode.convex_radius", .kind = K::number, .unit = "m", .doc = "convex: the face's radius of curvature",
       .low = 5e-3, .high = 0.5, USVS_FIELD_MEMBER(B, image.convex_radius)},
      {.key = "bmode.sector_deg", .kind = K::number, .unit = "deg", .doc = "convex: the sector's angle", .low = 0,
       .high = 150, .low_open = true, USVS_FIELD_MEMBER(B, image.sector_deg)},
      {.key = "bmode.steering_deg", .kind = K::number, .unit = "deg", .doc = "linear: every beam tilted from +y towards +x",
       .low = -30, .high = 30, USVS_FIELD_MEMBER(B, image.steering_deg)},
      {.key = "bmode.compound_angles", .kind = K::integer, .doc = "linear: steered frames compounded (odd; 1: none)",
       .low = 1, .high = 15, USVS_FIELD_MEMBER(B, image.compound_angles)},
      {.key = "bmode.compound_max_deg", .kind = K::number, .unit = "deg",
       .doc = "the outermost compounded frames' steering from steering_deg", .low = 0, .high = 30,
       USVS_FIELD_MEMBER(B, image.compound_max_deg)},
      {.key = "bmode.centre_frequency_hz", .kind = K::number, .unit = "Hz", .doc = "f0 (2-5 MHz: an abdominal probe)",
       .low = 5e5, .high = 5e7, USVS_FIELD_MEMBER(B, image.centre_frequency_hz)},
      {.key = "bmode.fractional_bandwidth", .kind = K::number, .doc = "-6 dB pulse-echo bandwidth over f0", .low = 0.05,
       .high = 2, .low_open = true, USVS_FIELD_MEMBER(B, image.fractional_bandwidth)},
      {.key = "bmode.speed_of_sound", .kind = K::number, .unit = "m/s", .doc = "the scanner's assumed c", .low = 1000,
       .high = 4000, USVS_FIELD_MEMBER(B, image.speed_of_sound)},
      {.key = "bmode.aperture", .kind = K::number, .unit = "m", .doc = "active receive aperture (dynamic focusing)",
       .low = 1e-3, .high = 0.1, .low_open = true, USVS_FIELD_MEMBER(B, image.aperture)},
      {.key = "bmode.min_f_number", .kind = K::number, .doc = "near-field limit of the receive F-number", .low = 0.2,
       .high = 10, .low_open = true, USVS_FIELD_MEMBER(B, image.min_f_number)},
      {.key = "bmode.slice_thickness", .kind = K::number, .unit = "m", .doc = "elevational beam FWHM", .low = 0,
       .high = 0.02, USVS_FIELD_MEMBER(B, image.slice_thickness)},
      {.key = "bmode.elevation_cuts", .kind = K::integer, .doc = "parallel label cuts across the sampled elevation (elevation_extent slice thicknesses)",
       .low = 1, .high = 32, USVS_FIELD_MEMBER(B, image.elevation_cuts)},
      {.key = "bmode.elevation_extent", .kind = K::number,
       .doc = "the sampled elevation in slice thicknesses (1: +-FWHM/2; 2.2: the Gaussian beam's decorrelation, with cuts "
              "and samples <= scatterer_spacing apart)",
       .low = 0.25, .high = 4, USVS_FIELD_MEMBER(B, image.elevation_extent)},
      {.key = "bmode.elevation_focus_depth", .kind = K::number, .unit = "m",
       .doc = "the elevation lens's focus: slice_thickness there, a Gaussian beam widening away from it (0: the same "
              "thickness at every depth; the cuts span the widest depth's, so raise elevation_cuts to keep the samples "
              "<= scatterer_spacing apart)",
       .low = 0, .high = 0.5, USVS_FIELD_MEMBER(B, image.elevation_focus_depth)},
      {.key = "bmode.speckle_samples_per_cut", .kind = K::integer, .doc = "scatterer-field elevations per cut",
       .low = 1, .high = 16, USVS_FIELD_MEMBER(B, image.speckle_samples_per_cut)},
      {.key = "bmode.scatterer_spacing", .kind = K::number, .unit = "m", .doc = "lattice of the scatterer field (object frame)",
       .low = 2e-5, .high = 5e-3, USVS_FIELD_MEMBER(B, image.scatterer_spacing)},
      USVS_TISSUE(object, "the object"),
      USVS_TISSUE(medium, "the medium around it"),
      {.key = "bmode.boundary_echo", .kind = K::number,
       .doc = "specular peak envelope at normal incidence (x unit speckle RMS)", .low = 0, .high = 1000,
       USVS_FIELD_MEMBER(B, image.boundary_echo)},
      {.key = "bmode.structures", .kind = K::custom,
       .doc = "other tissues in the image, painted over the object in order: [{\"name\", \"shape\" (cylinder: "
              "size_mm = radii across and length along z; ellipsoid: semi-axes; mesh: \"mesh\" file and \"mesh_scale\"), "
              "\"pose\" (six numbers, the shape's frame in the object frame, m and rad), \"tissue\" (a preset: soft_tissue, "
              "fat, blood, bone, gas, water; or {echogenicity, attenuation_db_cm_mhz, impedance_mrayl})}]: vessels, a rib "
              "and its shadow, gas. The servo's geometry is the object's alone"},
      {.key = "bmode.reflection_echo", .kind = K::number,
       .doc = "a structure's boundary echoes this x |Gamma| against the medium at normal incidence (x unit speckle RMS; "
              "77: the phantom's |Gamma| 0.039 echoes boundary_echo 3)",
       .low = 0, .high = 10000, USVS_FIELD_MEMBER(B, image.reflection_echo)},
      {.key = "bmode.specular_exponent", .kind = K::number, .doc = "the specular lobe |cos theta|^n", .low = 0, .high = 100,
       USVS_FIELD_MEMBER(B, image.specular_exponent)},
      {.key = "bmode.tgc_db_cm_mhz", .kind = K::number, .unit = "dB/(cm MHz)",
       .doc = "time-gain compensation's assumed attenuation", .low = 0, .high = 20, USVS_FIELD_MEMBER(B, image.tgc_db_cm_mhz)},
      {.key = "bmode.noise_floor", .kind = K::number, .doc = "electronic noise RMS (x unit speckle RMS), new every frame",
       .low = 0, .high = 100, USVS_FIELD_MEMBER(B, image.noise_floor)},
      {.key = "bmode.noise_before_tgc", .kind = K::boolean,
       .doc = "the noise enters before the TGC (a receiver's: amplified with depth, a penetration depth "
              "ln(1 / noise_floor) / (2 alpha_tgc f0), in nepers); false: after it (a display floor)",
       USVS_FIELD_MEMBER(B, image.noise_before_tgc)},
      {.key = "bmode.dynamic_range_db", .kind = K::number, .unit = "dB", .doc = "log compression", .low = 10, .high = 120,
       USVS_FIELD_MEMBER(B, image.dynamic_range_db)},
      {.key = "bmode.max_db", .kind = K::number, .unit = "dB", .doc = "envelope level (re unit speckle RMS) shown as 255",
       .low = -60, .high = 120, USVS_FIELD_MEMBER(B, image.max_db)},
      {.key = "snake.search_band", .kind = K::number, .unit = "m", .doc = "radii searched on each side of the initial contour",
       .low = 1e-4, .high = 0.02, USVS_FIELD_MEMBER(B, snake.search_band)},
      {.key = "snake.radial_step", .kind = K::number, .unit = "m", .doc = "the radius grid", .low = 1e-5, .high = 2e-3,
       USVS_FIELD_MEMBER(B, snake.radial_step)},
      {.key = "snake.window", .kind = K::number, .unit = "m", .doc = "each box of the step detector", .low = 1e-4,
       .high = 0.01, USVS_FIELD_MEMBER(B, snake.window)},
      {.key = "snake.smoothness", .kind = K::number, .doc = "weight of a one-step radius change between neighbouring rays",
       .low = 0, .high = 100, USVS_FIELD_MEMBER(B, snake.smoothness)},
      {.key = "snake.max_jump_steps", .kind = K::integer, .doc = "largest radius change between neighbouring rays, in steps",
       .low = 0, .high = 100, USVS_FIELD_MEMBER(B, snake.max_jump_steps)},
      {.key = "snake.min_radius", .kind = K::number, .unit = "m", .doc = "the first frame's search range, and the collapse limit",
       .low = 1e-4, .high = 0.05, USVS_FIELD_MEMBER(B, snake.min_radius)},
      {.key = "snake.max_radius", .kind = K::number, .unit = "m", .doc = "the first frame's search range", .low = 1e-3,
       .high = 0.2, USVS_FIELD_MEMBER(B, snake.max_radius)},
      {.key = "snake.edge_threshold", .kind = K::number, .doc = "a ray whose contrast is below this times the median is lost",
       .low = 0, .high = 1, USVS_FIELD_MEMBER(B, snake.edge_threshold)},
      {.key = "snake.min_contrast", .kind = K::number, .doc = "... or below this amplitude step (x unit speckle RMS)",
       .low = 0, .high = 100, USVS_FIELD_MEMBER(B, snake.min_contrast)},
      {.key = "snake.max_lost_fraction", .kind = K::number, .doc = "more lost rays: the contour is lost", .low = 0,
       .high = 1, USVS_FIELD_MEMBER(B, snake.max_lost_fraction)},
      {.key = "snake.max_area_change", .kind = K::number, .doc = "relative area change from the initial contour: leak or collapse",
       .low = 0, .high = 10, .low_open = true, USVS_FIELD_MEMBER(B, snake.max_area_change)},
      {.key = "snake.max_iterations", .kind = K::integer, .doc = "band re-centrings", .low = 1, .high = 100,
       USVS_FIELD_MEMBER(B, snake.max_iterations)},
      {.key = "snake.brighter_inside", .kind = K::boolean, .doc = "an echogenic object in a darker medium",
       USVS_FIELD_MEMBER(B, snake.brighter_inside)},
      {.key = "snake.region_threshold_db", .kind = K::number, .unit = "dB",
       .doc = "tissue / medium threshold of the region energy (re unit speckle)", .low = -60, .high = 40,
       USVS_FIELD_MEMBER(B, snake.region_threshold_db)},
      {.key = "snake.region_width_db", .kind = K::number, .unit = "dB", .doc = "the region score ramps from -1 to +1 over this",
       .low = 0.1, .high = 60, USVS_FIELD_MEMBER(B, snake.region_width_db)},
      {.key = "snake.region", .kind = K::choice,
       .doc = "threshold: tissue against an anechoic medium; likelihood_ratio: two speckle populations, their means "
              "learned from the first image (tissue in tissue)",
       .choices = servo::region_model_names(),
       .get_choice = [](const B& c) -> std::string { return servo::region_model_name(c.snake.region); },
       .set_choice = [](B& c, const std::string& v) { c.snake.region = servo::region_model_from_name(v); }},
      {.key = "snake.region_pool_width", .kind = K::number, .unit = "m",
       .doc = "likelihood_ratio: the region score averaged over the rays this near", .low = 0, .high = 0.01,
       USVS_FIELD_MEMBER(B, snake.region_pool_width)},
      {.key = "snake.shadow_db", .kind = K::number, .unit = "dB",
       .doc = "likelihood_ratio: samples this far below the darker population (a shadow, a vessel) score 0, and are left "
              "out of the learned means (0: off)",
       .low = 0, .high = 60, USVS_FIELD_MEMBER(B, snake.shadow_db)},
      {.key = "snake.seed", .kind = K::choice,
       .doc = "the first image's seed: the true outline (an operator's tracing), or a point inside the section and "
              "its rough radius (a click; the snake searches min_radius..max_radius)",
       .choices = snake_seed_names(),
       .get_choice = [](const B& c) -> std::string { return snake_seed_name(c.seed); },
       .set_choice = [](B& c, const std::string& v) { c.seed = snake_seed_from_name(v); }},
      {.key = "snake.intensity_clip", .kind = K::number, .doc = "echo intensity ceiling (x unit speckle intensity)",
       .low = 0.01, .high = 1e4, USVS_FIELD_MEMBER(B, snake.intensity_clip)},
      {.key = "snake.refine_band", .kind = K::number, .unit = "m", .doc = "each ray's edge refined within this of the ring's choice",
       .low = 0, .high = 0.01, USVS_FIELD_MEMBER(B, snake.refine_band)},
      {.key = "snake.tangential_width", .kind = K::number, .unit = "m",
       .doc = "... on the step contrast averaged over the rays this near", .low = 0, .high = 0.01,
       USVS_FIELD_MEMBER(B, snake.tangential_width)},
      {.key = "snake.line_ratio", .kind = K::number, .doc = "a specular line: a peak this many times the inside's intensity",
       .low = 0, .high = 100, USVS_FIELD_MEMBER(B, snake.line_ratio)},
      {.key = "snake.line_reach", .kind = K::number, .unit = "m", .doc = "... within this of the step's edge", .low = 0,
       .high = 0.01, USVS_FIELD_MEMBER(B, snake.line_reach)},
      {.key = "snake.line_min_cos", .kind = K::number, .doc = "... where the boundary's normal is this near the beam (|cos|)",
       .low = 0, .high = 1, USVS_FIELD_MEMBER(B, snake.line_min_cos)},
      {.key = "snake.edge_locator", .kind = K::choice,
       .doc = "step: the box contrast; likelihood: the blurred-step likelihood (linear, unsteered arrays only)",
       .choices = servo::edge_locator_names(),
       .get_choice = [](const B& c) -> std::string { return servo::edge_locator_name(c.snake.edge_locator); },
       .set_choice = [](B& c, const std::string& v) { c.snake.edge_locator = servo::edge_locator_from_name(v); }},
      {.key = "snake.likelihood_width", .kind = K::number, .unit = "m", .doc = "likelihood: the rays pooled along the contour",
       .low = 0, .high = 0.01, USVS_FIELD_MEMBER(B, snake.likelihood_width)},
      {.key = "snake.axial_blur", .kind = K::number, .unit = "m",
       .doc = "likelihood: the PSF's axial blur (default: the simulated probe's)", .low = 1e-6, .high = 0.01,
       .low_open = true, USVS_FIELD_MEMBER(B, snake.axial_blur)},
      {.key = "snake.lateral_blur_per_depth", .kind = K::number, .unit = "m/m",
       .doc = "likelihood: the lateral blur per depth (default: the simulated probe's)", .low = 0, .high = 1,
       USVS_FIELD_MEMBER(B, snake.lateral_blur_per_depth)},
      {.key = "snake.min_lateral_blur", .kind = K::number, .unit = "m",
       .doc = "likelihood: the lateral blur's floor (default: the simulated probe's)", .low = 1e-6, .high = 0.01,
       .low_open = true, USVS_FIELD_MEMBER(B, snake.min_lateral_blur)},
      {.key = "snake.likelihood_line", .kind = K::boolean, .doc = "likelihood: the specular line in the mean's model",
       USVS_FIELD_MEMBER(B, snake.likelihood_line)},
      {.key = "snake.noise_intensity", .kind = K::number, .doc = "likelihood: the noise intensity (x unit speckle intensity)",
       .low = 1e-6, .high = 10, .low_open = true, USVS_FIELD_MEMBER(B, snake.noise_intensity)},
  };
}

}  // namespace

const std::vector<std::string>& snake_seed_names() {
  static const std::vector<std::string> names{"outline", "point"};
  return names;
}
const char* snake_seed_name(SnakeSeed seed) { return snake_seed_names()[static_cast<int>(seed)].c_str(); }
SnakeSeed snake_seed_from_name(const std::string& name) { return name == "point" ? SnakeSeed::point : SnakeSeed::outline; }

const Schema<BmodeSensingSettings>& bmode_sensing_schema() {
  static const Schema<BmodeSensingSettings> schema(bmode_fields());
  return schema;
}

void read_bmode_sensing(const JsonFields& sensing, SensingSource& source, BmodeSensingSettings& s, double pixel_size,
                        const std::string& base_directory) {
  const Schema<BmodeSensingSettings>& schema = bmode_sensing_schema();
  source = sensing.choice("source", "geometry", {"geometry", "bmode"}) == "bmode" ? SensingSource::bmode : SensingSource::geometry;
  if (sensing.has("bmode")) {
    const JsonFields b = sensing.object("bmode");
    // The tissues' blocks are read where the image's fields list them (their order in errors).
    schema.read(b, "bmode", s);
    for (const char* tissue : {"object", "medium"})
      if (b.has(tissue)) {
        const JsonFields t = b.object(tissue);
        schema.read(t, std::string("bmode.") + tissue, s);
        t.finish();
      }
    s.structures = read_tissue_structures(b, "structures", base_directory);
    s.image.structures.clear();
    for (const TissueStructure& structure : s.structures) s.image.structures.push_back(structure.tissue);
    b.finish();
    // The checks across fields (an odd compound_angles, steering only for a linear array).
    sim::validate(s.image, sensing.file(), sensing.field("bmode"), pixel_size);
  }
  // The likelihood locator is told the simulated probe's PSF, unless the scene says otherwise.
  const sim::EdgeBlur blur = sim::edge_blur(s.image);
  s.snake.axial_blur = blur.axial;
  s.snake.lateral_blur_per_depth = blur.lateral_per_depth;
  s.snake.min_lateral_blur = blur.min_lateral;
  if (sensing.has("snake")) {
    const JsonFields f = sensing.object("snake");
    schema.read(f, "snake", s);
    f.finish();
  }
  // The likelihood locator's blur model has its beams along +y, depth along them.
  const sim::BmodeParameters& p = s.image;
  if (s.snake.edge_locator == servo::EdgeLocator::likelihood &&
      (p.array == sim::ProbeArray::convex || p.steering_deg != 0 || p.compound_angles > 1))
    throw InputError(sensing.file(), sensing.field("snake") + ".edge_locator", "\"likelihood\"",
                     "\"step\" with a convex, steered or compounding array (the likelihood's blur model has its beams along +y)");
  // The snake reads the image through the display's compression.
  s.snake.dynamic_range_db = s.image.dynamic_range_db;
  s.snake.max_db = s.image.max_db;
}

nlohmann::json bmode_sensing_json(SensingSource source, const BmodeSensingSettings& s) {
  if (source != SensingSource::bmode) return nlohmann::json();
  const Schema<BmodeSensingSettings>& schema = bmode_sensing_schema();
  nlohmann::json bmode = nlohmann::json::object(), snake = nlohmann::json::object();
  schema.write(s, "bmode", bmode);
  for (const char* tissue : {"object", "medium"}) {
    nlohmann::json t = nlohmann::json::object();
    schema.write(s, std::string("bmode.") + tissue, t);
    bmode[tissue] = t;
  }
  if (!s.structures.empty()) bmode["structures"] = tissue_structures_json(s.structures);
  schema.write(s, "snake", snake);
  return {{"bmode", bmode}, {"snake", snake}};
}

}  // namespace usvs::bench
