// Feedforward compensation of a periodic feature disturbance (physiological motion).
//
// With a moving object the features obey s_dot = L v + d(t), where d is the feature velocity the
// object's own motion causes. The paper's law (eq. 55-56) leaves a tracking error of about
// |d| / lambda. The compensated law is
//   v = -L_hat^+ (lambda e + d_hat(t + dt/2))
// where d_hat is estimated from what the servo sees and what the robot knows of its own motion:
//   d_k = (s_k - s_(k-1)) / dt - L_hat u_k,   u_k = log(X_(k-1)^-1 X_k) / dt
// (X: the odometry's probe pose; an alpha difference taken modulo pi), fitted by recursive least
// squares with exponential forgetting on a truncated Fourier series of the breathing period T,
//   d(t) ~ a_0 + sum_(h=1..H) a_h cos(2 pi h t / T) + b_h sin(2 pi h t / T),
// and predicted half a servo period ahead (the middle of the interval the command acts over).
// This is the repetitive / Fourier-series estimator of periodic motion compensation (Bebek and
// Cavusoglu, IEEE T-RO 2007; Yuen, Kesner, Vasilyev, del Nido, Howe, MICCAI 2008; Nadeau and
// Krupa's ultrasound servoing with periodic motion rejection, IROS 2011), reduced to its
// estimator. With H = 0 it estimates a constant disturbance: an integral-like action.
#pragma once

#include <Eigen/Core>

#include "servo/features.h"
#include "servo/se3.h"

namespace usvs::servo {

struct PeriodicEstimatorSettings {
  double period = 4;        // T [s], the breathing period (known from a respiratory sensor)
  int harmonics = 2;        // H; the Lujan shape cos^(2n) has harmonics up to n
  double forgetting = 0.99; // RLS forgetting factor per sample (memory ~ 1 / (1 - beta) samples)
  double prior = 1;         // initial covariance f0 I of the coefficients (feature units / s)
};

// The feature disturbance of one servo period: (s_k - s_(k-1)) / dt - L u, u the probe's own body
// twist over the period, the difference taken as feature_error takes it in `set`. Only `features`
// rows are kept (others zero).
FeatureVector feature_disturbance(const FeatureVector& s_now, const FeatureVector& s_before,
                                  const Matrix6d& L, const Vector6d& probe_twist, double dt,
                                  const FeatureMask& features, const FeatureSet& set = {});

class PeriodicDisturbanceEstimator {
 public:
  explicit PeriodicDisturbanceEstimator(const PeriodicEstimatorSettings& settings);
  // One measured disturbance d at time t [s] (RLS update, eq. 46-47's form with beta0 = 0).
  void update(double t, const FeatureVector& d);
  // The predicted disturbance at time t (zero before 2 (2H + 1) updates).
  FeatureVector predict(double t) const;
  int samples() const { return samples_; }

 private:
  Eigen::VectorXd basis(double t) const;
  PeriodicEstimatorSettings settings_;
  Eigen::MatrixXd P_;      // (2H+1) square covariance
  Eigen::MatrixXd theta_;  // (2H+1) x 6 coefficients
  int samples_ = 0;
};

}  // namespace usvs::servo
