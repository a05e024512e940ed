#include "bench/env/servo_env.h"

#include <gtest/gtest.h>

#include "sim/core/input_error.h"

#include <stdexcept>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
#include "servo/features.h"
#include "servo/se3.h"
#include "sim/imaging/bmode.h"
#include "sim/imaging/imager.h"

#include <algorithm>
#include <cmath>

namespace usvs::bench {
namespace {

// Drives the env with the scene's own law and checks every servo image against run_episode's
// trace of the same seed, bit for bit: the env composes the episode's parts in the same order.
void expect_law_reproduces_episode(const std::string& scene, const std::vector<std::string>& overrides,
                                   std::uint64_t seed) {
  const SceneModel model(load_scene(scene, overrides));
  const EpisodeResult episode = run_episode(model, {.seed = seed, .record_trace = true});
  std::vector<const TraceRow*> servo_rows;
  for (const TraceRow& row : episode.trace)
    if (row.phase == "servo") servo_rows.push_back(&row);
  ASSERT_FALSE(servo_rows.empty()) << episode.reason;

  ServoEnv env(model);
  ASSERT_TRUE(env.reset(seed)) << env.reason();
  EXPECT_EQ(env.desired(), episode.s_desired);
  size_t k = 0;
  for (;; ++k) {
    ASSERT_LT(k, servo_rows.size()) << "the env ran longer than the episode";
    const TraceRow& row = *servo_rows[k];
    ASSERT_EQ(env.features(), row.s) << "image " << k;
    ASSERT_EQ(env.error(), row.error) << "image " << k;
    ASSERT_EQ(servo::pose_to_vector(env.probe_pose()), row.pose) << "image " << k;
    const servo::Vector6d v = env.control_law_twist();
    ASSERT_EQ(v, row.v_command) << "image " << k;
    if (env.done()) break;
    env.step(v);
  }
  EXPECT_EQ(static_cast<int>(k) + 1, episode.iterations);
  EXPECT_EQ(env.converged(), episode.converged);
  ASSERT_TRUE(env.status().has_value());
  EXPECT_STREQ(status_name(*env.status()), status_name(episode.status)) << env.reason() << " / " << episode.reason;
  // A truncated episode still applies its last command; the env leaves that to the agent.
  if (env.converged()) {
    EXPECT_EQ(env.position_error_mm(), episode.position_error_mm);
  }
}

TEST(ServoEnv, LawReproducesTheModelBasedEpisode) {
  expect_law_reproduces_episode("asymmetric", {"arm.mode=kinematic"}, 3);
}

TEST(ServoEnv, LawReproducesTheModelFreeEpisodeWithItsMoveAwayAndNoise) {
  // Polar sensing with noise, the estimator's learning phase, L filtering and latency.
  expect_law_reproduces_episode("soft-tissue",
                                {"stop.max_iterations=150", "servo.latency_frames=2", "arm.mode=kinematic"}, 11);
}

TEST(ServoEnv, LawReproducesTheBmodeEpisode) {
  // The B-mode image and the snake in place of the sampled section (sensing.source bmode): the
  // snake's contour carries from frame to frame, through s*'s images and the move-away.
  expect_law_reproduces_episode("soft-tissue-bmode", {"stop.max_iterations=40", "arm.mode=kinematic"}, 2);
  // A jump to the start instead (the snake reseeded from the true outline), the mesh's normals.
  expect_law_reproduces_episode("soft-tissue-bmode",
                                {"stop.max_iterations=40", "arm.mode=kinematic", "servo.normals=mesh",
                                 "start.mode=offset", "start.offset=[0.002,-0.001,0.001,0.02,-0.01,0.01]"},
                                3);
}

TEST(ServoEnv, BmodeImageIsTheFrameTheSnakeRead) {
  const SceneModel model(load_scene("soft-tissue-bmode", {"arm.mode=kinematic"}));
  ServoEnv env(model);
  ASSERT_TRUE(env.bmode());
  ASSERT_TRUE(env.reset(5)) << env.reason();
  const servo::GrayImage& image = env.bmode_image();
  // The image of the episode's scatterers (seed 5) at the probe's pose and the env's frame number.
  const sim::BmodeSimulator simulator(model.config.bmode.image, model.config.probe, 5);
  const sim::BmodeFrame rendered = simulator.render(
      sim::elevation_cuts(model.slicer, env.probe_pose(), simulator.cut_offsets()), env.probe_pose(), env.bmode_frame());
  // s* takes 25 images, the move-away 137, then the first servo image.
  EXPECT_EQ(env.bmode_frame(), model.config.desired_average_frames + model.config.start_iterations);
  ASSERT_TRUE((rendered.image.pixels == image.pixels).all());
  ASSERT_EQ(image.rows(), static_cast<int>(std::lround(model.config.probe.depth / model.config.probe.pixel_size)));
  ASSERT_EQ(image.cols(), static_cast<int>(std::lround(model.config.probe.width / model.config.probe.pixel_size)));
  EXPECT_EQ(env.snake().status, servo::SnakeStatus::ok);
  EXPECT_GT(env.snake().iterations, 0);
  // The gelatin echoes, the water does not: the mean grey inside the true section far above outside.
  const servo::BinaryImage inside = sim::rasterize(env.section().contours, model.config.probe);
  double grey_in = 0, grey_out = 0;
  long n_in = 0, n_out = 0;
  for (int r = 0; r < image.rows(); ++r)
    for (int c = 0; c < image.cols(); ++c)
      if (inside.pixels(r, c)) grey_in += image.pixels(r, c), ++n_in;
      else grey_out += image.pixels(r, c), ++n_out;
  ASSERT_GT(n_in, 1000);
  EXPECT_GT(grey_in / n_in, grey_out / n_out + 60) << grey_in / n_in << " inside, " << grey_out / n_out << " outside";
  // A step renders the next frame: the electronic noise differs even where the probe barely moved.
  const std::vector<std::uint8_t> before(image.pixels.data(), image.pixels.data() + image.pixels.size());
  env.step(env.control_law_twist());
  const servo::GrayImage& after = env.bmode_image();
  EXPECT_FALSE(std::equal(before.begin(), before.end(), after.pixels.data()));
  const sim::BmodeFrame next = simulator.render(
      sim::elevation_cuts(model.slicer, env.probe_pose(), simulator.cut_offsets()), env.probe_pose(), env.bmode_frame());
  EXPECT_TRUE((next.image.pixels == after.pixels).all());
  // A scene on the geometry has no B-mode image.
  const SceneModel geometry(load_scene("soft-tissue", {"arm.mode=kinematic"}));
  ServoEnv plain(geometry);
  ASSERT_TRUE(plain.reset(5));
  EXPECT_FALSE(plain.bmode());
  EXPECT_EQ(plain.bmode_image().pixels.size(), 0);
  EXPECT_EQ(plain.bmode_frame(), -1);
}

TEST(ServoEnv, LawConvergesToTheTargetPose) {
  const SceneModel model(load_scene("asymmetric", {"arm.mode=kinematic"}));
  ServoEnv env(model);
  ASSERT_TRUE(env.reset(0)) << env.reason();
  const double start_error = env.position_error_mm();
  EXPECT_GT(start_error, 1.0);
  while (!env.done()) env.step(env.control_law_twist());
  EXPECT_TRUE(env.converged()) << env.reason();
  EXPECT_LT(env.settled_error(), model.config.feature_tolerance);
  EXPECT_LT(env.position_error_mm(), 0.05);
  EXPECT_LT(env.rotation_error_deg(), 0.05);
  EXPECT_LT(env.normalized_error().lpNorm<Eigen::Infinity>(), 1e-3);
}

TEST(ServoEnv, SameSeedReproducesTheObservationsAndAnotherSeedDoesNot) {
  const SceneModel model(load_scene("soft-tissue", {"arm.mode=kinematic", "start.iterations=20"}));
  auto run = [&](std::uint64_t seed) {
    ServoEnv env(model);
    EXPECT_TRUE(env.reset(seed)) << env.reason();
    std::vector<servo::FeatureVector> seen{env.features()};
    for (int k = 0; k < 15 && !env.done(); ++k) {
      env.step(env.control_law_twist());
      seen.push_back(env.features());
    }
    return seen;
  };
  const auto a = run(7), b = run(7), c = run(8);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << "image " << k;
  EXPECT_NE(a.front(), c.front());  // the sensing noise differs

  // Resetting one env again gives the first run back (no state leaks between episodes).
  ServoEnv env(model);
  ASSERT_TRUE(env.reset(9));
  for (int k = 0; k < 10; ++k) env.step(servo::Vector6d::Constant(0.001));
  ASSERT_TRUE(env.reset(7));
  EXPECT_EQ(env.features(), a.front());
}

TEST(ServoEnv, StartOffsetOfZeroStartsAtTheTarget) {
  const SceneModel model(load_scene("asymmetric", {"arm.mode=kinematic"}));
  ServoEnv env(model);
  ASSERT_TRUE(env.reset(0, servo::Vector6d::Zero()));
  EXPECT_LT(env.position_error_mm(), 1e-6);
  EXPECT_LT(env.error().norm(), 1e-9);
  servo::Vector6d offset;
  offset << 0.004, 0, 0, 0, 0, 0;  // 4 mm along the image x axis: xg moves by -4 mm
  ASSERT_TRUE(env.reset(0, offset));
  EXPECT_NEAR(env.position_error_mm(), 4.0, 1e-6);
  EXPECT_NEAR(env.error()[servo::kXg], -0.004, 1e-7);
  EXPECT_NEAR(env.error()[servo::kYg], 0, 1e-7);
}

TEST(ServoEnv, FeatureChangeOverOneStepIsTheInteractionMatrixTimesTheTwist) {
  // A small twist for one servo period: s(t + dt) - s(t) = L v dt to first order.
  const SceneModel model(load_scene("asymmetric", {"arm.mode=kinematic"}));
  ServoEnv env(model);
  const double dt = 1.0 / model.config.servo_rate_hz;
  for (int axis = 0; axis < 6; ++axis) {
    ASSERT_TRUE(env.reset(0));
    servo::Vector6d v = servo::Vector6d::Zero();
    v[axis] = axis < 3 ? 1e-4 / dt : 1e-3 / dt;  // 0.1 mm or 0.06 degree over the step
    const servo::FeatureVector s0 = env.features();
    const servo::Matrix6d L = env.interaction();
    env.step(v);
    ASSERT_FALSE(env.done()) << env.reason();
    const servo::FeatureVector predicted = L * v * dt, measured = env.features() - s0;
    for (int f = 0; f < 6; ++f)
      EXPECT_NEAR(measured[f], predicted[f], 0.03 * predicted.cwiseAbs().maxCoeff() + 1e-9)
          << "feature " << servo::kFeatureNames[f] << ", twist axis " << axis;
  }
}

TEST(ServoEnv, EpisodeEndsAreReportedAndSteppingAfterThemThrows) {
  const SceneModel model(load_scene("asymmetric", {"arm.mode=kinematic"}));
  ServoEnv before(model);
  EXPECT_TRUE(before.done());
  EXPECT_THROW(before.step(servo::Vector6d::Zero()), std::logic_error);

  ServoEnv env(model, {.max_steps = 3});
  ASSERT_TRUE(env.reset(0));
  EXPECT_THROW(env.step(servo::Vector6d::Constant(std::nan(""))), std::invalid_argument);
  for (int k = 0; k < 3; ++k) env.step(servo::Vector6d::Zero());
  EXPECT_TRUE(env.truncated());
  EXPECT_FALSE(env.failed());
  EXPECT_EQ(env.steps(), 3);
  EXPECT_THROW(env.step(servo::Vector6d::Zero()), std::logic_error);

  // Driving straight out of the image: a failure with the episode's status.
  ASSERT_TRUE(env.reset(0));
  servo::Vector6d away = servo::Vector6d::Zero();
  away[0] = 0.1 * model.config.servo_rate_hz;  // 10 cm per step along x
  env.step(away);
  ASSERT_TRUE(env.failed());
  const std::string status = status_name(*env.status());
  EXPECT_TRUE(status == "out_of_view" || status == "target_lost" || status == "diverged") << status;
  EXPECT_FALSE(env.reason().empty());
}

// Every scene usvs run accepts runs through the env too, on the same engine: a moving object
// (tracked for its whole time, with and without the compensation's feed-forward), the model-free
// L(s*) that follows the estimator's curves, and the redundant invariants' least squares.
TEST(ServoEnv, LawReproducesTheBreathingEpisodes) {
  expect_law_reproduces_episode("breathing",
                                {"arm.mode=kinematic", "stop.tracking_after_s=1", "stop.tracking_duration_s=2"}, 4);
  expect_law_reproduces_episode("breathing",
                                {"arm.mode=kinematic", "stop.tracking_after_s=1", "stop.tracking_duration_s=2",
                                 "servo.compensation.mode=fourier"},
                                5);
  expect_law_reproduces_episode("breathing-model-free", {"arm.mode=kinematic", "stop.tracking_after_s=1",
                                                         "stop.tracking_duration_s=2"},
                                6);
}

TEST(ServoEnv, LawReproducesTheAnatomyEpisodesWithRedundantFeaturesAndTheModelFreeDesiredL) {
  const SceneConfig anatomy = load_scene("anatomy-single-plane", {"arm.mode=kinematic"});
  ASSERT_TRUE(anatomy.redundant.any());
  expect_law_reproduces_episode("anatomy-single-plane", {"arm.mode=kinematic", "stop.max_iterations=150"}, 2);
  const SceneConfig model_free = load_scene("anatomy-model-free-single-plane");
  ASSERT_NE(model_free.interaction, servo::InteractionChoice::current);
  expect_law_reproduces_episode("anatomy-model-free-single-plane", {"arm.mode=kinematic", "stop.max_iterations=150"}, 3);
}

// Every bundled scene, through the env under its own law, is its usvs run episode image for image.
TEST(ServoEnv, LawReproducesEveryBundledScenesEpisode) {
  for (const std::string& scene : bundled_scene_names()) {
    SCOPED_TRACE(scene);
    expect_law_reproduces_episode(scene, {"arm.mode=kinematic", "stop.max_iterations=40", "stop.tracking_after_s=0.5",
                                          "stop.tracking_duration_s=1"},
                                  1);
  }
}

TEST(ServoEnv, ObservesTheRedundantInvariantsAndStopsAtTheAgentsHorizon) {
  const SceneModel model(load_scene("anatomy-single-plane", {"arm.mode=kinematic"}));
  ServoEnv env(model, {.max_steps = 3});
  ASSERT_TRUE(env.reset(1)) << env.reason();
  EXPECT_NE(env.redundant_desired().norm(), 0);
  EXPECT_NE(env.redundant_features(), env.redundant_desired());  // the start is off the target
  for (int k = 0; k < 3; ++k) {
    ASSERT_FALSE(env.done()) << env.reason();
    env.step(env.control_law_twist());
  }
  ASSERT_TRUE(env.done());
  EXPECT_TRUE(env.truncated());
  EXPECT_FALSE(env.failed());
  EXPECT_EQ(env.steps(), 3);
  EXPECT_THROW(env.step(servo::Vector6d::Zero()), std::logic_error);
}

}  // namespace
}  // namespace usvs::bench
