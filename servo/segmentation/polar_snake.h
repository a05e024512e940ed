// A polar active contour on a B-mode image (the paper's section V, after Collewet's polar snake,
// ref. [20]): the contour is one radius per polar angle around a centre, r_k on ray
// gamma_k = 2 pi k / N (servo::PolarRays), and minimises
//   E = sum_k D_k(r_k) + smoothness * sum_k ((r_k - r_{k-1}) / radial_step)^2
// with D_k a region energy along ray k: minus the summed tissue score of the band inside r (each
// sample scores +1 as tissue, -1 as the medium, ramping over region_width_db about
// region_threshold_db of the grey level's dB), so the ring balloons through speckle and stops at
// the medium's darkness. With region = likelihood_ratio the medium is tissue too (an organ in fat,
// a lesion in liver): each sample scores its log-likelihood ratio, inside against outside, of two
// fully developed speckle populations whose echo intensity is exponential about the means
// inside_intensity and outside_intensity (learned from the first image, learn_region_means),
//   score(I) = ln(mu_out / mu_in) + I (1 / mu_out - 1 / mu_in), clamped to +-1,
// so the ring grows while the band is likelier inside than out, at any contrast and either sign
// (Goodman, Speckle Phenomena in Optics, 2007, ch. 3: the intensity of developed speckle is
// exponential; the region term of Chan-Vese-like statistical snakes, e.g. Sarti et al., IEEE TMI
// 24(6), 2005, "Maximum likelihood segmentation of ultrasound images with Rayleigh distribution"). The minimum over the radii within +-search_band of the initial contour
// is global along the ring, by dynamic programming (two open chains with their seams half a ring
// apart), repeated while the optimum comes near the band's ends. Each ray's edge is then located
// to a fraction of a step: at the maximum, within +-refine_band, of the step contrast (inside box
// minus outside box, `window` each) of the echo intensity (the 8-bit image expanded back through
// its known log compression; speckle's mean intensity is the tissue blurred by |PSF|^2, half the
// tissue's on the boundary) averaged over the rays within +-tangential_width; where the boundary
// faces the beam, at the peak of its specular line if one stands out near that edge (the step
// detector would sit on the line's outer flank). With edge_locator = likelihood the edge is instead
// the maximum likelihood one within +-refine_band (the specular line's rule, after it, still
// applies): the echo intensity of fully developed speckle
// is exponential about its mean, which falls through the edge as the PSF-blurred step (Goodman,
// Speckle Phenomena in Optics, 2007, ch. 3; Wagner et al., IEEE Trans. Sonics Ultrason. 30(3),
// 1983), so each sample counts by what it says of the edge, most in the darkening tail outside
// it, where the box detector weighs it like any other. On the default phantom it halves the
// features' spread. With likelihood_line the boundary's specular line is in its model too, and on
// a clean image every ray is within a pixel. Its bias depends on the blur and floor it is told; it
// cancels in s - s*, as s* comes from the same snake. Initialised from the previous frame's contour;
// the first frame from a seed point, searching [min_radius, max_radius].
// Failures are reported, not used: rays whose relative contrast (in - out) / (in + out) at the
// ring's radius is below edge_threshold of the median are lost (invalid samples); too many lost
// rays, an area grown (leak) or shrunk (collapse) by more than max_area_change against the
// initial contour, are statuses.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "servo/gray_image.h"
#include "servo/polar_contour.h"

namespace usvs::servo {

// How each ray's edge is placed after the ring's dynamic programme (PolarSnakeSettings::edge_locator).
enum class EdgeLocator {
  step,        // the step contrast's maximum (inside box minus outside box)
  likelihood,  // the maximum likelihood edge of the speckle's intensity under a blurred step
};
const char* edge_locator_name(EdgeLocator locator);
// Every locator's name, in enum order.
const std::vector<std::string>& edge_locator_names();
// The locator named `name` (one of edge_locator_names(); any other is step).
EdgeLocator edge_locator_from_name(const std::string& name);

// The region energy's sample score (PolarSnakeSettings::region).
enum class RegionModel {
  threshold,         // +1 above region_threshold_db, -1 below (tissue in an anechoic medium)
  likelihood_ratio,  // the log-likelihood ratio of the inside's and the outside's speckle (tissue in tissue)
};
const char* region_model_name(RegionModel model);
const std::vector<std::string>& region_model_names();
RegionModel region_model_from_name(const std::string& name);

struct PolarSnakeSettings {
  double search_band = 0.0015;     // m: radii searched on each side of the initial contour
  double radial_step = 1.5e-4;     // m: the radius grid (half a 0.3 mm pixel)
  double window = 1.2e-3;          // m: each box of the step detector
  double smoothness = 0.05;        // weight of a one-step radius change between neighbouring rays
  int max_jump_steps = 4;          // largest radius change between neighbouring rays [steps]
  double min_radius = 2e-3;        // m: first frame's search range, and the collapse limit
  double max_radius = 0.05;        // m
  double edge_threshold = 0.3;     // a ray whose contrast is below this x the median is lost
  double min_contrast = 0.1;       // ... or below this amplitude step (x the unit speckle RMS)
  double max_lost_fraction = 0.4;  // more lost rays: the contour is lost
  double max_area_change = 0.25;   // relative to the initial contour: leak or collapse
  int max_iterations = 4;          // band re-centrings
  bool brighter_inside = true;     // echogenic object in an anechoic medium (the phantom)
  double region_threshold_db = -15;  // tissue / medium threshold of the region energy [dB re unit speckle]
  double region_width_db = 20;     // the region score ramps from -1 to +1 over this [dB]
  RegionModel region = RegionModel::threshold;
  // likelihood_ratio: the mean echo intensities inside and outside (x unit speckle intensity; the
  // contrast's sign replaces brighter_inside).
  double inside_intensity = 1, outside_intensity = 0.25;
  // likelihood_ratio: the sample scores are averaged over the rays within +-this of arc, and the
  // relative contrast (the lost-ray test) over +-tangential_width [m].
  double region_pool_width = 1.5e-3;
  // likelihood_ratio: an acoustic shadow (behind a rib, gas) or an anechoic vessel is darker than
  // both populations, and the ratio would score it as the darker one. With shadow_db > 0, a sample
  // whose mean intensity over `window` along its ray is more than shadow_db below the darker
  // population's mean scores 0 (no evidence either way: the ring crosses it by its smoothness), and
  // learn_region_means leaves such pixels out of both means. 0: off.
  double shadow_db = 0;
  double intensity_clip = 4.0;     // echo intensity ceiling (x the unit speckle intensity)
  double refine_band = 6e-4;       // m: each ray's edge refined within this of the ring's choice ...
  double tangential_width = 1.2e-3; // m: ... on the step contrast averaged over the rays this near
  double line_ratio = 1.2;         // a specular line: a peak this many times the inside's intensity ...
  double line_reach = 6e-4;        // m: ... within this of the step's edge ...
  double line_min_cos = 0.7;       // ... where the boundary's normal is this near the beam (|cos|)
  EdgeLocator edge_locator = EdgeLocator::step;
  // likelihood: the echo intensity I of fully developed speckle is exponential about its mean
  // mu(d) = A Phi(-d / sigma) + noise_intensity at a distance d outside the boundary (A the
  // tissue's local level, profiled out), sigma the mean intensity's edge blur along the normal:
  // sigma^2 = (axial_blur n_beam)^2 + (lateral_blur n_across)^2 + h^2 / 6, lateral_blur =
  // max(lateral_blur_per_depth * depth, min_lateral_blur) (dynamic receive focusing), the last term
  // the snake's own bilinear sampling of pixels h wide, for beams along +y (a linear unsteered
  // array; the scene refuses it with a convex or steered one). The blur fields are the PSF's in
  // intensity (the standard deviation of |PSF|^2): the defaults are the default 3.5 MHz probe's
  // (sim::edge_blur of sim::BmodeParameters{}), and a B-mode scene tells the snake its own probe's.
  // With likelihood_line, where the boundary faces the beam within acos(line_min_cos), the mean
  // also holds the boundary's specular line, B exp(-d^2 / (2 sigma^2)) (its mean intensity is the
  // squared PSF across the boundary, of the same sigma), B profiled out per candidate, the samples
  // of every ray not clipped (also where the line is not modelled), and the line rule is not
  // applied. The samples are otherwise the intensities clipped at intensity_clip, as the step's.
  // The display's black (grey 0) is read as its intensity, 3.2e-3, above noise_intensity: where
  // the tissue fades into black the edge is held out. (A likelihood censored at black, tried, lost
  // the contour or the target in 3 of soft-tissue-bmode's seeds 0-9; why was not traced.)
  double likelihood_width = 5e-4;          // m: the rays pooled, within +-this along the contour
  double axial_blur = 9.7221e-5;           // m
  double lateral_blur_per_depth = 6.6062e-3;  // m per m of depth
  double min_lateral_blur = 1.3212e-4;     // m
  bool likelihood_line = false;            // the specular line in the mean's model
  double noise_intensity = 2e-3;           // x the unit speckle intensity (below the display's black, 3.2e-3)
  // The image's log compression (sim/imaging/bmode.h): grey g is 10^((g/255 DR - DR + max)/20).
  double dynamic_range_db = 50, max_db = 25;
};

enum class SnakeStatus { ok, lost, leaked, collapsed };
const char* snake_status_name(SnakeStatus status);

struct SnakeResult {
  PolarContour contour;          // found rays valid (points, outward normals, crossings = 1)
  std::vector<double> radius;    // every ray's radius [m], lost ones included (smoothness-filled)
  SnakeStatus status = SnakeStatus::ok;
  double energy = 0;             // E at the optimum (dimensionless: contrast over the median)
  int iterations = 0;            // dynamic-programming passes run
  int lost_rays = 0;
  double area = 0;               // m^2, of the polar polygon of all rays
};

// `initial_radius`: one radius per ray from `centre` (the previous contour resampled), or empty
// for the first frame (the search spans [min_radius, max_radius] around the seed `centre`).
// Throws std::invalid_argument when initial_radius has another size than the rays.
SnakeResult fit_polar_snake(const GrayImage& image, const PolarRays& rays, const Eigen::Vector2d& centre,
                            const std::vector<double>& initial_radius, const PolarSnakeSettings& settings);

// The mean echo intensities (x unit speckle intensity, through the display's log compression) of
// a user's seed: inside, the pixels within inner_fraction * radius of `centre`; outside, the
// pixels shown (grey > 0) in the ring [outer_from, outer_to] * radius: the likelihood_ratio
// model's means, learned from the first image. With settings.shadow_db > 0, the pixels whose mean
// intensity over 5 x 5 pixels is more than shadow_db below the darker region's median of those
// means are left out (a shadow, a vessel). Zero for a region with no pixel.
struct RegionMeans {
  double inside = 0, outside = 0;
  int inside_pixels = 0, outside_pixels = 0;
};
// Whether two means make a likelihood-ratio region: both positive and apart by more than 0.1 %
// (fit_polar_snake throws on any other pair).
bool distinct_region_means(double inside, double outside);
RegionMeans learn_region_means(const GrayImage& image, const Eigen::Vector2d& centre, double radius,
                               const PolarSnakeSettings& settings, double inner_fraction = 0.6,
                               double outer_from = 1.4, double outer_to = 2.0);

// The previous contour's radius on each ray from a new centre (its polygon resampled; rays that
// miss it take the mean radius): the next frame's initial contour.
std::vector<double> radii_from(const PolarContour& previous, const PolarRays& rays, const Eigen::Vector2d& centre);

}  // namespace usvs::servo
