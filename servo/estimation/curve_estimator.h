// Model-free estimation of the surface normal at a contour point (paper section IV).
//
// For one polar angle gamma, the contour points seen in successive images, expressed in the
// initial probe frame {Ri} through the robot odometry, iP = (ix, iy, iz), lie on a 3-D curve of
// the surface, fitted by the planar quadratic of eq. 42:
//   ix = eta2 iz^2 + eta1 iz + eta0,   iy = tau2 iz^2 + tau1 iz + tau0
// Theta = (eta2, tau2, eta1, tau1, eta0, tau0), Y = (ix, iy) = Phi^T Theta (eq. 43-44), with
//   Phi^T = [[iz^2, 0, iz, 0, 1, 0], [0, iz^2, 0, iz, 0, 1]].
// It is tracked by recursive least squares with Kreisselmeier's stabilisation (eq. 46-47):
//   Theta[t] = Theta[t-1] + F[t] Phi (Y - Phi^T Theta[t-1])
//   F^-1[t]  = beta F^-1[t-1] + Phi Phi^T + (1 - beta) beta0 I6
// and started from a batch least-squares fit over a window of images.
// Both coordinates share one regressor phi = (iz^2, iz, 1): Phi Phi^T = (phi phi^T) (x) I2 in
// Theta's interleaved order, and F^-1 stays A (x) I2 from its start f0^-1 I6. So the estimator
// keeps the 3 x 3 information matrix A and solves with it, which is eq. 46-47 exactly at an
// eighth of the 6 x 6 cost. The curve's tangent at P,
// i_dt = (2 eta2 iz + eta1, 2 tau2 iz + tau1, 1) (eq. 49), crossed with the contour's in-plane
// tangent d_i gives the normal n = d_i x d_t (eq. 41).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "servo/se3.h"

namespace usvs::servo {

using CurveParameters = Eigen::Matrix<double, 6, 1>;  // (eta2, tau2, eta1, tau1, eta0, tau0)

struct RlsSettings {
  double beta = 0.8;             // forgetting factor, 0 < beta <= 1
  double f0 = 1e6;               // F[t0] = f0 I6, 0 < f0 <= 1/beta0
  double beta0 = 1.0 / (20 * 1e6);  // stabilisation floor of F^-1
};

// Phi (6 x 2) of eq. 44 at depth iz.
Eigen::Matrix<double, 6, 2> curve_regressor(double iz);

// Batch least squares over points (ix, iy, iz): the initial estimate Theta0, minimising
//   sum |Y - Phi^T Theta|^2 + prior_precision |Theta|^2.
// A prior_precision of 1/f0 is the recursive estimator's own prior (F[t0] = f0 I6): in SI units
// it leaves the offsets and slopes to the data but shrinks a curvature that a few millimetres of
// noisy depth cannot determine (sum iz^4 ~ 1e-9 << 1e-6), which keeps the tangent from being
// extrapolated along a noise-fitted parabola. Returns false (and leaves `theta` unchanged) when
// the points do not determine the curve (fewer than three distinct iz).
bool fit_curve(const std::vector<Eigen::Vector3d>& points, CurveParameters& theta, double prior_precision = 0);

// One angle's stabilised recursive least-squares estimator (eq. 46-47).
class CurveRls {
 public:
  explicit CurveRls(const RlsSettings& settings = {});
  void reset(const CurveParameters& theta0);
  void update(const Eigen::Vector3d& point_i);  // a new contour point, in {Ri}
  const CurveParameters& theta() const { return theta_; }
  // Tangent of the curve at depth iz, in {Ri} (eq. 49).
  Eigen::Vector3d tangent(double iz) const;

 private:
  RlsSettings settings_;
  CurveParameters theta_ = CurveParameters::Zero();
  Eigen::Matrix3d information_;  // A, with F^-1 = A (x) I2
};

// n = d_i x d_t (eq. 41): the surface normal from the in-plane contour tangent d_i and the
// out-of-plane curve tangent d_t, both in the probe frame.
Eigen::Vector3d normal_from_tangents(const Eigen::Vector3d& in_plane_tangent, const Eigen::Vector3d& curve_tangent);

}  // namespace usvs::servo
