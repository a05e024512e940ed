#include "bench/loop/known_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bench/loop/episode.h"
#include "bench/loop/episode_log.h"
#include "bench/loop/sensing.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"
#include "sim/imaging/section_components.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::bench {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

TEST(ModelRegistration, DrawnPlacementHasTheErrorsSizesAndFollowsTheSeed) {
  const SceneConfig::RegistrationError error{.translation = 0.004, .rotation = 3 * kDeg, .scale = 0.05};
  const Eigen::Vector3d centre(0.01, -0.02, 0.03);
  const ModelPlacement a = draw_model_placement(error, centre, 7);
  // The rotation and the scale are about the centre: the centre moves by the translation alone.
  EXPECT_NEAR((a.apply(centre) - centre).norm(), 0.004, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(a.rotation).angle(), 3 * kDeg, 1e-12);
  EXPECT_NEAR(std::abs(a.scale - 1), 0.05, 1e-12);
  const ModelPlacement again = draw_model_placement(error, centre, 7), other = draw_model_placement(error, centre, 8);
  EXPECT_TRUE(a.offset.isApprox(again.offset) && a.rotation.isApprox(again.rotation) && a.scale == again.scale);
  EXPECT_FALSE(a.offset.isApprox(other.offset));
}

TEST(ModelRegistration, ModelSectionIsTheSectionOfTheMovedMesh) {
  // The placed model's section through the mapped plane equals slicing the moved mesh itself.
  const sim::TriangleMesh kidney = sim::make_kidney(4);
  const sim::SlicingMesh mesh(kidney, "kidney");
  const sim::MeshSlicer slicer(mesh);
  ModelPlacement placement;
  placement.rotation = Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  placement.scale = 1.07;
  placement.offset = Eigen::Vector3d(0.002, -0.001, 0.003);
  sim::TriangleMesh moved = kidney;
  for (Eigen::Vector3d& v : moved.vertices) v = placement.apply(v);
  const sim::SlicingMesh moved_mesh(moved, "moved kidney");
  const sim::MeshSlicer moved_slicer(moved_mesh);
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();
  X_OS.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_OS.translation() = Eigen::Vector3d(0.001, -0.03, 0.002);
  const sim::ProbeGeometry probe;
  const servo::SectionMeasurement expected =
      servo::measure_section(sim::components_in_view(moved_slicer.slice(X_OS), probe).contours);
  const servo::SectionMeasurement got = servo::measure_section(model_section(slicer, placement, X_OS, probe).contours);
  ASSERT_GT(expected.integrals.moments(0, 0), 1e-5);
  EXPECT_NEAR(got.integrals.moments(0, 0), expected.integrals.moments(0, 0), 1e-9 * expected.integrals.moments(0, 0));
  EXPECT_TRUE(got.features.s.isApprox(expected.features.s, 1e-7)) << got.features.s.transpose() << "\n"
                                                                   << expected.features.s.transpose();
  EXPECT_TRUE(got.L.isApprox(expected.L, 1e-6)) << got.L << "\n\n" << expected.L;
}

TEST(ModelRegistration, AModelOutOfViewGivesNoInteraction) {
  // The plane still cuts the model, but beside the field of view: the image would show none of it.
  const sim::TriangleMesh kidney = sim::make_kidney(3);
  const sim::SlicingMesh mesh(kidney, "kidney");
  const sim::MeshSlicer slicer(mesh);
  const sim::ProbeGeometry probe;
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();
  X_OS.translation() = Eigen::Vector3d(0.2, 0, 0);  // the view spans x in [-w/2, w/2] of the probe
  const ModelPlacement identity;
  ASSERT_FALSE(slicer.slice(X_OS).empty());
  const sim::PlaneSection model = model_section(slicer, identity, X_OS, probe);
  EXPECT_TRUE(model.empty());
  // The image's measurement keeps its features; the model gives no L.
  X_OS.translation() = Eigen::Vector3d(0, -0.03, 0);
  const sim::PlaneSection image = sim::components_in_view(slicer.slice(X_OS), probe);
  ASSERT_FALSE(image.empty());
  const SceneConfig config = load_scene("asymmetric");
  const servo::SectionMeasurement measured = servo::measure_section(image.contours);
  const servo::SectionMeasurement none = with_model_interaction(measured, model, image, config, false);
  EXPECT_TRUE(none.L.isZero());
  EXPECT_EQ(none.features.s, measured.features.s);
  // With the model where the object is, its L is the image's.
  const servo::SectionMeasurement same =
      with_model_interaction(measured, model_section(slicer, identity, X_OS, probe), image, config, false);
  EXPECT_TRUE(same.L.isApprox(measured.L, 1e-12));
}

EpisodeResult run(const std::vector<std::string>& overrides, std::uint64_t seed = 3) {
  std::vector<std::string> all = {"arm.mode=kinematic"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return run_episode(SceneModel(load_scene("asymmetric", all)), {.seed = seed, .record_trace = true});
}

TEST(ModelRegistration, AnErrorInTheModelChangesThePathNotTheEquilibrium) {
  // The model enters the model-based law through L alone; s* is learnt from the image, so a servo
  // that converges with a misplaced model stops where it would with the exact one.
  const EpisodeResult exact = run({});
  const EpisodeResult misplaced =
      run({"servo.registration.translation_mm=3", "servo.registration.rotation_deg=3", "servo.registration.scale=0.05"});
  ASSERT_EQ(exact.outcome, Outcome::recovered) << exact.reason;
  ASSERT_EQ(misplaced.outcome, Outcome::recovered) << misplaced.reason;
  EXPECT_NE(misplaced.iterations, exact.iterations);
  EXPECT_FALSE(misplaced.trace[5].v_command.isApprox(exact.trace[5].v_command, 1e-3));
  EXPECT_NEAR(std::abs(misplaced.model_scale - 1), 0.05, 1e-12);
  EXPECT_NEAR(misplaced.model_placement.tail<3>().norm(), 3 * kDeg, 1e-9);
  const nlohmann::json summary = summary_json(misplaced, load_scene("asymmetric", {"servo.registration.scale=0.05"}));
  EXPECT_TRUE(summary.contains("model_registration"));
  EXPECT_FALSE(summary_json(exact, load_scene("asymmetric")).contains("model_registration"));
}

TEST(ModelRegistration, TheModelFreeServoHasNoModelToMisplace) {
  EXPECT_THROW(load_scene("asymmetric-model-free", {"servo.registration.translation_mm=1"}), InputError);
  EXPECT_THROW(load_scene("asymmetric", {"servo.registration.scale=0.6"}), InputError);
}

// ---- The search on the model. ----


// A drawn target of the single-plane anatomy scene (its organ, its rule), and s*, L(s*) of the
// model's section there.
struct Target {
  SceneModel model;
  Eigen::Isometry3d X_star;
  std::vector<SearchPlane> planes;
};

Target single_plane_target(std::uint64_t seed = 4) {
  Target t{SceneModel(load_scene("anatomy-single-plane", {"arm.mode=kinematic", "servo.redundant_features="})), {}, {}};
  Episode episode(t.model);
  episode.reset(seed);
  t.X_star = episode.target();
  const servo::SectionMeasurement m = measure_exact_cut(
      model_section(t.model.slicer, ModelPlacement{}, t.X_star, t.model.config.probe), t.model.config, false);
  t.planes = {{Eigen::Isometry3d::Identity(), m.features.s, m.L}};
  return t;
}

servo::Vector6d offset(double mm, double deg, const Eigen::Vector3d& t_dir, const Eigen::Vector3d& r_dir) {
  servo::Vector6d v;
  v << 1e-3 * mm * t_dir.normalized(), deg * kDeg * r_dir.normalized();
  return v;
}

TEST(ModelSearch, AVirtualRunFromNearTheTargetEndsOnItsImageAndPose) {
  const Target t = single_plane_target();
  const SceneConfig& config = t.model.config;
  const Eigen::Isometry3d start = t.X_star * servo::pose_from_vector(offset(3, 4, {1, -1, 2}, {-1, 2, 1}));
  const std::optional<Eigen::Isometry3d> end =
      virtual_servo(t.model.slicer, ModelPlacement{}, config, t.planes, start, 400);
  ASSERT_TRUE(end);
  // Its image is the target's within the search's tolerance, and the pose, which six features
  // of one plane fix, is the target's.
  const servo::SectionMeasurement m =
      measure_exact_cut(model_section(t.model.slicer, ModelPlacement{}, *end, config.probe), config, false);
  const servo::FeatureVector e = servo::masked(
      servo::normalized_feature_error(servo::feature_error(m.features.s, t.planes[0].s_desired, config.feature_set),
                                      t.planes[0].s_desired),
      config.law.features);
  EXPECT_LT(e.lpNorm<Eigen::Infinity>(), kConvergedError);
  const servo::PoseError pe = servo::pose_error(*end, t.X_star);
  EXPECT_LT(pe.position_norm(), 1e-3);
  EXPECT_LT(pe.rotation_norm(), 1 * kDeg);
  // Too few images to get there: no pose.
  EXPECT_FALSE(virtual_servo(t.model.slicer, ModelPlacement{}, config, t.planes, start, 3));
}

TEST(ModelSearch, AVirtualRunWhosePlaneMissesTheModelFails) {
  const Target t = single_plane_target();
  Eigen::Isometry3d away = t.X_star;
  away.translation() += 0.5 * away.linear().col(2);  // half a metre along the plane's normal
  EXPECT_FALSE(virtual_servo(t.model.slicer, ModelPlacement{}, t.model.config, t.planes, away, 100));
}

TEST(ModelSearch, FindsTheTargetFromAStartWhosePlaneMissesTheObject) {
  // From 40 mm along the plane's normal the image is empty: the servo alone cannot begin. The
  // poses drawn around the start reach the object; those that end on the target's image end at
  // the target, and the search is the same for the same seed.
  Target t = single_plane_target();
  SceneConfig config = t.model.config;
  config.model_search.active = true;
  config.model_search.translation = 0.045;
  config.model_search.rotation = 10 * kDeg;
  config.model_search.starts = 48;
  Eigen::Isometry3d start = t.X_star;
  start.translation() += 0.04 * start.linear().col(2);
  ASSERT_TRUE(model_section(t.model.slicer, ModelPlacement{}, start, config.probe).empty());
  const ModelSearchResult found = search_model(t.model.slicer, ModelPlacement{}, config, t.planes, start, 11);
  EXPECT_EQ(found.runs, 48);
  ASSERT_TRUE(found.pose);
  EXPECT_GE(found.converged, 1);
  const servo::PoseError pe = servo::pose_error(*found.pose, t.X_star);
  EXPECT_LT(pe.position_norm(), 1e-3);
  EXPECT_LT(pe.rotation_norm(), 1 * kDeg);
  // Another seed draws other starts: other runs reach the target (an end pose that differs),
  // and the target is found again.
  const ModelSearchResult other = search_model(t.model.slicer, ModelPlacement{}, config, t.planes, start, 12);
  ASSERT_TRUE(other.pose);
  EXPECT_FALSE(other.pose->isApprox(*found.pose, 1e-12));
  EXPECT_LT(servo::pose_error(*other.pose, t.X_star).position_norm(), 1e-3);
}

TEST(ModelSearch, ASearchOnAMisplacedModelFindsTheModelsTarget) {
  // The robot believes the object 3 mm off where it is: the search finds the pose whose model
  // images are the target's, the target moved by the model's offset.
  const Target t = single_plane_target();
  SceneConfig config = t.model.config;
  config.model_search.active = true;
  ModelPlacement misplaced;
  misplaced.offset = Eigen::Vector3d(0.002, -0.001, 0.002);
  const Eigen::Isometry3d start = t.X_star * servo::pose_from_vector(offset(4, 5, {-1, 2, 1}, {1, 1, -2}));
  const ModelSearchResult found = search_model(t.model.slicer, misplaced, config, t.planes, start, 5);
  ASSERT_TRUE(found.pose);
  Eigen::Isometry3d model_target = t.X_star;
  model_target.translation() += misplaced.offset;
  const servo::PoseError pe = servo::pose_error(*found.pose, model_target);
  EXPECT_LT(pe.position_norm(), 1e-3);
  EXPECT_LT(pe.rotation_norm(), 1 * kDeg);
  EXPECT_GT(servo::pose_error(*found.pose, t.X_star).position_norm(), 2e-3);
}

TEST(ModelSearch, TheSceneFieldNeedsAStillObjectsModelAndEveryComponent) {
  const SceneConfig c = load_scene("anatomy", {"servo.model_search={\"starts\": 8}"});
  EXPECT_TRUE(c.model_search.active);
  EXPECT_EQ(c.model_search.starts, 8);
  EXPECT_NEAR(c.model_search.translation, 0.02, 1e-15);  // the defaults kept
  EXPECT_EQ(c.to_json()["servo"]["model_search"]["starts"], 8);
  EXPECT_FALSE(load_scene("anatomy").model_search.active);
  EXPECT_FALSE(load_scene("anatomy").to_json()["servo"].contains("model_search"));
  const auto message = [](const std::string& scene, std::vector<std::string> overrides) {
    overrides.insert(overrides.begin(), "servo.model_search={}");  // the block first: its fields may follow
    try {
      load_scene(scene, overrides);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // Each refusal names the field, and the search as the reason.
  const auto refuses = [&](const std::string& scene, const std::vector<std::string>& overrides, const std::string& field) {
    const std::string m = message(scene, overrides);
    EXPECT_NE(m.find(field), std::string::npos) << m;
    EXPECT_NE(m.find("with servo.model_search"), std::string::npos) << m;
  };
  refuses("anatomy-model-free", {}, "servo.normals");
  refuses("anatomy", {"sensing.components=one"}, "sensing.components");
  refuses("anatomy", {"object.motion={\"model\":\"drift\"}"}, "object.motion");
  refuses("asymmetric", {}, "sensing.components");
  refuses("anatomy-single-plane", {}, "servo.redundant_features");
  refuses("anatomy", {"sensing.contour=polar", "sensing.components=tracked"}, "sensing.c");
  refuses("anatomy", {"servo.latency_frames=2"}, "servo.latency_frames");
  refuses("anatomy-single-plane", {"servo.redundant_features=", "servo.interaction_filter_frames=5"},
          "servo.interaction_filter_frames");
  EXPECT_NE(message("anatomy", {"servo.model_search.approach_gain=30"}).find("servo.model_search.approach_gain"),
            std::string::npos);  // at most servo.rate_hz (25)
  EXPECT_NE(message("anatomy", {"servo.model_search.translation_mm=0"}).find("servo.model_search.translation_mm"),
            std::string::npos);
}

// A far start of the biplane anatomy scene (organ seed 110, a trial of the far-start study) where
// the probe's second plane misses the organ: the servo alone ends at its first image, the search
// moves the probe to the target's pose on the model first and the servo then recovers it.
TEST(ModelSearch, AnEpisodeFromAFarStartRecoversWhereTheServoAloneLosesTheSection) {
  const std::vector<std::string> base = {"arm.mode=kinematic", "object.organ.seed=110"};
  servo::Vector6d start;
  start << -0.012263424594968042, 0.010022884493265922, -0.0022694060099908279, -0.18082938092930981,
      -0.10899052850520634, 0.27797260225346282;
  const std::uint64_t seed = 14721791963215577769ull;
  const SceneModel plain(load_scene("anatomy", base));
  Episode alone(plain);
  alone.reset(seed, start);
  EXPECT_EQ(alone.status(), EpisodeStatus::target_lost) << alone.reason();

  std::vector<std::string> with = base;
  with.push_back("servo.model_search={}");
  const SceneModel searching(load_scene("anatomy", with));
  Episode episode(searching, {.record_trace = true});
  ASSERT_TRUE(episode.reset(seed, start)) << episode.reason();
  // The servo's first image is near the target: the planned move took the probe there.
  EXPECT_LT(episode.position_error_mm(), 0.5);
  while (!episode.done()) episode.step_law();
  const EpisodeResult r = episode.finish();
  EXPECT_EQ(r.outcome, Outcome::recovered) << r.reason;
  EXPECT_GT(r.approach_images, 10);
  EXPECT_TRUE(r.approach_reached);
  EXPECT_EQ(r.model_search_runs, searching.config.model_search.starts);
  EXPECT_GE(r.model_search_converged, 1);
  int approach_rows = 0;
  for (const TraceRow& row : r.trace) {
    if (row.phase != "approach") continue;
    ++approach_rows;
    EXPECT_TRUE(row.error.array().isNaN().all());  // no image is measured on the planned move
  }
  EXPECT_EQ(approach_rows, r.approach_images);
  const nlohmann::json summary = summary_json(r, searching.config);
  EXPECT_EQ(summary["model_search"]["approach_images"], r.approach_images);
  EXPECT_EQ(summary["model_search"]["converged"], r.model_search_converged);
}

}  // namespace
}  // namespace usvs::bench
