#include "servo/intensity/intensity_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "servo/intensity/intensity_features.h"
#include "servo/se3.h"

namespace usvs::servo {
namespace {

TEST(IntensityLaw, StepIsTheOffsetOfALinearImage) {
  // I = I* + L xi exactly: the least-squares step is xi and the command -lambda xi.
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  const int n = 500;
  Eigen::MatrixXd L(n, 6);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 6; ++j) L(i, j) = normal(rng) * (j < 3 ? 1e4 : 2e2);
  Eigen::VectorXd I_desired(n);
  for (int i = 0; i < n; ++i) I_desired[i] = 100 + 10 * normal(rng);
  const Vector6d xi = (Vector6d() << 1e-3, -2e-3, 5e-4, 0.01, -0.02, 0.03).finished();
  ControlLawParameters p;
  p.gain = 0.7;
  IntensityLaw law(p, InteractionChoice::desired);
  law.set_target(I_desired, L);
  law.observe(I_desired + L * xi);
  EXPECT_LT((law.step() - xi).norm(), 1e-9);
  EXPECT_LT((law.command().velocity + 0.7 * xi).norm(), 1e-9);
  EXPECT_NEAR(law.error_rms(), std::sqrt((L * xi).squaredNorm() / n), 1e-9);
  // A speed limit scales the command, not the step (the convergence test reads the step).
  ControlLawParameters limited = p;
  limited.max_translation_speed = 1e-4;
  IntensityLaw slow(limited, InteractionChoice::desired);
  slow.set_target(I_desired, L);
  slow.observe(I_desired + L * xi);
  EXPECT_TRUE(slow.command().limited);
  EXPECT_NEAR(slow.command().velocity.head<3>().norm(), 1e-4, 1e-12);
  EXPECT_LT((slow.step() - xi).norm(), 1e-9);
  // The current and mean choices read the image's own L: with the same L, the same step.
  IntensityLaw mean(p, InteractionChoice::mean);
  mean.set_target(I_desired, L);
  EXPECT_THROW(mean.observe(I_desired + L * xi), std::invalid_argument);
  mean.observe(I_desired + L * xi, &L);
  EXPECT_LT((mean.step() - xi).norm(), 1e-9);
}

TEST(IntensityLaw, SingularInteractionNeverLooksSettled) {
  ControlLawParameters p;
  IntensityLaw law(p, InteractionChoice::desired);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(50, 6);
  L.col(0).setOnes();  // one direction seen, five not
  law.set_target(Eigen::VectorXd::Zero(50), L);
  law.observe(Eigen::VectorXd::Ones(50));
  EXPECT_TRUE(law.command().singular);
  EXPECT_TRUE(law.command().velocity.isZero());
  EXPECT_TRUE((law.step().array() >= IntensityLaw::kUnsettledStep).all());
}

// The closed loop on an analytic tissue: the probe, moved by the law's twist, returns to the
// target pose from a millimetre and a few degrees away.
double tissue(const Eigen::Vector3d& q) {
  // Three blobs across the plane over a ramp out of it: every direction of the pose changes the image.
  return 90 + 800 * q.z() + 60 * std::exp(-(q - Eigen::Vector3d(0.003, 0.015, 0.002)).squaredNorm() / (2 * 0.006 * 0.006)) +
         40 * std::exp(-(q - Eigen::Vector3d(-0.008, 0.024, -0.004)).squaredNorm() / (2 * 0.005 * 0.005)) +
         50 * std::exp(-(q - Eigen::Vector3d(0.010, 0.030, 0.001)).squaredNorm() / (2 * 0.004 * 0.004));
}

IntensityField image_at(const Eigen::Isometry3d& X) {
  IntensityField f;
  f.pixel_size = 5e-4;
  f.x0 = -0.02, f.y0 = 0;
  f.values.resize(80, 80);
  for (int r = 0; r < 80; ++r)
    for (int c = 0; c < 80; ++c)
      f.values(r, c) = static_cast<float>(tissue(X * Eigen::Vector3d(f.x0 + (c + 0.5) * 5e-4, (r + 0.5) * 5e-4, 0)));
  return f;
}

TEST(IntensityLaw, ClosedLoopReturnsToTheTargetPose) {
  const IntensityGrid grid(ViewMask::Constant(80, 80, true), {.blur_pixels = 0, .stride = 2});
  const Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  const double d = 5e-4;
  ControlLawParameters p;
  p.gain = 1.0;
  for (const InteractionChoice choice : {InteractionChoice::desired, InteractionChoice::current}) {
    IntensityLaw law(p, choice);
    law.set_target(grid.intensities(image_at(target)),
                   grid.interaction(image_at(target), image_at(target * Eigen::Translation3d(0, 0, -d)),
                                    image_at(target * Eigen::Translation3d(0, 0, d)), d));
    Eigen::Isometry3d X = target * twist_exp((Vector6d() << 1e-3, -1e-3, 1e-3, 0.03, -0.02, 0.04).finished(), 1.0);
    const double dt = 0.1;
    for (int k = 0; k < 150; ++k) {
      const IntensityField now = image_at(X);
      if (choice == InteractionChoice::current) {
        const Eigen::MatrixXd L = grid.interaction(now, image_at(X * Eigen::Translation3d(0, 0, -d)),
                                                   image_at(X * Eigen::Translation3d(0, 0, d)), d);
        law.observe(grid.intensities(now), &L);
      } else {
        law.observe(grid.intensities(now));
      }
      ASSERT_FALSE(law.command().singular);
      X = X * twist_exp(law.command().velocity, dt);
    }
    const PoseError e = pose_error(X, target);
    EXPECT_LT(e.position_norm(), 1e-5) << interaction_choice_name(choice);
    EXPECT_LT(e.rotation_norm(), 1e-3) << interaction_choice_name(choice);
    // What the convergence test reads: the step is as small as the pose error.
    EXPECT_LT(law.step().head<3>().norm(), 1e-5);
  }
}

}  // namespace
}  // namespace usvs::servo
