#include "bench/loop/intensity_servo.h"

#include <gtest/gtest.h>

#include <cmath>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"

namespace usvs::bench {
namespace {

// The intensity-based law on B-mode images of an organ in fat (anatomy-bmode's imaging, its own
// plane), with the narrow L(I*) alone: from half a millimetre and half a degree it settles on the
// target pose, far inside the success tolerance; the moments in its trace are the exact cut's.
TEST(IntensityServo, EpisodeSettlesOnTheTargetFromNearby) {
  const SceneModel model(load_scene("anatomy-bmode", {"probe.planes=single", "servo.law=intensity",
                                                      "servo.interaction=desired", "object.organ.seed=3",
                                                      "servo.intensity.wide_parallel_offset_mm=0",
                                                      "start.offset=[0.0004,-0.0003,0.0003,0.005,-0.006,0.004]",
                                                      "stop.max_iterations=400"}));
  Episode episode(model, {.record_trace = true});
  ASSERT_TRUE(episode.reset(11)) << episode.reason();
  while (!episode.done()) episode.step_law();
  const EpisodeResult result = episode.finish();
  EXPECT_EQ(result.status, EpisodeStatus::converged) << result.reason;
  EXPECT_LT(result.position_error_mm, 0.1);
  EXPECT_LT(result.rotation_error_deg, 0.1);
  EXPECT_TRUE(result.pose_recovered);
  // Its rows of L(I*) see all six directions (the moments' five features would not).
  EXPECT_TRUE(result.pose_observable);
  EXPECT_EQ(result.outcome, Outcome::recovered);
  // The trace's features are the exact cut's, at the end close to s*.
  ASSERT_FALSE(result.trace.empty());
  EXPECT_LT((result.trace.back().s - result.s_desired).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(IntensityServo, CurrentInteractionRendersParallelFramesEveryImage) {
  // desired: one frame a servo image (after the target's frames and two parallel ones for each of
  // the wide and the narrow L); current: three.
  for (const char* choice : {"desired", "current"}) {
    const SceneModel model(load_scene("anatomy-bmode", {"probe.planes=single", "servo.law=intensity",
                                                        std::string("servo.interaction=") + choice,
                                                        "sensing.desired_average_frames=2",
                                                        "start.offset=[0.0004,0,0,0,0,0]", "stop.max_iterations=5"}));
    Episode episode(model);
    ASSERT_TRUE(episode.reset(2)) << episode.reason();
    while (!episode.done()) episode.step_law();
    const int per_image = std::string(choice) == "desired" ? 1 : 3;
    const auto& images = dynamic_cast<const BmodeImageSensor&>(episode.sensor());
    EXPECT_EQ(images.frames_rendered(), 2u + 4u + per_image * episode.servo_images()) << choice;
    // frame() is the last servo image's, rendered before its parallel frames.
    EXPECT_EQ(images.frame() + 1 + (per_image - 1), static_cast<long>(images.frames_rendered())) << choice;
    EXPECT_EQ(episode.finish().status, EpisodeStatus::max_iterations);
  }
}

TEST(IntensityServo, ASpeedLimitDoesNotLookLikeConvergence) {
  // At 0.02 mm/s the probe needs 20 s for the 0.4 mm start: the law's limited commands are tiny,
  // but its step is the offset it sees, so the episode does not converge in 8 s.
  const SceneModel model(load_scene("anatomy-bmode", {"probe.planes=single", "servo.law=intensity",
                                                      "servo.interaction=desired", "servo.max_translation_mm_s=0.02",
                                                      "start.offset=[0.0004,0,0,0,0,0]", "stop.max_iterations=200"}));
  const EpisodeResult result = run_episode(model, {.seed = 5});
  EXPECT_EQ(result.status, EpisodeStatus::max_iterations) << result.reason;
  EXPECT_GT(result.final_normalized_error, model.config.intensity.settled_step);
  EXPECT_GT(result.speed_limited_iterations, 150);
}

// Wide to narrow: the law starts with L(I*) from parallel frames 2 mm away, hands over to the
// 0.5 mm one once its step settles below 0.05 mm, and only the narrow law's step ends the episode.
// The target's frames: its images, then two parallel frames per offset.
TEST(IntensityServo, WideInteractionHandsOverToTheNarrowOneWhichConverges) {
  const std::vector<std::string> overrides = {"probe.planes=single", "servo.law=intensity", "servo.interaction=desired",
                                              "object.organ.seed=3", "servo.intensity.wide_parallel_offset_mm=2",
                                              "sensing.desired_average_frames=2",
                                              "start.offset=[0.0008,-0.0006,0.0006,0.01,-0.012,0.008]",
                                              "stop.max_iterations=600"};
  const SceneModel model(load_scene("anatomy-bmode", overrides));
  BmodeImageSensor sensor(model, 1);
  const IntensityServo stages(model.config, {{&sensor, Eigen::Isometry3d::Identity()}});
  EXPECT_TRUE(stages.wide());
  EXPECT_DOUBLE_EQ(stages.parallel_offset(), 2e-3);

  Episode episode(model);
  ASSERT_TRUE(episode.reset(11)) << episode.reason();
  const auto& images = dynamic_cast<const BmodeImageSensor&>(episode.sensor());
  while (!episode.done()) episode.step_law();
  EXPECT_EQ(images.frames_rendered(), 2u + 4u + episode.servo_images());
  const EpisodeResult result = episode.finish();
  EXPECT_EQ(result.status, EpisodeStatus::converged) << result.reason;
  EXPECT_GT(result.intensity_refined_iteration, model.config.settle_iterations - 1);
  // The narrow law needs its own full window after the hand-over.
  EXPECT_GE(result.iterations, result.intensity_refined_iteration + model.config.settle_iterations);
  EXPECT_LT(result.position_error_mm, 0.1);
  EXPECT_LT(result.rotation_error_deg, 0.1);
  EXPECT_LT(result.final_normalized_error, model.config.intensity.settled_step);

  // A wide law that never settles enough never hands over: its step cannot end the episode.
  std::vector<std::string> stuck = overrides;
  stuck.push_back("servo.intensity.wide_settled_step_mm=1e-6");
  stuck.push_back("stop.max_iterations=250");
  const EpisodeResult never = run_episode(SceneModel(load_scene("anatomy-bmode", stuck)), {.seed = 11});
  EXPECT_EQ(never.status, EpisodeStatus::max_iterations) << never.reason;
  EXPECT_EQ(never.intensity_refined_iteration, -1);
}

// A biplane probe (anatomy-bmode's own): both planes' pixels are features, the second plane's
// rows of L in the probe's twist through its adjoint. From 0.6 mm and 0.7 deg, with the narrow
// L(I*) alone, the stacked law settles on the target pose, every plane's frames read in step.
// (The adjoint itself is checked by the next test: near the target the first plane's rows alone
// would converge too.)
TEST(IntensityServo, BiplaneStacksBothPlanesAndSettlesOnTheTarget) {
  const SceneModel model(load_scene("anatomy-bmode", {"servo.law=intensity", "servo.interaction=desired",
                                                      "object.organ.seed=3", "servo.intensity.wide_parallel_offset_mm=0",
                                                      "sensing.desired_average_frames=2",
                                                      "start.offset=[0.0004,-0.0003,0.0003,0.007,-0.008,0.006]",
                                                      "stop.max_iterations=500"}));
  ASSERT_EQ(model.config.extra_planes.size(), 1u);
  Episode episode(model, {.record_trace = true});
  ASSERT_TRUE(episode.reset(11)) << episode.reason();
  while (!episode.done()) episode.step_law();
  // The probe's own plane: its target images, its two parallel frames, one image per servo image.
  const auto& images = dynamic_cast<const BmodeImageSensor&>(episode.sensor());
  EXPECT_EQ(images.frames_rendered(), 2u + 2u + episode.servo_images());
  const EpisodeResult result = episode.finish();
  EXPECT_EQ(result.status, EpisodeStatus::converged) << result.reason;
  EXPECT_LT(result.position_error_mm, 0.1);
  EXPECT_LT(result.rotation_error_deg, 0.1);
  EXPECT_TRUE(result.pose_observable);
}

// The other plane's rows are L_P Ad(X_PS), in the probe's twist. A law on the second plane alone
// (biplane: the probe's plane turned 90 deg about the beam axis y, so the probe's z is along that
// plane's x, in its image): a 0.3 mm move of the probe along its z is a move across that image,
// and the law's Gauss-Newton step L^+ (I - I*) reads it as +0.3 mm along the probe's z. Without
// the adjoint (L_P as if the plane were the probe's) it would read it along the probe's x.
TEST(IntensityServo, AnotherPlanesRowsAreInTheProbesTwist) {
  const SceneModel model(load_scene("anatomy-bmode", {"servo.law=intensity", "servo.interaction=desired",
                                                      "object.organ.seed=3", "servo.intensity.wide_parallel_offset_mm=0",
                                                      "stop.max_iterations=1"}));
  Episode episode(model);
  ASSERT_TRUE(episode.reset(4)) << episode.reason();
  const Eigen::Isometry3d X_OS = episode.target();
  const Eigen::Isometry3d X_SP = model.config.extra_planes.at(0);
  ASSERT_LT(std::abs(std::abs((X_SP.linear().transpose() * Eigen::Vector3d::UnitZ()).x()) - 1), 1e-9);
  BmodeImageSensor other(model, 22);
  IntensityServo servo(model.config, {{&other, X_SP}});
  other.render(X_OS * X_SP);
  servo.add_target_image(1);
  servo.finish_target(X_OS);
  const double dz = 3e-4;
  other.render(X_OS * Eigen::Translation3d(0, 0, dz) * X_SP);
  servo.observe();
  const servo::Vector6d step = servo.law().step();
  EXPECT_NEAR(step[2], dz, 0.3 * dz) << step.transpose();
  EXPECT_LT(std::abs(step[0]), 0.3 * dz) << step.transpose();
  EXPECT_LT(std::abs(step[1]), 0.3 * dz) << step.transpose();
  EXPECT_LT(step.tail<3>().norm() * model.config.law.rotation_length, 0.5 * dz) << step.transpose();
}

// Only the image ends the intensity-based law's episode: with the plane 40 mm beside the organ
// (no section: the moments' servo ends target_lost at its first image), the law reads the fat's
// grey levels and runs to its iteration limit, its trace without moments.
TEST(IntensityServo, ALostSectionDoesNotEndTheLawsEpisode) {
  for (const char* planes : {"single", "biplane"}) {
    const std::vector<std::string> away = {std::string("probe.planes=") + planes, "object.organ.seed=3",
                                           "sensing.desired_average_frames=2", "start.offset=[0,0,0.04,0,0,0]",
                                           "stop.max_iterations=4"};
    const EpisodeResult moments = run_episode(SceneModel(load_scene("anatomy-bmode", away)), {.seed = 2});
    EXPECT_EQ(moments.status, EpisodeStatus::target_lost) << planes << ": " << moments.reason;
    std::vector<std::string> intensity = away;
    intensity.insert(intensity.end(), {"servo.law=intensity", "servo.interaction=desired"});
    const EpisodeResult law = run_episode(SceneModel(load_scene("anatomy-bmode", intensity)), {.seed = 2, .record_trace = true});
    EXPECT_EQ(law.status, EpisodeStatus::max_iterations) << planes << ": " << law.reason;
    EXPECT_GT(law.position_error_mm, 30);
    ASSERT_FALSE(law.trace.empty());
    EXPECT_EQ(law.trace.back().s.norm(), 0) << planes;
  }
}

}  // namespace
}  // namespace usvs::bench
