#include "bench/loop/bmode_sensing.h"

#include <chrono>
#include <cmath>
#include <numbers>
#include <type_traits>
#include <vector>

#include "servo/moments.h"
#include "sim/core/input_error.h"

namespace usvs::bench {

std::string BmodeSensing::lost_contour_reason(const SnakeReport& report, int rays) {
  return std::string("the snake's contour ") + servo::snake_status_name(report.status) + " (" +
         std::to_string(report.lost_rays) + " of " + std::to_string(rays) + " rays lost)";
}

BmodeSensing::BmodeSensing(const BmodeSensingSettings& settings, const sim::ProbeGeometry& probe, std::uint64_t seed,
                           std::vector<const sim::MeshSlicer*> structures)
    : settings_(settings), snake_(settings.snake), simulator_(settings.image, probe, seed), structures_(std::move(structures)) {
  if (structures_.size() != settings.image.structures.size())
    throw std::invalid_argument("BmodeSensing: " + std::to_string(settings.image.structures.size()) +
                                " structures' tissues, " + std::to_string(structures_.size()) + " slicers");
}

sim::BmodeFrame BmodeSensing::render_frame(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS) {
  return simulator_.render(sim::bmode_cuts(slicer, structures_, X_OS, simulator_.cut_offsets()), X_OS, frame_++);
}

const servo::GrayImage& BmodeSensing::render_image(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS) {
  image_ = std::move(render_frame(slicer, X_OS).image);
  return image_;
}

servo::ViewMask BmodeSensing::view_mask(const servo::GrayImage& image) const {
  servo::ViewMask mask(image.rows(), image.cols());
  for (int r = 0; r < image.rows(); ++r)
    for (int c = 0; c < image.cols(); ++c)
      mask(r, c) = simulator_.shows(Eigen::Vector2d(image.x0 + (c + 0.5) * image.pixel_size,
                                                    image.y0 + (r + 0.5) * image.pixel_size));
  return mask;
}

bool BmodeSensing::reaches_view_edge(const servo::PolarContour& contour, const servo::PolarRays& rays, double margin) const {
  const int n = rays.count();
  std::vector<int> found;
  for (int k = 0; k < n; ++k)
    if (contour.samples[k].valid) found.push_back(k);
  if (found.empty()) return false;
  const auto radius = [&](int k) { return (contour.samples[k].point - contour.centre).norm(); };
  // Each gap of lost rays bridged by the radius linear in angle between the found rays either side.
  for (size_t i = 0; i < found.size(); ++i) {
    const int a = found[i], b = found[(i + 1) % found.size()];
    const int gap = (b - a + n) % n == 0 ? n : (b - a + n) % n;
    const double ra = radius(a), rb = radius(b);
    for (int j = 0; j < gap; ++j) {
      const int k = (a + j) % n;
      const double r = ra + (rb - ra) * j / gap;
      if (!simulator_.shows(contour.centre + (r + margin) * rays.direction(k))) return true;
    }
  }
  return false;
}

servo::PolarContour BmodeSensing::sense(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS,
                                        const servo::Section& section, const servo::PolarRays& rays,
                                        const std::optional<Eigen::Vector2d>& origin, SnakeReport& report,
                                        std::vector<Eigen::Vector3d>* truth_normals) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  sim::BmodeFrame frame = render_frame(slicer, X_OS);
  auto t1 = Clock::now();
  Eigen::Vector2d centre;
  std::vector<double> initial;
  std::optional<servo::PolarSnakeSettings> first_search;
  if (tracking(origin)) {
    centre = *origin;
    initial = servo::radii_from(*previous_, rays, centre);
  } else {
    // The first image (and the first after a teleport): the snake starts from the outline of the
    // true section, as the operator outlines the object in the first image of a real sequence,
    // or (seed = point) from a point inside it and a rough radius, as a click; it then fits
    // the image within its search band, and is tracked from frame to frame alone.
    const Eigen::Vector3d m = servo::area_moments(section);
    centre = Eigen::Vector2d(m[1] / m[0], m[2] / m[0]);
    const double rough_radius = std::sqrt(std::abs(m[0]) / std::numbers::pi);
    if (settings_.seed == SnakeSeed::outline) initial = servo::radii_from(servo::sample_polar(section, rays, centre), rays, centre);
    // likelihood_ratio: the two populations' means from the episode's first image, inside and
    // around the seed's rough radius, kept for the episode (the organ and its surroundings stay).
    if (settings_.snake.region == servo::RegionModel::likelihood_ratio && !means_learned_) {
      const servo::RegionMeans means = servo::learn_region_means(frame.image, centre, rough_radius, settings_.snake);
      snake_.inside_intensity = means.inside;
      snake_.outside_intensity = means.outside;
      means_learned_ = true;
    }
    // A click's rough radius is good to a factor of two: the first search spans that.
    if (settings_.seed == SnakeSeed::point) {
      first_search = snake_;
      first_search->min_radius = std::max(snake_.min_radius, 0.5 * rough_radius);
      first_search->max_radius = std::max(first_search->min_radius + 2 * snake_.radial_step, 2 * rough_radius);
    }
  }
  const bool means_usable = snake_.region != servo::RegionModel::likelihood_ratio ||
                            servo::distinct_region_means(snake_.inside_intensity, snake_.outside_intensity);
  servo::SnakeResult fit;
  if (means_usable) fit = servo::fit_polar_snake(frame.image, rays, centre, initial, first_search ? *first_search : snake_);
  else {  // the seed's inside and outside look alike: nothing to segment
    fit.status = servo::SnakeStatus::lost;
    fit.lost_rays = rays.count();
    fit.contour.centre = centre;
    fit.contour.samples.assign(rays.count(), servo::PolarSample{});
  }
  report.status = fit.status;
  report.energy = fit.energy;
  report.iterations = fit.iterations;
  report.lost_rays = fit.lost_rays;
  report.at_view_edge = fit.status == servo::SnakeStatus::ok && reaches_view_edge(fit.contour, rays, 2 * frame.image.pixel_size);
  report.time_image_s = std::chrono::duration<double>(t1 - t0).count();
  report.time_snake_s = std::chrono::duration<double>(Clock::now() - t1).count();
  // The mesh's normals on the same rays: the truth, apart from the contour.
  if (truth_normals) {
    const servo::PolarContour truth = servo::sample_polar(section, rays, centre);
    truth_normals->resize(rays.count());
    for (int k = 0; k < rays.count(); ++k) (*truth_normals)[k] = truth.samples[k].surface_normal;
  }
  if (fit.status == servo::SnakeStatus::ok) previous_ = fit.contour;
  else previous_.reset();
  image_ = std::move(frame.image);
  return fit.contour;
}

}  // namespace usvs::bench
