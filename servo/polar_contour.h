// Contour points indexed by polar angle (paper section IV): a fixed set of angles
// gamma_k = 2 pi k / N around a centre (the section's centre of gravity, or in the loop the
// previous image's observed one), counter-clockwise from the image x axis, and the contour point
// on each ray. The model-free estimator follows each angle's point
// from image to image.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "servo/section.h"

namespace usvs::servo {

struct PolarSample {
  bool valid = false;            // a contour crosses this ray (false: dropped or missed)
  Eigen::Vector2d point = Eigen::Vector2d::Zero();   // image plane, probe frame [m]
  Eigen::Vector2d outward = Eigen::Vector2d::Zero(); // unit in-plane contour normal (outward for
                                                     // a counter-clockwise contour)
  Eigen::Vector3d surface_normal = Eigen::Vector3d::Zero();  // the segment's normal (truth)
  int crossings = 0;             // > 1 where the section is not star-shaped about the centre
  Eigen::Vector2d tangent = Eigen::Vector2d::Zero();  // set by smooth_polar (zero: not set)
};

struct PolarContour {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // centre of gravity the rays start from
  std::vector<PolarSample> samples;                  // index k: gamma_k = 2 pi k / N
  bool star_shaped = true;        // every ray crossed the contours exactly once
  int valid_count() const;
  // The valid samples in angle order as one closed polygon, with per-segment normals given by
  // `vertex_normals` (one per sample, averaged over each segment's two ends); when null, the
  // samples' surface normals are used.
  Contour polygon(const std::vector<Eigen::Vector3d>* vertex_normals = nullptr) const;
};

// The fixed ray directions u_k = (cos gamma_k, sin gamma_k), gamma_k = 2 pi k / N: computed once
// per episode rather than N sines and cosines per image.
class PolarRays {
 public:
  explicit PolarRays(int count);  // count >= 3
  int count() const { return static_cast<int>(directions_.size()); }
  double step() const { return step_; }  // 2 pi / N
  const Eigen::Vector2d& direction(int k) const { return directions_[k]; }

 private:
  std::vector<Eigen::Vector2d> directions_;
  double step_;
};

// Samples `section` on the rays from its centre of gravity; on each ray the outermost crossing
// is kept (where the section is not star-shaped the ray crosses more than once: flagged).
// O(segments + rays).
PolarContour sample_polar(const Section& section, const PolarRays& rays);
PolarContour sample_polar(const Section& section, int angle_count);
// The same on rays from a given origin (image plane, probe frame), e.g. the centre of gravity of
// the previous image's observed contour, which is all a real system has: the true section's
// centre is unknown to it. An origin outside the section leaves the rays that miss it invalid.
PolarContour sample_polar(const Section& section, const PolarRays& rays, const Eigen::Vector2d& origin);


// The in-plane tangent at sample k from its valid neighbours (central difference around the
// contour: the nearest valid sample on either side within half a turn; one-sided where one side
// has none, as at either end of an arc of valid rays shorter than half a turn), as a 3-D
// probe-frame vector with z = 0; zero when k has no valid neighbour within half a turn.
Eigen::Vector3d polar_tangent(const PolarContour& contour, int k);

// Denoises a noisy polar contour in place: on each ray, the radius r(gamma) is replaced by a
// local quadratic least-squares fit (Savitzky-Golay) over the valid samples within
// +-half_window rays, and the sample's in-plane tangent by the fit's derivative,
// d = r' u + r u_perp. A one-pixel noise on 1-degree rays makes central-difference tangents
// tens of degrees wrong; a window of +-8 rays (about 5 mm of contour) brings that to a few.
// half_window = 0 leaves the points and uses central differences. `rays` are the rays the
// contour was sampled on (std::invalid_argument when their count differs).
void smooth_polar(PolarContour& contour, const PolarRays& rays, int half_window);

}  // namespace usvs::servo
