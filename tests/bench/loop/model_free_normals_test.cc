#include "bench/loop/model_free_normals.h"

#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>

#include "bench/loop/episode.h"
#include "bench/loop/section_tracker.h"
#include "bench/loop/sensing.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

// The scene's move-away, in body twist (m/s, rad/s), and the exact cut at each of its poses.
struct Sweep {
  explicit Sweep(const SceneModel& model) : model(model) {}
  const SceneModel& model;
  SectionTracker tracker;
  const sim::PlaneSection& cut(const Eigen::Isometry3d& X_OS) { return tracker.cut(model.slicer, X_OS, model.config, false); }
  Eigen::Isometry3d pose(int image) const {
    return model.config.target * servo::twist_exp(model.config.start_velocity, image / model.config.servo_rate_hz);
  }
};

// Each row of L_hat within `relative` of the true row's norm: the rows' scales differ by orders of
// magnitude (phi2's against xg's), so a matrix norm would see only the largest.
void expect_rows_near(const servo::Matrix6d& L_hat, const servo::Matrix6d& L, double relative) {
  for (int i = 0; i < 6; ++i)
    EXPECT_LT((L_hat.row(i) - L.row(i)).norm(), relative * L.row(i).norm()) << "row " << i << "\n" << L_hat << "\n\n" << L;
}

// The surface patch learns from the move-away's exact cuts (no polar samples) and gives an L close
// to the mesh normals' one, at the target (L(s*)) and at an image inside the swept band; a second
// call without new points gives nothing new.
TEST(ModelFreeNormals, TheSurfacePatchLearnsTheKidneysLFromItsExactCuts) {
  const SceneModel model(load_scene("asymmetric", {"servo.normals=estimated", "estimator.method=surface_patch",
                                                   "estimator.recursive=false", "arm.mode=kinematic",
                                                   "start={\"mode\": \"velocity\", \"velocity\": [0.0005, -0.0005, 0.001, 0.01, -0.01, 0.005], \"iterations\": 100}"}));
  ASSERT_EQ(model.config.contour, ContourSensing::exact);
  ModelFreeNormals normals(model.config);
  Sweep sweep(model);
  const servo::PolarContour no_polar;
  normals.keep_target(no_polar, sweep.cut(model.config.target), model.config.target);
  for (int k = 0; k < 100; ++k) normals.learn(no_polar, sweep.cut(sweep.pose(k)), sweep.pose(k));
  normals.finish_learning();

  const auto desired = normals.desired_if_changed(false);
  ASSERT_TRUE(desired.has_value());
  const servo::Matrix6d L_true_desired = servo::measure_section(sweep.cut(model.config.target).contours).L;
  expect_rows_near(desired->L, L_true_desired, 0.1);
  EXPECT_FALSE(normals.desired_if_changed(false).has_value());

  const Eigen::Isometry3d X_OS = sweep.pose(40);
  const sim::PlaneSection& cut = sweep.cut(X_OS);
  const servo::Matrix6d L_true = servo::measure_section(cut.contours).L;
  std::vector<double> negated_cosines;
  const SensedTruth truth;
  const servo::SectionMeasurement estimated = normals.measure(no_polar, cut, X_OS, false, &truth, &negated_cosines);
  // The normals within a degree (the median) of the mesh's.
  std::sort(negated_cosines.begin(), negated_cosines.end());
  ASSERT_GT(negated_cosines.size(), 100u);
  EXPECT_LT(std::acos(-negated_cosines[negated_cosines.size() / 2]), 1.0 * M_PI / 180);
  expect_rows_near(estimated.L, L_true, 0.1);
  // Its features are the cut's: only the normals are estimated.
  EXPECT_LT((estimated.features.s - servo::measure_section(cut.contours).features.s).norm(), 1e-12);
  // Without the move-away every normal is in the image plane: the out-of-plane columns are wrong.
  ModelFreeNormals untaught(model.config);
  const servo::Matrix6d L_untaught = untaught.measure(no_polar, cut, X_OS, false).L;
  EXPECT_GT((L_untaught - L_true).row(servo::kXg).norm(), 0.2 * L_true.row(servo::kXg).norm());
}

// With estimator.recursive the servo's images teach it too: L(s*) is evaluated again after an image
// that stored points, and the normal error is scored against the cut's mesh normals.
TEST(ModelFreeNormals, RecursivePointsRefreshTheDesiredLAndAreScored) {
  const SceneModel model(load_scene("asymmetric", {"servo.normals=estimated", "estimator.method=surface_patch",
                                                   "arm.mode=kinematic",
                                                   "start={\"mode\": \"velocity\", \"velocity\": [0.0005, -0.0005, 0.001, 0.01, -0.01, 0.005], \"iterations\": 100}"}));
  ASSERT_TRUE(model.config.estimator.recursive);
  ModelFreeNormals normals(model.config);
  Sweep sweep(model);
  const servo::PolarContour no_polar;
  normals.keep_target(no_polar, sweep.cut(model.config.target), model.config.target);
  for (int k = 0; k < 50; ++k) normals.learn(no_polar, sweep.cut(sweep.pose(k)), sweep.pose(k));
  ASSERT_TRUE(normals.desired_if_changed(false).has_value());
  EXPECT_FALSE(normals.desired_if_changed(false).has_value());
  const Eigen::Isometry3d X_OS = sweep.pose(70);  // beyond what it learned
  std::vector<double> negated_cosines;
  const SensedTruth truth;
  normals.measure(no_polar, sweep.cut(X_OS), X_OS, false, &truth, &negated_cosines);
  EXPECT_TRUE(normals.desired_if_changed(false).has_value());
  // Scored against the cut's mesh normals: within 2 degrees at the median where the image itself
  // added the points beyond the move-away's 50 images.
  ASSERT_GT(negated_cosines.size(), 100u);
  std::sort(negated_cosines.begin(), negated_cosines.end());
  EXPECT_LT(std::acos(-negated_cosines[negated_cosines.size() / 2]), 2.0 * M_PI / 180);
}

// The surface patch on polar samples (scenario C's sensing): it learns from the samples' polygon and
// its normals are scored against the mesh's where the rays meet the section.
TEST(ModelFreeNormals, TheSurfacePatchTakesPolarSamples) {
  const SceneModel model(load_scene("asymmetric-model-free", {"estimator.method=surface_patch", "estimator.recursive=false",
                                                              "arm.mode=kinematic"}));
  ASSERT_EQ(model.config.contour, ContourSensing::polar);
  ModelFreeNormals normals(model.config);
  Sweep sweep(model);
  const std::unique_ptr<Sensor> sensor = make_sensor(model, 1);
  SensedTruth truth;
  const auto sense = [&](const Eigen::Isometry3d& X_OS) {
    const Observation seen = sensor->sense(X_OS, sweep.cut(X_OS), &truth);
    EXPECT_TRUE(seen.usable()) << seen.reason;
    return seen.polar;
  };
  normals.keep_target(sense(model.config.target), sweep.tracker.section(), model.config.target);
  for (int k = 0; k < 100; ++k) normals.learn(sense(sweep.pose(k)), sweep.tracker.section(), sweep.pose(k));
  const Eigen::Isometry3d X_OS = sweep.pose(40);
  const servo::PolarContour polar = sense(X_OS);
  std::vector<double> negated_cosines;
  const servo::SectionMeasurement estimated = normals.measure(polar, sweep.tracker.section(), X_OS, false, &truth, &negated_cosines);
  ASSERT_GT(negated_cosines.size(), 300u);
  std::sort(negated_cosines.begin(), negated_cosines.end());
  EXPECT_LT(std::acos(-negated_cosines[negated_cosines.size() / 2]), 1.0 * M_PI / 180);
  // Its L is the polygon's with the mesh normals where the rays meet the section, to the estimate.
  const servo::Matrix6d L_mesh = measure_with_model_normals(*sensor, Observation{polar}, truth, sweep.tracker.section(),
                                                            model.config, false).L;
  expect_rows_near(estimated.L, L_mesh, 0.1);
}

// The paper's curves follow polar samples: a scene asking for them on exact contours is refused
// with the field, and the surface patch takes exact contours; each estimator's own fields are
// refused under the other.
TEST(ModelFreeNormals, EachEstimatorTakesItsOwnContoursAndFields) {
  try {
    load_scene("asymmetric", {"servo.normals=estimated",
                              "start={\"mode\": \"velocity\", \"velocity\": [0.0005, 0, 0, 0, 0, 0], \"iterations\": 10}"});
    FAIL() << "the curve estimator took exact contours";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("servo.normals"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("surface_patch"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(load_scene("asymmetric", {"servo.normals=estimated", "estimator.method=surface_patch",
                                            "start={\"mode\": \"velocity\", \"velocity\": [0.0005, 0, 0, 0, 0, 0], \"iterations\": 10}"}));
  // `usvs run` and the suites refuse a setting that cannot act (inactive_setting names the rule).
  EXPECT_NE(inactive_setting(load_scene("anatomy-model-free"), "estimator.beta").find("only the curve estimator"),
            std::string::npos);
  EXPECT_EQ(inactive_setting(load_scene("anatomy-model-free"), "estimator.patch_radius_mm"), "");
  EXPECT_NE(inactive_setting(load_scene("asymmetric-model-free"), "estimator.patch_radius_mm").find("only the surface-patch"),
            std::string::npos);
  EXPECT_EQ(inactive_setting(load_scene("asymmetric-model-free"), "estimator.beta"), "");
}

}  // namespace
}  // namespace usvs::bench
