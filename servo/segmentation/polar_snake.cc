#include "servo/segmentation/polar_snake.h"

#include "servo/segmentation/likelihood_edge.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace usvs::servo {
namespace {

// The radius grid and image energy of one pass: ray k's candidate j is the radius
// (base[k] + j) * step, its data cost cost[k * states + j].
struct Grid {
  int states = 0;
  std::vector<int> base;
  std::vector<float> cost, contrast, step, inside;
  std::vector<float> samples;  // per ray, the clipped echo intensity at its profile's samples
  int samples_per_ray = 0;
};

// One open chain of the ring's dynamic programme from ray `start` round to start - 1: the states
// minimising data + smoothness, as grid indices per ray.
std::vector<int> solve_chain(const Grid& g, int n, int start, double smoothness, int max_jump) {
  const int J = g.states;
  std::vector<float> cost(J), next(J), best(J);
  std::vector<int> back(static_cast<size_t>(n) * J, 0);
  // The smoothness of a jump of d steps, d in [-max_jump, max_jump].
  std::vector<float> penalty(2 * max_jump + 1);
  for (int d = -max_jump; d <= max_jump; ++d) {
    const float fd = static_cast<float>(d);
    penalty[d + max_jump] = static_cast<float>(smoothness) * fd * fd;
  }
  for (int j = 0; j < J; ++j) cost[j] = g.cost[static_cast<size_t>(start) * J + j];
  for (int step = 1; step < n; ++step) {
    const int k = (start + step) % n, p = (start + step - 1) % n;
    const int offset = g.base[k] - g.base[p];  // candidate j of k is j + offset of p's grid
    // Candidate j's predecessor: the q = j + offset + dq, dq = -max_jump ... max_jump, in p's grid
    // minimising cost[q] + penalty, the first (smallest q) of equals. The predecessors are tried
    // in that order for all j at once (a loop over j the compiler vectorises).
    int* arg = &back[static_cast<size_t>(step) * J];
    std::fill(best.begin(), best.end(), std::numeric_limits<float>::infinity());
    std::fill(arg, arg + J, 0);
    for (int dq = -max_jump; dq <= max_jump; ++dq) {
      const int shift = offset + dq;
      const float pen = penalty[-dq + max_jump];
      const int j_lo = std::max(0, -shift), j_hi = std::min(J, J - shift);
      for (int j = j_lo; j < j_hi; ++j) {
        const float c = cost[j + shift] + pen, b = best[j];
        const int better = -static_cast<int>(c < b);  // all ones where q is better (as a mask: vectorised)
        best[j] = better ? c : b;
        arg[j] = (arg[j] & ~better) | ((j + shift) & better);
      }
    }
    for (int j = 0; j < J; ++j) next[j] = best[j] + g.cost[static_cast<size_t>(k) * J + j];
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

// Intensity below which a box counts as the medium's darkness (x the unit speckle intensity):
// keeps the relative contrast of two dark boxes near 0.
constexpr float kFloor = 0.01f;

// Ray k's neighbours within +-half rays summed per profile entry, each aligned by its own grid
// base (centred on the previous contour, so the boundary's slope is followed): `values` holds
// `width` entries per ray. Resets sum and count.
void pool_neighbours(const std::vector<int>& base, int k, int half, const std::vector<float>& values, int width,
                     std::vector<float>& sum, std::vector<int>& count) {
  const int n = static_cast<int>(base.size());
  std::fill(sum.begin(), sum.end(), 0.f);
  std::fill(count.begin(), count.end(), 0);
  for (int d = -half; d <= half; ++d) {
    const int q = ((k + d) % n + n) % n;
    const int shift = base[k] - base[q];
    const float* v = &values[static_cast<size_t>(q) * width];
    for (int i = std::max(0, -shift); i < std::min(width, width - shift); ++i) sum[i] += v[i + shift], ++count[i];
  }
}

// The echo intensity (x unit speckle intensity) each grey level displays: the inverse of the
// image's log compression, grey g at 10^((g / 255 DR - DR + max) / 20) in amplitude.
std::array<double, 256> displayed_intensity(const PolarSnakeSettings& s) {
  std::array<double, 256> out;
  for (int g = 0; g < 256; ++g) {
    const double amplitude = std::pow(10.0, (g / 255.0 * s.dynamic_range_db - s.dynamic_range_db + s.max_db) / 20);
    out[g] = amplitude * amplitude;
  }
  return out;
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

const std::vector<std::string>& region_model_names() {
  static const std::vector<std::string> names{"threshold", "likelihood_ratio"};
  return names;
}
const char* region_model_name(RegionModel model) { return region_model_names()[static_cast<int>(model)].c_str(); }
RegionModel region_model_from_name(const std::string& name) {
  return name == "likelihood_ratio" ? RegionModel::likelihood_ratio : RegionModel::threshold;
}

const std::vector<std::string>& edge_locator_names() {
  static const std::vector<std::string> names{"step", "likelihood"};
  return names;
}
const char* edge_locator_name(EdgeLocator locator) { return edge_locator_names()[static_cast<int>(locator)].c_str(); }
EdgeLocator edge_locator_from_name(const std::string& name) {
  return name == "likelihood" ? EdgeLocator::likelihood : EdgeLocator::step;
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
  // Grey level -> echo intensity (squared amplitude, unit speckle intensity), inverting the
  // display's log compression, clipped at `intensity_clip`. Intensity, because the mean intensity
  // of speckle behind a symmetric PSF is the tissue map blurred by |PSF|^2: half the tissue's at
  // the boundary, so a symmetric detector is unbiased there (amplitude, its square root, rises
  // steepest outside it). The clip keeps a specular line (~10x the speckle) from pulling the
  // edge onto its outer flank, and speckle peaks from dominating the boxes.
  // likelihood_ratio: the ceiling is relative to the brighter population's mean (a medium brighter
  // than unit speckle would otherwise be clipped flat).
  const bool ratio = s.region == RegionModel::likelihood_ratio;
  const double clip = s.intensity_clip * (ratio ? std::max({1.0, s.inside_intensity, s.outside_intensity}) : 1.0);
  const std::array<double, 256> displayed = displayed_intensity(s);
  std::array<float, 256> intensity, raw_intensity;
  for (int g = 0; g < 256; ++g) {
    raw_intensity[g] = static_cast<float>(displayed[g]);
    intensity[g] = static_cast<float>(std::min(displayed[g], clip));
  }
  if (ratio && !distinct_region_means(s.inside_intensity, s.outside_intensity))
    throw std::invalid_argument("fit_polar_snake: likelihood_ratio needs two different positive means, got " +
                                std::to_string(s.inside_intensity) + " and " + std::to_string(s.outside_intensity));
  const bool brighter = ratio ? s.inside_intensity > s.outside_intensity : s.brighter_inside;
  const float sign = brighter ? 1.f : -1.f;
  // The region score of a sample: +1 for tissue, -1 for the medium, linear over region_width_db
  // about region_threshold_db (a dark speckle spot inside scores low only over its own length);
  // or the log-likelihood ratio of the two speckle populations (the header's formula).
  const float shadow_level =
      ratio && s.shadow_db > 0 ? static_cast<float>(std::min(s.inside_intensity, s.outside_intensity) * std::pow(10.0, -s.shadow_db / 10)) : 0.f;
  const double llr_offset = ratio ? std::log(s.outside_intensity / s.inside_intensity) : 0;
  const double llr_slope = ratio ? 1 / s.outside_intensity - 1 / s.inside_intensity : 0;
  std::array<float, 256> tissue;
  for (int g = 0; g < 256; ++g) {
    const double db = g / 255.0 * s.dynamic_range_db - s.dynamic_range_db + s.max_db;
    tissue[g] = sign * static_cast<float>(std::clamp((db - s.region_threshold_db) / (0.5 * s.region_width_db), -1.0, 1.0));
  }
  const double x_lo = image.x0, x_hi = image.x0 + image.cols() * image.pixel_size;
  const double y_lo = image.y0, y_hi = image.y0 + image.rows() * image.pixel_size;

  const int refine = std::max(0, static_cast<int>(std::lround(s.refine_band / step)));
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
    g.step.assign(static_cast<size_t>(n) * J, 0.f);
    g.inside.assign(static_cast<size_t>(n) * J, 0.f);
    const bool keep_samples = s.edge_locator == EdgeLocator::likelihood;
    // The likelihood's samples: clipped as the boxes' are, or, with the line in its model, raw
    // (the clip would flatten the line's peak, and the exponential model expects the speckle's
    // bright tail).
    const std::array<float, 256>& likelihood_samples = s.likelihood_line ? raw_intensity : intensity;
    g.samples_per_ray = J + 2 * win;
    g.samples.assign(keep_samples ? static_cast<size_t>(n) * g.samples_per_ray : 0, 0.f);
    // Ray profiles at half-integer radii (m + 1/2) step, m from base - win, and their prefix sums.
    std::vector<float> prefix(J + 2 * win + 1), region(J + 2 * win + 1);
    std::vector<float> ray_max(n, 0.f);
    // likelihood_ratio: each sample's score, pooled across the rays before it enters the cost.
    const int width = J + 2 * win;
    std::vector<float> region_samples(ratio ? static_cast<size_t>(n) * width : 0);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d& u = rays.direction(k);
      const int m0 = g.base[k] - win;
      prefix[0] = 0, region[0] = 0;
      for (int i = 0; i < J + 2 * win; ++i) {
        const Eigen::Vector2d p = centre + (m0 + i + 0.5) * step * u;
        const int grey = static_cast<int>(image.sample(p.x(), p.y()) + 0.5f);
        prefix[i + 1] = prefix[i] + intensity[grey];
        if (keep_samples) g.samples[static_cast<size_t>(k) * g.samples_per_ray + i] = likelihood_samples[grey];
        if (!ratio) region[i + 1] = region[i] + tissue[grey];
        // The likelihood ratio is affine in the intensity: interpolated in intensity, its mean is kept.
        if (ratio)
          region_samples[static_cast<size_t>(k) * width + i] = static_cast<float>(
              std::clamp(llr_offset + llr_slope * image.sample_through(p.x(), p.y(), raw_intensity), -1.0, 1.0));
      }
      if (ratio && shadow_level > 0) {
        // A sample in a shadow (its window along the ray darker than shadow_level) says nothing.
        for (int i = 0; i < width; ++i) {
          const int lo = std::max(0, i - win / 2), hi = std::min(width, i + win / 2 + 1);
          if ((prefix[hi] - prefix[lo]) < shadow_level * static_cast<float>(hi - lo))
            region_samples[static_cast<size_t>(k) * width + i] = 0.f;
        }
      }
      for (int j = 0; j < J; ++j) {
        // Boundary at radius (base + j) step: the box just inside against the box just outside.
        const float inside = prefix[j + win] - prefix[j], outside = prefix[j + 2 * win] - prefix[j + win];
        const Eigen::Vector2d p = centre + (g.base[k] + j) * step * u;
        const bool in_image = p.x() > x_lo && p.x() < x_hi && p.y() > y_lo && p.y() < y_hi;
        // The DP's contrast is relative, (in - out) / (in + out): the same for an edge darkened by
        // attenuation as for a bright one, and near 1 only where the outside is the medium's
        // darkness, never at a dark patch of speckle inside. The step contrast locates the edge.
        const float c = in_image ? sign * (inside - outside) / (inside + outside + kFloor * win) : 0.f;
        g.contrast[static_cast<size_t>(k) * J + j] = c;
        g.step[static_cast<size_t>(k) * J + j] = in_image ? sign * (inside - outside) / win : 0.f;
        g.inside[static_cast<size_t>(k) * J + j] = inside / win;
        ray_max[k] = std::max(ray_max[k], c);
        // Region energy: minus the tissue score of the band inside the candidate radius (the
        // likelihood ratio's, pooled across rays, below).
        if (!ratio) g.cost[static_cast<size_t>(k) * J + j] = -(region[win + j] - region[win]);
      }
    }
    if (ratio) {
      // Two speckle populations a few dB apart differ little sample by sample: the region score
      // and the relative contrast are averaged over the rays within +-region_pool_width and
      // +-tangential_width of arc (at the radius searched about), as the step contrast is below.
      double mean_radius = 0;
      for (int k = 0; k < n; ++k) mean_radius += (g.base[k] + 0.5 * J) * step / n;
      const double arc = std::max(step, mean_radius * rays.step());
      const int region_half = std::min(n / 8, static_cast<int>(std::lround(s.region_pool_width / arc)));
      const int contrast_half = std::min(n / 8, static_cast<int>(std::lround(s.tangential_width / arc)));
      std::vector<float> sum(width), contrast(g.contrast.size());
      std::vector<int> count(width);
      for (int k = 0; k < n; ++k) {
        pool_neighbours(g.base, k, region_half, region_samples, width, sum, count);
        float cumulative = 0;
        // The cost at state j: minus the pooled score of the samples from the band's start to j.
        for (int i = win; i < win + J; ++i) {
          g.cost[static_cast<size_t>(k) * J + (i - win)] = -cumulative;
          cumulative += count[i] ? sum[i] / count[i] : 0.f;
        }
        pool_neighbours(g.base, k, contrast_half, g.contrast, J, sum, count);
        ray_max[k] = 0;
        for (int j = 0; j < J; ++j) {
          contrast[static_cast<size_t>(k) * J + j] = count[j] ? sum[j] / count[j] : 0.f;
          ray_max[k] = std::max(ray_max[k], contrast[static_cast<size_t>(k) * J + j]);
        }
      }
      g.contrast = std::move(contrast);
    }
    std::vector<float> sorted = ray_max;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    reference = sorted[n / 2];
    if (!(reference > s.min_contrast)) {
      out.status = SnakeStatus::lost;
      break;
    }
    // The ring: two open chains whose seams lie half a ring apart, each used where it is far from its seam.
    const std::vector<int> a = solve_chain(g, n, 0, s.smoothness, s.max_jump_steps);
    const std::vector<int> b = solve_chain(g, n, n / 2, s.smoothness, s.max_jump_steps);
    // Re-centred while an edge lies within the refinement's reach of the band's ends (a blurred
    // edge just outside the band pulls its optimum a few steps in from the end).
    bool at_edge = false;
    const int margin = std::max(1, refine);
    for (int k = 0; k < n; ++k) {
      chosen[k] = (k >= n / 4 && k < 3 * n / 4) ? a[k] : b[k];
      at_edge |= !first && (chosen[k] < margin || chosen[k] > J - 1 - margin);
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
  // Each ray's edge refined within +-refine_band of the DP's choice: by the likelihood
  // (LikelihoodEdge), or (step) to the step contrast's maximum
  // (the relative contrast peaks where the outside is darkest, a PSF width outside the boundary),
  // to a fraction of a step by a parabola through the maximum and its neighbours.
  // The step contrast is first averaged over the rays within +-tangential_width of the ray at the
  // same radius (a 2-D box across the boundary: one ray's boxes hold about one lateral speckle
  // grain, too few to place a blurred edge within a pixel).
  std::vector<float> averaged(J);
  std::vector<int> count(J);
  const int M = g.samples_per_ray;
  std::vector<float> pooled_sum(M);
  std::vector<int> pooled_count(M);
  LikelihoodEdge likelihood;
  // With the line in the likelihood's model the line rule below is not applied.
  const bool line_modelled = s.edge_locator == EdgeLocator::likelihood && s.likelihood_line;
  const std::vector<double> ring = around;  // the DP's radii, for the boundary's direction
  std::vector<float> raw, smooth;           // the line rule's profile across the edge, reused across rays
  for (int k = 0; k < n; ++k) {
    const double arc = std::max(step, (g.base[k] + chosen[k]) * step * rays.step());
    const Eigen::Vector2d& u = rays.direction(k);
    const double dr = (ring[(k + 1) % n] - ring[(k + n - 1) % n]) / (2 * rays.step());
    const Eigen::Vector2d tangent = dr * u + ring[k] * Eigen::Vector2d(-u.y(), u.x());
    // Where the boundary faces the beam (+y) within acos(line_min_cos), as specular echoes do: the
    // likelihood models the line there (likelihood_line), the line rule below looks for it.
    const bool facing = std::abs(tangent.x()) >= s.line_min_cos * tangent.norm();
    int best = chosen[k];
    double edge = best;
    if (s.edge_locator == EdgeLocator::step) {
      const int half = std::min(n / 8, static_cast<int>(std::lround(s.tangential_width / arc)));
      pool_neighbours(g.base, k, half, g.step, J, averaged, count);
      for (int j = 0; j < J; ++j) averaged[j] = count[j] ? averaged[j] / count[j] : 0.f;
      const float* c = averaged.data();
      for (int j = std::max(0, chosen[k] - refine); j <= std::min(J - 1, chosen[k] + refine); ++j)
        if (c[j] > c[best]) best = j;
      double offset = 0;
      if (best > 0 && best < J - 1) {
        const double curvature = c[best - 1] - 2.0 * c[best] + c[best + 1];
        if (curvature < 0) offset = std::clamp(0.5 * (c[best - 1] - c[best + 1]) / curvature, -0.5, 0.5);
      }
      edge = best + offset;
    } else {
      // The rays within +-likelihood_width pooled, as the step contrast's average is.
      const int pooled = std::min(n / 8, static_cast<int>(std::lround(s.likelihood_width / arc)));
      pool_neighbours(g.base, k, pooled, g.samples, M, pooled_sum, pooled_count);
      // The blur along the normal: the PSF's, from the beam's direction (+y: a linear unsteered
      // array) and the depth, and the snake's own bilinear sampling of the pixels (a triangle
      // one pixel wide each side, variance h^2 / 6). Along the ray it is that over
      // |cos(ray, normal)|, taken no smaller than 0.3 (a ray grazing the boundary, where the
      // ring's tangent is least sure, would be told a blur without bound).
      const Eigen::Vector2d normal = Eigen::Vector2d(tangent.y(), -tangent.x()).normalized();
      const double depth = (centre + ring[k] * u).y();
      const double lateral = std::max(s.lateral_blur_per_depth * depth, s.min_lateral_blur);
      const double sigma_n = std::sqrt(std::pow(s.axial_blur * normal.y(), 2) + std::pow(lateral * normal.x(), 2) +
                                       image.pixel_size * image.pixel_size / 6);
      const double cosine = std::max(0.3, std::abs(normal.dot(u)));
      edge = likelihood.locate(pooled_sum, pooled_count, win, chosen[k], std::max(0, chosen[k] - refine),
                               std::min(J - 1, chosen[k] + refine), sigma_n / cosine / step, s.noise_intensity,
                               s.likelihood_line && facing);
      best = std::clamp(static_cast<int>(std::lround(edge)), 0, J - 1);
    }
    // A specular line (the boundary's own echo, centred on it) near the step's edge is where the
    // boundary is: the step detector puts the edge on the line's outer flank. Looked for only where
    // the boundary faces the beam.
    if (s.line_ratio > 0 && brighter && facing && !line_modelled) {
      const int reach = std::max(1, static_cast<int>(std::lround(s.line_reach / step)));
      raw.assign(2 * reach + 5, 0.f);
      // Averaged across the ray over +-tangential_width (5 lines): the line runs along the
      // boundary, a speckle peak does not.
      const Eigen::Vector2d across = s.tangential_width / 2 * Eigen::Vector2d(-u.y(), u.x());
      for (int i = 0; i < static_cast<int>(raw.size()); ++i) {
        const Eigen::Vector2d p = centre + (g.base[k] + best - reach - 2 + i) * step * u;
        raw[i] = 0;
        for (int t = -2; t <= 2; ++t) {
          const Eigen::Vector2d q = p + static_cast<double>(t) * across;
          raw[i] += 0.2f * raw_intensity[static_cast<int>(image.sample(q.x(), q.y()) + 0.5f)];
        }
      }
      int peak = -1;
      float peak_value = 0;
      smooth.assign(raw.size(), 0.f);
      for (int i = 1; i + 1 < static_cast<int>(raw.size()); ++i)
        smooth[i] = 0.25f * raw[i - 1] + 0.5f * raw[i] + 0.25f * raw[i + 1];
      for (int i = 3; i + 3 < static_cast<int>(raw.size()); ++i)
        if (smooth[i] > peak_value) peak_value = smooth[i], peak = i;
      // Against the tissue a box further in (the box just inside the edge holds the line itself).
      const float level = g.inside[static_cast<size_t>(k) * J + std::clamp(best - win, 0, J - 1)];
      if (peak >= 0 && peak_value > s.line_ratio * std::max(level, 1e-3f) && peak_value >= smooth[peak - 1] &&
          peak_value >= smooth[peak + 1]) {
        const double curvature = smooth[peak - 1] - 2.0 * smooth[peak] + smooth[peak + 1];
        const double frac = curvature < 0 ? std::clamp(0.5 * (smooth[peak - 1] - smooth[peak + 1]) / curvature, -0.5, 0.5) : 0;
        edge = best - reach - 2 + peak + frac;
      }
    }
    around[k] = (g.base[k] + edge) * step;
  }
  out.radius = around;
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

bool distinct_region_means(double inside, double outside) {
  return inside > 0 && outside > 0 && std::abs(std::log(inside / outside)) > 1e-3;
}

namespace {
// The mean displayed intensity of the 5 x 5 pixels about (r, c), those inside the image.
double box_mean(const GrayImage& image, const std::array<double, 256>& displayed, int r, int c) {
  double sum = 0;
  int count = 0;
  for (int dr = -2; dr <= 2; ++dr)
    for (int dc = -2; dc <= 2; ++dc) {
      const int rr = r + dr, cc = c + dc;
      if (rr < 0 || cc < 0 || rr >= image.rows() || cc >= image.cols()) continue;
      sum += displayed[image.pixels(rr, cc)], ++count;
    }
  return sum / count;
}
}  // namespace

RegionMeans learn_region_means(const GrayImage& image, const Eigen::Vector2d& centre, double radius,
                               const PolarSnakeSettings& s, double inner_fraction, double outer_from, double outer_to) {
  RegionMeans out;
  const std::array<double, 256> displayed = displayed_intensity(s);
  // Each pixel's region: 1 inside, 2 the ring, 0 neither.
  auto region_of = [&](int r, int c) {
    const Eigen::Vector2d p(image.x0 + (c + 0.5) * image.pixel_size, image.y0 + (r + 0.5) * image.pixel_size);
    const double d = (p - centre).norm() / radius;
    if (d <= inner_fraction) return 1;
    return d >= outer_from && d <= outer_to && image.pixels(r, c) > 0 ? 2 : 0;
  };
  // Every candidate pixel: its region and (with shadow_db) its 5 x 5 mean intensity.
  struct Candidate {
    int region;
    double intensity, local;
  };
  std::vector<Candidate> candidates;
  for (int r = 0; r < image.rows(); ++r)
    for (int c = 0; c < image.cols(); ++c)
      if (const int region = region_of(r, c))
        candidates.push_back({region, displayed[image.pixels(r, c)], s.shadow_db > 0 ? box_mean(image, displayed, r, c) : 0.0});
  // With shadow_db: a shadow is that far below the darker region's median local mean (the darker
  // population's level, as fit_polar_snake's rule is below the darker mean).
  double shadow_level = -1;
  if (s.shadow_db > 0) {
    std::array<std::vector<double>, 2> local;
    for (const Candidate& c : candidates) local[c.region - 1].push_back(c.local);
    double darker = std::numeric_limits<double>::infinity();
    for (std::vector<double>& v : local) {
      if (v.empty()) continue;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      darker = std::min(darker, v[v.size() / 2]);
    }
    if (std::isfinite(darker)) shadow_level = darker * std::pow(10.0, -s.shadow_db / 10);
  }
  double inside = 0, outside = 0;
  for (const Candidate& c : candidates) {
    if (shadow_level > 0 && c.local < shadow_level) continue;
    if (c.region == 1) inside += c.intensity, ++out.inside_pixels;
    else outside += c.intensity, ++out.outside_pixels;
  }
  if (out.inside_pixels) out.inside = inside / out.inside_pixels;
  if (out.outside_pixels) out.outside = outside / out.outside_pixels;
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
