#include "bench/loop/bmode_sensing.h"

#include <chrono>

#include "servo/moments.h"
#include "sim/core/input_error.h"

namespace usvs::bench {

void read_bmode_sensing(const JsonFields& sensing, SensingSource& source, BmodeSensingSettings& s, double pixel_size) {
  source = sensing.choice("source", "geometry", {"geometry", "bmode"}) == "bmode" ? SensingSource::bmode : SensingSource::geometry;
  if (sensing.has("bmode")) {
    const JsonFields b = sensing.object("bmode");
    sim::BmodeParameters& p = s.image;
    p.array = sim::probe_array_from_name(b.choice("array", sim::probe_array_name(p.array), sim::probe_array_names()));
    p.convex_radius = b.number("convex_radius", p.convex_radius, 5e-3, 0.5);
    p.sector_deg = b.number("sector_deg", p.sector_deg, 0, 150, true);
    p.steering_deg = b.number("steering_deg", p.steering_deg, -30, 30);
    p.compound_angles = b.integer("compound_angles", p.compound_angles, 1, 15);
    p.compound_max_deg = b.number("compound_max_deg", p.compound_max_deg, 0, 30);
    p.centre_frequency_hz = b.number("centre_frequency_hz", p.centre_frequency_hz, 5e5, 5e7);
    p.fractional_bandwidth = b.number("fractional_bandwidth", p.fractional_bandwidth, 0.05, 2, true);
    p.speed_of_sound = b.number("speed_of_sound", p.speed_of_sound, 1000, 4000);
    p.aperture = b.number("aperture", p.aperture, 1e-3, 0.1, true);
    p.min_f_number = b.number("min_f_number", p.min_f_number, 0.2, 10, true);
    p.slice_thickness = b.number("slice_thickness", p.slice_thickness, 0, 0.02);
    p.elevation_cuts = b.integer("elevation_cuts", p.elevation_cuts, 1, 32);
    p.speckle_samples_per_cut = b.integer("speckle_samples_per_cut", p.speckle_samples_per_cut, 1, 16);
    p.scatterer_spacing = b.number("scatterer_spacing", p.scatterer_spacing, 2e-5, 5e-3);
    for (auto [name, t] : {std::pair{"object", &p.object}, std::pair{"medium", &p.medium}}) {
      if (!b.has(name)) continue;
      const JsonFields f = b.object(name);
      t->echogenicity = f.number("echogenicity", t->echogenicity, 0, 100);
      t->attenuation_db_cm_mhz = f.number("attenuation_db_cm_mhz", t->attenuation_db_cm_mhz, 0, 20);
      t->impedance_mrayl = f.number("impedance_mrayl", t->impedance_mrayl, 1e-4, 100, true);
      f.finish();
    }
    p.boundary_echo = b.number("boundary_echo", p.boundary_echo, 0, 1000);
    p.specular_exponent = b.number("specular_exponent", p.specular_exponent, 0, 100);
    p.tgc_db_cm_mhz = b.number("tgc_db_cm_mhz", p.tgc_db_cm_mhz, 0, 20);
    p.noise_floor = b.number("noise_floor", p.noise_floor, 0, 100);
    p.dynamic_range_db = b.number("dynamic_range_db", p.dynamic_range_db, 10, 120);
    p.max_db = b.number("max_db", p.max_db, -60, 120);
    b.finish();
    // The checks across fields (an odd compound_angles, steering only for a linear array).
    sim::validate(p, sensing.file(), sensing.field("bmode"), pixel_size);
  }
  // The likelihood locator is told the simulated probe's PSF, unless the scene says otherwise.
  const sim::EdgeBlur blur = sim::edge_blur(s.image);
  s.snake.axial_blur = blur.axial;
  s.snake.lateral_blur_per_depth = blur.lateral_per_depth;
  s.snake.min_lateral_blur = blur.min_lateral;
  if (sensing.has("snake")) {
    const JsonFields f = sensing.object("snake");
    servo::PolarSnakeSettings& n = s.snake;
    n.search_band = f.number("search_band", n.search_band, 1e-4, 0.02);
    n.radial_step = f.number("radial_step", n.radial_step, 1e-5, 2e-3);
    n.window = f.number("window", n.window, 1e-4, 0.01);
    n.smoothness = f.number("smoothness", n.smoothness, 0, 100);
    n.max_jump_steps = f.integer("max_jump_steps", n.max_jump_steps, 0, 100);
    n.min_radius = f.number("min_radius", n.min_radius, 1e-4, 0.05);
    n.max_radius = f.number("max_radius", n.max_radius, 1e-3, 0.2);
    n.edge_threshold = f.number("edge_threshold", n.edge_threshold, 0, 1);
    n.min_contrast = f.number("min_contrast", n.min_contrast, 0, 100);
    n.max_lost_fraction = f.number("max_lost_fraction", n.max_lost_fraction, 0, 1);
    n.max_area_change = f.number("max_area_change", n.max_area_change, 0, 10, true);
    n.max_iterations = f.integer("max_iterations", n.max_iterations, 1, 100);
    n.brighter_inside = f.boolean("brighter_inside", n.brighter_inside);
    n.region_threshold_db = f.number("region_threshold_db", n.region_threshold_db, -60, 40);
    n.region_width_db = f.number("region_width_db", n.region_width_db, 0.1, 60);
    n.intensity_clip = f.number("intensity_clip", n.intensity_clip, 0.01, 1e4);
    n.refine_band = f.number("refine_band", n.refine_band, 0, 0.01);
    n.tangential_width = f.number("tangential_width", n.tangential_width, 0, 0.01);
    n.line_ratio = f.number("line_ratio", n.line_ratio, 0, 100);
    n.line_reach = f.number("line_reach", n.line_reach, 0, 0.01);
    n.line_min_cos = f.number("line_min_cos", n.line_min_cos, 0, 1);
    n.edge_locator = servo::edge_locator_from_name(
        f.choice("edge_locator", servo::edge_locator_name(n.edge_locator), servo::edge_locator_names()));
    n.likelihood_width = f.number("likelihood_width", n.likelihood_width, 0, 0.01);
    n.axial_blur = f.number("axial_blur", n.axial_blur, 1e-6, 0.01, true);
    n.lateral_blur_per_depth = f.number("lateral_blur_per_depth", n.lateral_blur_per_depth, 0, 1);
    n.min_lateral_blur = f.number("min_lateral_blur", n.min_lateral_blur, 1e-6, 0.01, true);
    n.likelihood_line = f.boolean("likelihood_line", n.likelihood_line);
    n.noise_intensity = f.number("noise_intensity", n.noise_intensity, 1e-6, 10, true);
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
  const sim::BmodeParameters& p = s.image;
  auto tissue = [](const sim::TissueProperties& t) {
    return nlohmann::json{{"echogenicity", t.echogenicity}, {"attenuation_db_cm_mhz", t.attenuation_db_cm_mhz},
                          {"impedance_mrayl", t.impedance_mrayl}};
  };
  const servo::PolarSnakeSettings& n = s.snake;
  return {{"bmode", {{"array", sim::probe_array_name(p.array)}, {"convex_radius", p.convex_radius}, {"sector_deg", p.sector_deg},
                     {"steering_deg", p.steering_deg}, {"compound_angles", p.compound_angles},
                     {"compound_max_deg", p.compound_max_deg},
                     {"centre_frequency_hz", p.centre_frequency_hz}, {"fractional_bandwidth", p.fractional_bandwidth},
                     {"speed_of_sound", p.speed_of_sound}, {"aperture", p.aperture}, {"min_f_number", p.min_f_number},
                     {"slice_thickness", p.slice_thickness}, {"elevation_cuts", p.elevation_cuts},
                     {"speckle_samples_per_cut", p.speckle_samples_per_cut}, {"scatterer_spacing", p.scatterer_spacing},
                     {"object", tissue(p.object)}, {"medium", tissue(p.medium)}, {"boundary_echo", p.boundary_echo},
                     {"specular_exponent", p.specular_exponent}, {"tgc_db_cm_mhz", p.tgc_db_cm_mhz},
                     {"noise_floor", p.noise_floor}, {"dynamic_range_db", p.dynamic_range_db}, {"max_db", p.max_db}}},
          {"snake", {{"search_band", n.search_band}, {"radial_step", n.radial_step}, {"window", n.window},
                     {"smoothness", n.smoothness}, {"max_jump_steps", n.max_jump_steps}, {"min_radius", n.min_radius},
                     {"max_radius", n.max_radius}, {"edge_threshold", n.edge_threshold}, {"min_contrast", n.min_contrast},
                     {"max_lost_fraction", n.max_lost_fraction}, {"max_area_change", n.max_area_change},
                     {"max_iterations", n.max_iterations}, {"brighter_inside", n.brighter_inside},
                     {"region_threshold_db", n.region_threshold_db}, {"region_width_db", n.region_width_db},
                     {"intensity_clip", n.intensity_clip}, {"refine_band", n.refine_band},
                     {"tangential_width", n.tangential_width}, {"line_ratio", n.line_ratio},
                     {"line_reach", n.line_reach}, {"line_min_cos", n.line_min_cos},
                     {"edge_locator", servo::edge_locator_name(n.edge_locator)}, {"likelihood_width", n.likelihood_width},
                     {"axial_blur", n.axial_blur}, {"lateral_blur_per_depth", n.lateral_blur_per_depth},
                     {"min_lateral_blur", n.min_lateral_blur}, {"likelihood_line", n.likelihood_line},
                     {"noise_intensity", n.noise_intensity}}}};
}

std::string BmodeSensing::lost_contour_reason(const SnakeReport& report, int rays) {
  return std::string("the snake's contour ") + servo::snake_status_name(report.status) + " (" +
         std::to_string(report.lost_rays) + " of " + std::to_string(rays) + " rays lost)";
}

BmodeSensing::BmodeSensing(const BmodeSensingSettings& settings, const sim::ProbeGeometry& probe, std::uint64_t seed)
    : settings_(settings), simulator_(settings.image, probe, seed) {}

servo::PolarContour BmodeSensing::sense(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS,
                                        const servo::Section& section, const servo::PolarRays& rays,
                                        const std::optional<Eigen::Vector2d>& origin, SnakeReport& report) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  sim::BmodeFrame frame = simulator_.render(sim::elevation_cuts(slicer, X_OS, simulator_.cut_offsets()), X_OS, frame_++);
  auto t1 = Clock::now();
  Eigen::Vector2d centre;
  std::vector<double> initial;
  if (origin && previous_) {
    centre = *origin;
    initial = servo::radii_from(*previous_, rays, centre);
  } else {
    // The first image (and the first after a teleport): the snake starts from the outline of the
    // true section, as the operator outlines the object in the first image of a real sequence;
    // it then fits the image within its search band, and is tracked from frame to frame alone.
    const Eigen::Vector3d m = servo::area_moments(section);
    centre = Eigen::Vector2d(m[1] / m[0], m[2] / m[0]);
    initial = servo::radii_from(servo::sample_polar(section, rays, centre), rays, centre);
  }
  servo::SnakeResult fit = servo::fit_polar_snake(frame.image, rays, centre, initial, settings_.snake);
  report.status = fit.status;
  report.energy = fit.energy;
  report.iterations = fit.iterations;
  report.lost_rays = fit.lost_rays;
  report.time_image_s = std::chrono::duration<double>(t1 - t0).count();
  report.time_snake_s = std::chrono::duration<double>(Clock::now() - t1).count();
  // The truth normals on the same rays, for the trace's estimator check only.
  const servo::PolarContour truth = servo::sample_polar(section, rays, centre);
  for (int k = 0; k < rays.count(); ++k) fit.contour.samples[k].surface_normal = truth.samples[k].surface_normal;
  if (fit.status == servo::SnakeStatus::ok) previous_ = fit.contour;
  else previous_.reset();
  image_ = std::move(frame.image);
  return fit.contour;
}

}  // namespace usvs::bench
