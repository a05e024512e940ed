#include "servo/segmentation/polar_snake.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace usvs::servo {
namespace {

// The radius grid and image energy of one pass: ray k's candidate j is the radius
// (base[k] + j) * step, its data cost cost[k * states + j].
struct Grid {
  int states = 0;
  std::vector<int> base;
  std::vector<float> cost, contrast;
};

// One open chain of the ring's dynamic programme from ray `start` round to start - 1: the states
// minimising data + smoothness, as grid indices per ray.
std::vector<int> solve_chain(const Grid& g, int n, int start, double smoothness, int max_jump) {
  const int J = g.states;
  std::vector<float> cost(J), next(J);
  std::vector<int> back(static_cast<size_t>(n) * J, 0);
  for (int j = 0; j < J; ++j) cost[j] = g.cost[static_cast<size_t>(start) * J + j];
  for (int step = 1; step < n; ++step) {
    const int k = (start + step) % n, p = (start + step - 1) % n;
    const int offset = g.base[k] - g.base[p];  // candidate j of k is j + offset of p's grid
    for (int j = 0; j < J; ++j) {
      float best = std::numeric_limits<float>::infinity();
      int arg = 0;
      const int centre = j + offset;
      for (int q = std::max(0, centre - max_jump); q <= std::min(J - 1, centre + max_jump); ++q) {
        const float d = static_cast<float>(centre - q);
        const float c = cost[q] + static_cast<float>(smoothness) * d * d;
        if (c < best) best = c, arg = q;
      }
      next[j] = best + g.cost[static_cast<size_t>(k) * J + j];
      back[static_cast<size_t>(step) * J + j] = arg;
    }
    std::swap(cost, next);
  }
  std::vector<int> state(n);
  int j = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  for (int step = n - 1; step >= 0; --step) {
    state[(start + step) % n] = j;
    if (step > 0) j = back[static_cast<size_t>(step) * J + j];
  }
  return state;
}

double polar_area(const std::vector<double>& r, double angle_step) {
  double a = 0;
  const size_t n = r.size();
  for (size_t k = 0; k < n; ++k) a += r[k] * r[(k + 1) % n];
  return 0.5 * std::sin(angle_step) * a;
}

}  // namespace

const char* snake_status_name(SnakeStatus status) {
  switch (status) {
    case SnakeStatus::ok: return "ok";
    case SnakeStatus::lost: return "lost";
    case SnakeStatus::leaked: return "leaked";
    case SnakeStatus::collapsed: return "collapsed";
  }
  return "?";
}

SnakeResult fit_polar_snake(const GrayImage& image, const PolarRays& rays, const Eigen::Vector2d& centre,
                            const std::vector<double>& initial_radius, const PolarSnakeSettings& s) {
  const int n = rays.count();
  const bool first = initial_radius.empty();
  if (!first && static_cast<int>(initial_radius.size()) != n)
    throw std::invalid_argument("fit_polar_snake: expected " + std::to_string(n) + " initial radii, got " +
                                std::to_string(initial_radius.size()));
  const double step = s.radial_step;
  const int win = std::max(1, static_cast<int>(std::lround(s.window / step)));
  const int band = std::max(1, static_cast<int>(std::lround(s.search_band / step)));
  // Grey level -> linear amplitude, inverting the display's log compression (in the log domain the
  // edge's tail outside would pull the steepest step outward by ~1.5 PSF sigma).
  std::array<float, 256> amplitude;
  for (int g = 0; g < 256; ++g)
    amplitude[g] = static_cast<float>(std::pow(10.0, (g / 255.0 * s.dynamic_range_db - s.dynamic_range_db + s.max_db) / 20));
  const float sign = s.brighter_inside ? 1.f : -1.f;
  const double x_lo = image.x0, x_hi = image.x0 + image.cols() * image.pixel_size;
  const double y_lo = image.y0, y_hi = image.y0 + image.rows() * image.pixel_size;

  SnakeResult out;
  std::vector<double> around = initial_radius;
  std::vector<int> chosen(n);
  Grid g;
  double reference = 0;
  for (int pass = 0; pass < std::max(1, s.max_iterations); ++pass) {
    ++out.iterations;
    if (first && pass == 0) {
      const int lo = std::max(1, static_cast<int>(std::ceil(s.min_radius / step)));
      const int hi = std::max(lo + 1, static_cast<int>(std::floor(s.max_radius / step)));
      g.states = hi - lo + 1;
      g.base.assign(n, lo);
    } else {
      g.states = 2 * band + 1;
      g.base.resize(n);
      for (int k = 0; k < n; ++k) g.base[k] = std::max(win, static_cast<int>(std::lround(around[k] / step)) - band);
    }
    const int J = g.states;
    g.cost.assign(static_cast<size_t>(n) * J, 0.f);
    g.contrast.assign(static_cast<size_t>(n) * J, 0.f);
    // Ray profiles at half-integer radii (m + 1/2) step, m from base - win, and their prefix sums.
    std::vector<float> prefix(J + 2 * win + 1);
    std::vector<float> ray_max(n, 0.f);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d& u = rays.direction(k);
      const int m0 = g.base[k] - win;
      prefix[0] = 0;
      for (int i = 0; i < J + 2 * win; ++i) {
        const Eigen::Vector2d p = centre + (m0 + i + 0.5) * step * u;
        const float grey = image.sample(p.x(), p.y());
        prefix[i + 1] = prefix[i] + amplitude[static_cast<int>(grey + 0.5f)];
      }
      for (int j = 0; j < J; ++j) {
        // Boundary at radius (base + j) step: the box just inside against the box just outside.
        const float inside = prefix[j + win] - prefix[j], outside = prefix[j + 2 * win] - prefix[j + win];
        const Eigen::Vector2d p = centre + (g.base[k] + j) * step * u;
        const bool in_image = p.x() > x_lo && p.x() < x_hi && p.y() > y_lo && p.y() < y_hi;
        const float c = in_image ? sign * (inside - outside) / win : 0.f;
        g.contrast[static_cast<size_t>(k) * J + j] = c;
        ray_max[k] = std::max(ray_max[k], c);
      }
    }
    std::vector<float> sorted = ray_max;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    reference = sorted[n / 2];
    if (!(reference > s.min_contrast)) {
      out.status = SnakeStatus::lost;
      break;
    }
    for (size_t i = 0; i < g.cost.size(); ++i) g.cost[i] = -g.contrast[i] / static_cast<float>(reference);
    // The ring: two open chains whose seams lie half a ring apart, each used where it is far from its seam.
    const std::vector<int> a = solve_chain(g, n, 0, s.smoothness, s.max_jump_steps);
    const std::vector<int> b = solve_chain(g, n, n / 2, s.smoothness, s.max_jump_steps);
    bool at_edge = false;
    for (int k = 0; k < n; ++k) {
      chosen[k] = (k >= n / 4 && k < 3 * n / 4) ? a[k] : b[k];
      at_edge |= !first && (chosen[k] == 0 || chosen[k] == J - 1);
    }
    around.resize(n);
    for (int k = 0; k < n; ++k) around[k] = (g.base[k] + chosen[k]) * step;
    // The first frame's wide search is refined once in a band about what it found.
    if (first && pass == 0) continue;
    if (!at_edge) break;
  }
  out.radius = around;
  out.contour.centre = centre;
  out.contour.samples.assign(n, PolarSample{});
  if (out.status == SnakeStatus::lost) {
    out.lost_rays = n;
    return out;
  }
  const int J = g.states;
  double energy = 0;
  for (int k = 0; k < n; ++k) {
    energy += g.cost[static_cast<size_t>(k) * J + chosen[k]];
    const int p = (k + n - 1) % n;
    const double d = (g.base[k] + chosen[k]) - (g.base[p] + chosen[p]);
    energy += s.smoothness * d * d;
  }
  out.energy = energy;
  out.area = polar_area(around, rays.step());
  for (int k = 0; k < n; ++k) {
    PolarSample& sample = out.contour.samples[k];
    const double contrast = g.contrast[static_cast<size_t>(k) * J + chosen[k]];
    if (contrast < std::max(s.edge_threshold * reference, s.min_contrast)) {
      ++out.lost_rays;
      continue;
    }
    const Eigen::Vector2d& u = rays.direction(k);
    const Eigen::Vector2d u_perp(-u.y(), u.x());
    const double r = around[k];
    const double dr = (around[(k + 1) % n] - around[(k + n - 1) % n]) / (2 * rays.step());
    const Eigen::Vector2d tangent = dr * u + r * u_perp;  // counter-clockwise
    sample.valid = true;
    sample.crossings = 1;
    sample.point = centre + r * u;
    sample.outward = Eigen::Vector2d(tangent.y(), -tangent.x()).normalized();
  }
  const double initial_area = first ? out.area : polar_area(initial_radius, rays.step());
  if (out.lost_rays > s.max_lost_fraction * n) out.status = SnakeStatus::lost;
  else if (out.area < std::numbers::pi * s.min_radius * s.min_radius || out.area < (1 - s.max_area_change) * initial_area)
    out.status = SnakeStatus::collapsed;
  else if (out.area > (1 + s.max_area_change) * initial_area)
    out.status = SnakeStatus::leaked;
  return out;
}

std::vector<double> radii_from(const PolarContour& previous, const PolarRays& rays, const Eigen::Vector2d& centre) {
  const PolarContour resampled = sample_polar(section_of(previous.polygon()), rays, centre);
  std::vector<double> r(rays.count(), 0);
  double sum = 0;
  int valid = 0;
  for (int k = 0; k < rays.count(); ++k)
    if (resampled.samples[k].valid) r[k] = (resampled.samples[k].point - centre).norm(), sum += r[k], ++valid;
  const double mean = valid ? sum / valid : 0;
  for (int k = 0; k < rays.count(); ++k)
    if (!resampled.samples[k].valid) r[k] = mean;
  return r;
}

}  // namespace usvs::servo
