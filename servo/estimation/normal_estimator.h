// The model-free normal estimator of section IV: one quadratic-curve fit (curve_estimator.h) per
// polar angle, in the initial probe frame {Ri}, fed by the robot's odometry.
//   - learning: while the probe moves away from the target, the points of the last `window`
//     images are kept per angle; initialize() fits each angle by batch least squares (Theta0);
//   - tracking: update() feeds each new image's points to the angle's stabilised RLS;
//   - normals(): n = d_i x d_t (eq. 41) at each sample of the current image, with d_t the
//     curve's tangent (eq. 49) rotated into the current probe frame.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <vector>

#include "servo/estimation/curve_estimator.h"
#include "servo/polar_contour.h"

namespace usvs::servo {

struct NormalEstimatorSettings {
  RlsSettings rls;
  int window = 60;  // images in the batch fit of the initial estimate
  // Persistent excitation: an angle's recursive fit takes a new point only once the point has
  // moved this far along iz since the last point it took. Near convergence the probe barely
  // moves out of plane; without the gate, forgetting (beta < 1) then lets image noise over
  // nearly equal depths drive the slope estimates (and the normals) anywhere. 0 disables it.
  double min_depth_step = 1e-4;  // m
  // The batch fit of the initial estimate shrinks the curve towards zero with the recursive
  // estimator's own prior, precision 1/f0 (fit_curve). The paper's batch fit has none: false.
  bool batch_prior = true;
  // false: the batch fit of the learning phase is kept for the whole servo (update() is a no-op).
  // The odometry places points in {Ri} as if the object were still; where it moves (a breathing
  // organ), every recursive update fits the organ's motion into the curves, and keeping the
  // estimate learned while it was still (a breath-hold) is the robust choice. The paper: true.
  bool recursive = true;
};

class NormalEstimator {
 public:
  NormalEstimator(int angle_count, const NormalEstimatorSettings& settings);

  // Fixes {Ri}: the odometry pose of the probe (in any fixed frame) at the first image.
  void set_initial_frame(const Eigen::Isometry3d& X_BI);
  bool has_initial_frame() const { return has_initial_frame_; }
  // Stores the valid samples of an image taken at odometry pose X_BS (learning phase).
  void observe(const PolarContour& contour, const Eigen::Isometry3d& X_BS);
  // Batch-fits every angle over its stored window; returns the number of angles fitted. Angles
  // that cannot be fitted (too few distinct depths) start from zero curvature through their
  // last point.
  int initialize();
  bool initialized() const { return initialized_; }
  // Feeds an image's valid samples to the recursive estimators (tracking phase).
  void update(const PolarContour& contour, const Eigen::Isometry3d& X_BS);
  // Estimated surface normal at each sample of `contour` (probe frame); zero where the sample
  // is invalid or has no in-plane tangent.
  std::vector<Eigen::Vector3d> normals(const PolarContour& contour, const Eigen::Isometry3d& X_BS) const;

  int angle_count() const { return static_cast<int>(rls_.size()); }
  // Changes whenever the curves do (initialize, or an update some angle took): normals() of a
  // fixed contour and pose are the same until it changes.
  std::uint64_t revision() const { return revision_; }

 private:
  // The current image's frame in {Ri}, once per image, and an image point expressed in {Ri}.
  Eigen::Isometry3d image_to_initial(const Eigen::Isometry3d& X_BS) const;
  static Eigen::Vector3d to_initial(const Eigen::Vector2d& p_S, const Eigen::Isometry3d& X_IS);

  NormalEstimatorSettings settings_;
  Eigen::Isometry3d X_IB_ = Eigen::Isometry3d::Identity();  // inverse of the initial pose
  bool has_initial_frame_ = false;
  bool initialized_ = false;
  std::vector<CurveRls> rls_;
  std::vector<std::deque<Eigen::Vector3d>> window_;
  std::vector<double> last_depth_;  // iz of the last point each recursive fit took
  std::uint64_t revision_ = 0;
};

// Angle between two normals regardless of sign and length, in radians, in [0, pi/2], and its
// cosine (in [0, 1]; decreasing in the angle, so percentiles of angles are acos of percentiles
// of cosines taken from the other end, one acos per percentile instead of one per normal).
double normal_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
double normal_cosine(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace usvs::servo
