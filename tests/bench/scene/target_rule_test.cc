#include "bench/scene/target_rule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bench/scene/plane_layout.h"
#include "bench/scene/scene.h"
#include "servo/moments.h"
#include "sim/arm/arm.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {

Eigen::Isometry3d home_in_object(const SceneModel& model) {
  sim::ArmState arm(model.arm);
  arm.set_joint_positions(model.arm.home_positions());
  return model.X_WO.inverse() * arm.probe_pose_world();
}

TEST(TargetRule, DrawsSectionsThatPassTheRuleAndNothingElse) {
  const SceneModel model(load_scene("asymmetric", {"target_pose=\"auto\""}));
  const Eigen::Isometry3d home = home_in_object(model);
  const TargetRule rule;
  const Eigen::Vector3d lower = model.mesh.lower(), upper = model.mesh.upper();
  const Eigen::Vector3d centre = 0.5 * (lower + upper), half = 0.5 * (upper - lower);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const auto X = draw_target(model.slicer, lower, upper, model.config.probe, home, rule, target_seed(seed));
    ASSERT_TRUE(X) << seed;
    // The orientation within tilt_deg of home's.
    const double turn = Eigen::AngleAxisd(home.linear().transpose() * X->linear()).angle();
    EXPECT_LE(turn, rule.tilt_deg * std::numbers::pi / 180 + 1e-12) << seed;
    // The image's mid-depth centre point inside the offset box around the mesh centre.
    const Eigen::Vector3d point = *X * Eigen::Vector3d(0, 0.5 * model.config.probe.depth, 0);
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(point[i] - centre[i]), rule.offset_fraction * half[i] + 1e-12);
    // One in-view component of at least the area asked.
    const sim::PlaneSection s = model.slicer.slice(*X);
    ASSERT_EQ(s.contours.size(), 1u);
    EXPECT_TRUE(sim::section_in_view(s.contours, model.config.probe));
    EXPECT_GE(servo::area_moments(s.contours)[0], 1e-4 * rule.min_area_cm2);
  }
  // Deterministic per seed; another seed, another target.
  const auto a = draw_target(model.slicer, lower, upper, model.config.probe, home, rule, 7);
  const auto b = draw_target(model.slicer, lower, upper, model.config.probe, home, rule, 7);
  const auto c = draw_target(model.slicer, lower, upper, model.config.probe, home, rule, 8);
  EXPECT_TRUE(a->isApprox(*b, 0));
  EXPECT_FALSE(a->isApprox(*c, 1e-6));
  // An area no section of the kidney has: nothing is drawn.
  TargetRule impossible;
  impossible.min_area_cm2 = 100;
  impossible.attempts = 50;
  EXPECT_FALSE(draw_target(model.slicer, lower, upper, model.config.probe, home, impossible, 1));
}

// also_in_view = biplane: the layout's other plane shows the section too, as one in-view component
// of at least the area asked, on every target drawn; some single-plane targets would fail it.
TEST(TargetRule, EveryPlaneOfTheLayoutShowsTheTarget) {
  const SceneConfig config =
      load_scene("anatomy", {"object.organ.family=vessel", "object.organ.size_mm=100", "target.also_in_view=biplane"});
  ASSERT_TRUE(config.target_rule);
  const std::vector<Eigen::Isometry3d> other_planes = probe_plane_layout(config.target_rule->also_in_view);
  ASSERT_EQ(other_planes.size(), 1u);
  EXPECT_EQ(config.to_json()["target"]["also_in_view"], "biplane");
  const SceneModel model(config);
  const Eigen::Isometry3d home = home_in_object(model);
  const Eigen::Vector3d lower = model.mesh.lower(), upper = model.mesh.upper();
  const Eigen::Isometry3d X_SP = other_planes[0];
  const auto second_plane_shows = [&](const Eigen::Isometry3d& X) {
    const sim::PlaneSection s = model.slicer.slice(X * X_SP);
    return s.contours.size() == 1 && sim::section_in_view(s.contours, config.probe) &&
           servo::area_moments(s.contours)[0] >= 1e-4 * config.target_rule->min_area_cm2;
  };
  TargetRule single = *config.target_rule;
  single.also_in_view = "single";
  int single_failing = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const auto X = draw_target(model.slicer, lower, upper, config.probe, home, *config.target_rule, target_seed(seed));
    ASSERT_TRUE(X) << seed;
    EXPECT_TRUE(second_plane_shows(*X)) << seed;
    const auto Y = draw_target(model.slicer, lower, upper, config.probe, home, single, target_seed(seed));
    ASSERT_TRUE(Y) << seed;
    single_failing += !second_plane_shows(*Y);
  }
  EXPECT_GT(single_failing, 0);
}

TEST(TargetRule, SceneFieldsAreValidated) {
  EXPECT_NE(test::input_error_of([] { load_scene("asymmetric", {"target_pose=\"random\""}); })
                .find("target_pose = \"random\": expected six numbers (the probe pose in the object frame) or \"auto\""),
            std::string::npos);
  // A rule beside a fixed pose is validated and unused (inactive_setting says so), so that a
  // scene that draws its targets takes one with --set target_pose=[...].
  const SceneConfig fixed = load_scene("anatomy", {"target_pose=[0.001,0.002,0.05,0.1,0.2,0.3]"});
  EXPECT_FALSE(fixed.target_rule.has_value());
  EXPECT_NEAR(fixed.target.translation().z(), 0.05, 1e-15);
  EXPECT_NE(inactive_setting(fixed, "target.tilt_deg"), "");
  EXPECT_NE(test::input_error_of([] { load_scene("asymmetric", {"target.tilt_deg=100"}); })
                .find("target.tilt_deg = 100: expected a number in [0, 90]"),
            std::string::npos);
  // key=null removes a block: the rule goes, and a drawn target needs it no more than a fixed one.
  EXPECT_NO_THROW(load_scene("anatomy", {"target_pose=[0.001,0.002,0.05,0.1,0.2,0.3]", "target=null"}));
  EXPECT_FALSE(load_scene("anatomy", {"target=null"}).target_rule->tilt_deg != TargetRule{}.tilt_deg);
  EXPECT_NE(test::input_error_of([] { load_scene("asymmetric", {"target_pose=auto", "target.tilt_deg=100"}); })
                .find("target.tilt_deg = 100: expected a number in [0, 90]"),
            std::string::npos);
}

}  // namespace
}  // namespace usvs::bench
