#include "bench/loop/model_search.h"

#include <gtest/gtest.h>

#include <numbers>

#include "bench/loop/episode.h"
#include "bench/loop/episode_log.h"
#include "bench/loop/sensing.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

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
