#include "bench/loop/sensing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"
#include "servo/moments.h"
#include "servo/polar_contour.h"

namespace usvs::bench {
namespace {

// The sphere (scenario D) at its target: a disc of the sphere's section.
SceneModel sphere(const std::vector<std::string>& overrides) { return SceneModel(load_scene("sphere", overrides)); }

TEST(Sensing, TheFactoryBuildsTheScenesSensor) {
  const SceneModel exact(load_scene("asymmetric"));
  EXPECT_FALSE(make_sensor(exact, 0)->polar());
  EXPECT_EQ(make_sensor(exact, 0)->image(), nullptr);
  const SceneModel polar = sphere({});
  EXPECT_NE(dynamic_cast<PolarSensor*>(make_sensor(polar, 0).get()), nullptr);
  const SceneModel bmode(load_scene("soft-tissue-bmode"));
  const std::unique_ptr<Sensor> sensor = make_sensor(bmode, 0);
  ASSERT_NE(dynamic_cast<BmodeSensor*>(sensor.get()), nullptr);
  EXPECT_EQ(sensor->frame(), -1);  // nothing rendered yet
  const sim::PlaneSection cut = bmode.slicer.slice(bmode.config.target);
  const Observation seen = sensor->sense(bmode.config.target, cut);
  ASSERT_TRUE(seen.usable()) << seen.reason;
  EXPECT_EQ(sensor->frame(), 0);
  EXPECT_GT(sensor->image()->rows(), 0);
  EXPECT_GT(seen.polar.valid_count(), 300);
}

// A B-mode image decides for itself whether it can be servoed on: once the snake tracks, the true
// section handed to sense() no longer matters, and an organ sliding out of the image ends as
// out_of_view where the snake's contour reaches the beams' edge, from the image alone.
TEST(Sensing, BmodeSensorDecidesFromItsImageNotTheTrueSection) {
  const SceneModel model(load_scene("soft-tissue-bmode"));
  EXPECT_FALSE(make_sensor(sphere({}), 0)->decides_from_image());
  const std::unique_ptr<Sensor> sensor = make_sensor(model, 2);
  ASSERT_TRUE(sensor->decides_from_image());
  const Eigen::Isometry3d& X = model.config.target;
  // A first image needs an organ in the plane to seed the snake on, as a user's click does.
  const Observation nothing = sensor->sense(X, sim::PlaneSection{});
  ASSERT_FALSE(nothing.usable());
  EXPECT_EQ(*nothing.failure, EpisodeStatus::target_lost);
  const sim::PlaneSection cut = model.slicer.slice(X);
  const Observation first = sensor->sense(X, cut);
  ASSERT_TRUE(first.usable()) << first.reason;
  // Tracking: a true section a metre away (wholly out of view) changes nothing the image shows.
  sim::PlaneSection elsewhere = cut;
  for (servo::Contour& contour : elsewhere.contours)
    for (Eigen::Vector2d& q : contour.points) q.x() += 1.0;
  // The next rays start at the contour's centre of gravity, as the episode's do.
  const auto centre_of = [](const Observation& seen) {
    const Eigen::Vector3d m = servo::area_moments(servo::section_of(seen.polar.polygon()));
    return Eigen::Vector2d(m[1] / m[0], m[2] / m[0]);
  };
  sensor->set_next_origin(centre_of(first));
  const Observation tracked = sensor->sense(X, elsewhere);
  ASSERT_TRUE(tracked.usable()) << tracked.reason;
  EXPECT_GT(tracked.polar.valid_count(), 0.95 * first.polar.valid_count());
  // Nor does an empty one: the plane cutting nothing ends only a first image.
  sensor->set_next_origin(centre_of(tracked));
  const Observation no_cut = sensor->sense(X, sim::PlaneSection{});
  ASSERT_TRUE(no_cut.usable()) << no_cut.reason;
  // The probe slides sideways 1 mm per image: the section moves towards the image's right edge.
  const double edge = 0.5 * model.config.probe.width, h = sensor->image()->pixel_size;
  Observation seen = tracked;
  double true_reach = 0;  // the true section's largest x at the image that ended the slide
  int images = 0;
  for (; images < 80 && seen.usable(); ++images) {
    sensor->set_next_origin(centre_of(seen));
    const Eigen::Isometry3d X_slid = X * Eigen::Translation3d(-1e-3 * (images + 1), 0, 0);
    const sim::PlaneSection slid = model.slicer.slice(X_slid);
    seen = sensor->sense(X_slid, slid);
    true_reach = -1;
    for (const servo::Contour& contour : slid.contours)
      for (const Eigen::Vector2d& q : contour.points) true_reach = std::max(true_reach, q.x());
  }
  ASSERT_FALSE(seen.usable()) << "the section never left the view in " << images << " images";
  EXPECT_EQ(*seen.failure, EpisodeStatus::out_of_view) << seen.reason;
  EXPECT_NE(seen.reason.find("snake"), std::string::npos) << seen.reason;
  // The image ends it where the organ meets the edge: within the 2-pixel margin, a pixel of
  // snake error and the 1 mm slide.
  EXPECT_GT(true_reach, edge - 3 * h - 1e-3);
  EXPECT_LT(true_reach, edge + 3 * h + 1e-3);  // and not later
  EXPECT_GT(images, 3);
}

TEST(Sensing, BmodeImageSensorRendersTheImageAndParallelFramesBesideIt) {
  const SceneModel model(load_scene("soft-tissue-bmode", {"servo.law=intensity"}));
  const std::unique_ptr<Sensor> sensor = make_sensor(model, 4);
  auto* images = dynamic_cast<BmodeImageSensor*>(sensor.get());
  ASSERT_NE(images, nullptr);
  EXPECT_FALSE(sensor->polar());
  const Eigen::Isometry3d& X = model.config.target;
  const Observation seen = sensor->sense(X, model.slicer.slice(X));
  ASSERT_TRUE(seen.usable()) << seen.reason;
  EXPECT_TRUE(seen.polar.samples.empty());  // no contour: the exact cut is the measurement
  const servo::GrayImage servo_image = *sensor->image();
  // A parallel frame 1 mm away: another image with its own frame number; image() and frame() stay
  // the servo image's.
  const servo::GrayImage parallel = images->parallel_image(X, 1e-3);
  EXPECT_EQ(sensor->frame(), 0);
  EXPECT_EQ(images->frames_rendered(), 2u);
  EXPECT_TRUE((sensor->image()->pixels == servo_image.pixels).all());
  EXPECT_FALSE((parallel.pixels == servo_image.pixels).all());
  // The default linear probe's beams reach the whole grid.
  EXPECT_TRUE(images->view_mask().all());
  EXPECT_EQ(images->view_mask().rows(), servo_image.rows());
  // A convex sector shows less than its grid: black outside the view, which holds most pixels.
  const SceneModel convex(load_scene("soft-tissue-bmode", {"servo.law=intensity", "sensing.bmode.array=convex",
                                                        "sensing.snake.edge_locator=step"}));
  const std::unique_ptr<Sensor> sector = make_sensor(convex, 4);
  ASSERT_TRUE(sector->sense(X, convex.slicer.slice(X)).usable());
  const servo::ViewMask& view = dynamic_cast<BmodeImageSensor&>(*sector).view_mask();
  EXPECT_GT(view.count(), view.size() / 2);
  EXPECT_LT(view.count(), view.size());
  for (int r = 0; r < view.rows(); ++r)
    for (int c = 0; c < view.cols(); ++c)
      if (!view(r, c)) {
        ASSERT_EQ(sector->image()->pixels(r, c), 0) << r << ", " << c;
      }
}

TEST(Sensing, PolarSensorWithoutNoiseSamplesTheCutFromItsCentreThenFromTheGivenOrigin) {
  const SceneModel model = sphere({});
  PolarSensor sensor(model.config, 3);
  const sim::PlaneSection cut = model.slicer.slice(model.config.target);
  const servo::PolarRays rays(model.config.polar_angles);
  const Observation first = sensor.sense(model.config.target, cut);
  const servo::PolarContour truth = servo::sample_polar(cut.contours, rays);
  ASSERT_EQ(first.polar.samples.size(), truth.samples.size());
  for (size_t k = 0; k < truth.samples.size(); ++k) EXPECT_EQ(first.polar.samples[k].point, truth.samples[k].point);
  // From a given origin the rays start there; restart() forgets it.
  const Eigen::Vector2d origin = truth.centre + Eigen::Vector2d(0.003, -0.002);
  sensor.set_next_origin(origin);
  const Observation moved = sensor.sense(model.config.target, cut);
  EXPECT_LT((moved.polar.centre - origin).norm(), 1e-12);
  sensor.restart();
  const Observation again = sensor.sense(model.config.target, cut);
  EXPECT_LT((again.polar.centre - truth.centre).norm(), 1e-12);
}

TEST(Sensing, PolarSensorNoiseHasTheScenesSigmaAndItsSeed) {
  const double sigma = 0.0004;
  const SceneModel model = sphere({"sensing.noise_sigma=" + std::to_string(sigma)});
  const sim::PlaneSection cut = model.slicer.slice(model.config.target);
  const servo::PolarContour truth = servo::sample_polar(cut.contours, servo::PolarRays(model.config.polar_angles));
  auto observe = [&](std::uint64_t seed) { return PolarSensor(model.config, seed).sense(model.config.target, cut); };
  const Observation a = observe(1), b = observe(1), c = observe(2);
  double sum_sq = 0;
  int n = 0;
  for (size_t k = 0; k < truth.samples.size(); ++k) {
    ASSERT_EQ(a.polar.samples[k].point, b.polar.samples[k].point);  // same seed, same noise
    sum_sq += (a.polar.samples[k].point - truth.samples[k].point).squaredNorm(), ++n;
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), sigma, 0.15 * sigma);  // 360 draws: the RMS within ~4 sigma of its spread
  EXPECT_NE(a.polar.samples[0].point, c.polar.samples[0].point);
}

// The mesh's normals are the simulator's truth: the observation carries none, the truth record
// has one per ray, the cut's own where the ray meets it.
TEST(Sensing, SurfaceNormalsGoToTheTruthRecordNotTheObservation) {
  for (const char* scene : {"soft-tissue", "soft-tissue-bmode"}) {
    const SceneModel model(load_scene(scene));
    const std::unique_ptr<Sensor> sensor = make_sensor(model, 1);
    const sim::PlaneSection cut = model.slicer.slice(model.config.target);
    SensedTruth truth;
    const Observation seen = sensor->sense(model.config.target, cut, &truth);
    ASSERT_TRUE(seen.usable()) << scene << ": " << seen.reason;
    ASSERT_EQ(truth.surface_normals.size(), seen.polar.samples.size()) << scene;
    int with_normal = 0;
    for (size_t k = 0; k < seen.polar.samples.size(); ++k) {
      EXPECT_EQ(seen.polar.samples[k].surface_normal, Eigen::Vector3d::Zero()) << scene << " ray " << k;
      if (seen.polar.samples[k].valid && truth.surface_normals[k].norm() > 0) {
        EXPECT_NEAR(truth.surface_normals[k].norm(), 1.0, 1e-9);
        ++with_normal;
      }
    }
    EXPECT_GT(with_normal, 300) << scene;
  }
}

// The sphere's target section slid along the image's x axis until a third of it lies beyond the
// view's side edge, as a plane along a long bone runs beyond the 8 cm view.
Eigen::Isometry3d sphere_pose_at_the_edge(const SceneModel& model) {
  const servo::SectionMeasurement centred = servo::measure_section(model.slicer.slice(model.config.target).contours);
  const double xg = centred.features.s[servo::kXg];
  Eigen::Isometry3d X = model.config.target;
  X.translate(Eigen::Vector3d(xg - (0.5 * model.config.probe.width - 0.012), 0, 0));
  return X;
}

TEST(Sensing, APolarContourClippedToTheViewIsTheExactCutsClippedRegion) {
  const SceneModel model = sphere({"sensing.partial_view=clip"});
  const Eigen::Isometry3d X = sphere_pose_at_the_edge(model);
  const sim::PlaneSection cut = model.slicer.slice(X);
  PolarSensor sensor(model.config, 1);
  SensedTruth truth;
  const Observation seen = sensor.sense(X, cut, &truth);
  ASSERT_TRUE(seen.usable());
  // The samples beyond the edge are no image's: dropped for the estimator, the others kept.
  const servo::PolarContour in_view = samples_in_view(seen.polar, model.config);
  int dropped = 0;
  for (size_t k = 0; k < in_view.samples.size(); ++k) {
    if (!seen.polar.samples[k].valid) continue;
    const bool inside = model.config.probe.contains(seen.polar.samples[k].point);
    EXPECT_EQ(in_view.samples[k].valid, inside) << k;
    dropped += !inside;
  }
  EXPECT_GT(dropped, 40);
  EXPECT_LT(dropped, 180);
  // The region is the exact cut's clipped one, to the polygon's sampling error (360 rays).
  const servo::Section region = polar_section(seen.polar, &truth.surface_normals, model.config);
  int border = 0;
  for (const servo::Contour& c : region)
    for (size_t k = 0; k < c.points.size(); ++k) border += c.border_segment(k);
  EXPECT_GT(border, 0);
  const servo::SectionMeasurement sampled = servo::measure_section(region, model.config.feature_set);
  const servo::SectionMeasurement exact = measure_exact_cut(cut, model.config, false);
  EXPECT_NEAR(sampled.features.s[servo::kSqrtA], exact.features.s[servo::kSqrtA], 5e-4 * exact.features.s[servo::kSqrtA]);
  EXPECT_NEAR(sampled.features.s[servo::kXg], exact.features.s[servo::kXg], 5e-5);
  EXPECT_NEAR(sampled.features.s[servo::kYg], exact.features.s[servo::kYg], 5e-5);
  EXPECT_LT((sampled.L - exact.L).norm(), 0.02 * exact.L.norm());
  // Unclipped, the polygon runs beyond the edge: a larger region.
  const SceneModel unclipped = sphere({});
  const servo::SectionMeasurement whole = servo::measure_section(
      polar_section(seen.polar, &truth.surface_normals, unclipped.config), unclipped.config.feature_set);
  EXPECT_GT(whole.features.s[servo::kSqrtA], 1.03 * exact.features.s[servo::kSqrtA]);
}

TEST(Sensing, AModelFreeServoHoldsASectionPartlyOutOfView) {
  // Scenario D's model-free servo at a target whose section runs beyond the view's edge: the
  // paper's protocol ends it out_of_view at once; clipped, the estimator learns from the samples
  // in view and the servo converges back to the target from the move-away.
  const SceneModel model = sphere({});
  const servo::Vector6d target = servo::pose_to_vector(sphere_pose_at_the_edge(model));
  std::string pose = "target_pose=[";
  for (int i = 0; i < 6; ++i) pose += std::to_string(target[i]) + (i < 5 ? "," : "]");
  const std::vector<std::string> settings = {pose, "arm.mode=kinematic", "servo.gain=0.5"};
  const EpisodeResult paper = run_episode(SceneModel(load_scene("sphere", settings)), {.seed = 1});
  EXPECT_EQ(paper.status, EpisodeStatus::out_of_view) << paper.reason;
  std::vector<std::string> clipped = settings;
  clipped.push_back("sensing.partial_view=clip");
  const EpisodeResult held = run_episode(SceneModel(load_scene("sphere", clipped)), {.seed = 1});
  ASSERT_TRUE(held.converged) << held.reason;
  EXPECT_LT(held.observable_position_error_mm, 0.1);
  EXPECT_THROW(load_scene("soft-tissue-bmode", {"sensing.partial_view=clip"}), InputError);  // a snake ends at the edge
}

TEST(Sensing, FewerThanThreePointsIsALostTarget) {
  Observation out;
  out.polar.samples.resize(10);
  for (int k = 0; k < 2; ++k) out.polar.samples[k].valid = true;
  require_three_points(out);
  ASSERT_FALSE(out.usable());
  EXPECT_EQ(*out.failure, EpisodeStatus::target_lost);
  Observation enough;
  enough.polar.samples.resize(10);
  for (int k = 0; k < 3; ++k) enough.polar.samples[k].valid = true;
  require_three_points(enough);
  EXPECT_TRUE(enough.usable());
}

TEST(Sensing, UnusableSectionNamesWhyTheCutCannotBeServoedOn) {
  const SceneModel model(load_scene("asymmetric"));
  const sim::PlaneSection cut = model.slicer.slice(model.config.target);
  ASSERT_FALSE(cut.empty());
  EXPECT_FALSE(unusable_section(cut, model.config, 1).has_value());
  EXPECT_EQ(unusable_section(sim::PlaneSection{}, model.config, 1)->status, EpisodeStatus::target_lost);
  sim::PlaneSection split = cut;
  split.contours.push_back(cut.contours.front());
  EXPECT_EQ(unusable_section(split, model.config, 1)->status, EpisodeStatus::section_split);
  EXPECT_FALSE(unusable_section(split, model.config, 0).has_value());  // the target's count not known yet
  SceneConfig narrow = model.config;
  narrow.probe.width = 0.002;
  EXPECT_EQ(unusable_section(cut, narrow, 1)->status, EpisodeStatus::out_of_view);
}

}  // namespace
}  // namespace usvs::bench
