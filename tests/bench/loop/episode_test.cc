#include "bench/loop/episode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <fstream>
#include <set>
#include <sstream>

#include "bench/loop/episode_log.h"
#include "bench/scene/scene.h"
#include "servo/measurement.h"
#include "servo/observability.h"
#include "sim/mesh/mesh_io.h"
#include "sim/core/input_error.h"
#include "sim/mesh/mesh_shapes.h"
#include "sim/imaging/section_components.h"

namespace usvs::bench {
namespace {

EpisodeResult run_scene(const std::string& name, const std::vector<std::string>& overrides = {}) {
  const SceneModel model(load_scene(name, overrides));
  return run_episode(model);
}

// Least-squares slope and R^2 of log|e_k| against time over the servo rows where the error is
// between 30 % and 0.1 % of its start: the exponential decay of eq. 55 is a line there.
struct Decay {
  double slope = 0, r2 = 0;
  int points = 0;
};
Decay decay_of(const EpisodeResult& r, int k) {
  std::vector<double> t, y;
  double e0 = -1;
  for (const TraceRow& row : r.trace) {
    if (row.phase != "servo") continue;
    const double e = std::abs(row.error[k]);
    if (e0 < 0) e0 = e;
    if (e < 0.3 * e0 && e > 1e-3 * e0) t.push_back(row.time), y.push_back(std::log(e));
  }
  Decay d;
  d.points = static_cast<int>(t.size());
  if (d.points < 5) return d;
  double mt = 0, my = 0;
  for (size_t i = 0; i < t.size(); ++i) mt += t[i] / t.size(), my += y[i] / t.size();
  double stt = 0, sty = 0, syy = 0;
  for (size_t i = 0; i < t.size(); ++i)
    stt += (t[i] - mt) * (t[i] - mt), sty += (t[i] - mt) * (y[i] - my), syy += (y[i] - my) * (y[i] - my);
  d.slope = sty / stt;
  d.r2 = sty * sty / (stt * syy);
  return d;
}

void expect_exponential_convergence(const std::string& scene, double gain) {
  const SceneConfig config = load_scene(scene);
  const EpisodeResult r = run_scene(scene);
  ASSERT_EQ(r.status, EpisodeStatus::converged) << scene << ": " << r.reason;
  EXPECT_TRUE(r.converged);
  for (int k = 0; k < servo::kFeatureCount; ++k) {
    if (!config.law.features[k]) continue;
    const Decay d = decay_of(r, k);
    if (d.points < 5) continue;  // this feature started (nearly) at its goal
    // log|e| falls on a line of slope -lambda (1/s): within 25 %, and a good line.
    EXPECT_NEAR(d.slope, -gain, 0.25 * gain) << scene << " " << servo::kFeatureNames[k];
    EXPECT_GT(d.r2, 0.97) << scene << " " << servo::kFeatureNames[k];
  }
}

TEST(Episode, ScenarioAEllipsoidConvergesExponentially) { expect_exponential_convergence("ellipsoid", 0.7); }
TEST(Episode, ScenarioBCylinderConvergesExponentially) { expect_exponential_convergence("cylinder", 0.7); }
TEST(Episode, AsymmetricConvergesExponentially) { expect_exponential_convergence("asymmetric", 0.7); }

TEST(Episode, AsymmetricRecoversThePoseWithArmDynamics) {
  const SceneConfig config = load_scene("asymmetric");
  ASSERT_FALSE(config.arm.kinematic);
  const EpisodeResult r = run_scene("asymmetric");
  ASSERT_EQ(r.status, EpisodeStatus::converged) << r.reason;
  EXPECT_TRUE(r.pose_recovered);
  EXPECT_LT(r.position_error_mm, 0.01);
  EXPECT_LT(r.rotation_error_deg, 0.01);
  EXPECT_GT(r.min_singular_value_at_target, 0.05);  // a well-conditioned target
}

TEST(Episode, FiveFeaturesConvergeWithoutRecoveringThePose) {
  // The cylinder's image does not change along its axis: the features converge, the pose does not,
  // and the episode says so: L(s*) has rank 5, the outcome is "unobservable", and the error the
  // features can see (all but the translation along the axis, a straight line in the log map) is
  // far below the full error.
  const EpisodeResult r = run_scene("cylinder");
  ASSERT_TRUE(r.converged);
  EXPECT_FALSE(r.pose_recovered);
  EXPECT_EQ(r.interaction_rank_at_target, 5);
  EXPECT_FALSE(r.pose_observable);
  EXPECT_EQ(r.outcome, Outcome::unobservable);
  EXPECT_GT(r.position_error_mm, 1.0);
  EXPECT_LT(r.observable_position_error_mm, 0.05 * r.position_error_mm);
}

// stop.settled_step_mm: features held to a tolerance they reach only after the iteration limit
// end at that limit without it; with it the episode ends converged at the first image where the
// law's step v / lambda (rotations times the 20 mm rotation length), averaged over the last
// settle_iterations commands, is below the threshold in every component: read back from the trace.
TEST(Episode, ASettledStepEndsAnEpisodeWhoseFeaturesStopShortOfTheTolerance) {
  const std::vector<std::string> strict = {"stop.feature_tolerance=1e-12", "stop.max_iterations=400"};
  const EpisodeResult limit = run_scene("asymmetric", strict);
  ASSERT_EQ(limit.status, EpisodeStatus::max_iterations) << limit.reason;
  std::vector<std::string> settling = strict;
  settling.push_back("stop.settled_step_mm=0.05");
  const SceneConfig config = load_scene("asymmetric", settling);
  const EpisodeResult r = run_scene("asymmetric", settling);
  ASSERT_EQ(r.status, EpisodeStatus::converged) << r.reason;
  EXPECT_NE(r.reason.find("step settled"), std::string::npos) << r.reason;
  EXPECT_TRUE(r.step_settled);
  EXPECT_FALSE(limit.step_settled);
  std::vector<servo::Vector6d> steps;
  for (const TraceRow& row : r.trace)
    if (row.phase == "servo") {
      servo::Vector6d step = row.v_command / config.law.gain;
      step.tail<3>() *= config.law.rotation_length;
      steps.push_back(step);
    }
  const int n = config.settle_iterations;
  ASSERT_GT(static_cast<int>(steps.size()), n + 1);
  const auto window_mean = [&](size_t end) {
    servo::Vector6d sum = servo::Vector6d::Zero();
    for (size_t k = end - n; k < end; ++k) sum += steps[k];
    return (sum / n).lpNorm<Eigen::Infinity>();
  };
  EXPECT_LT(window_mean(steps.size()), config.settled_step);
  EXPECT_GE(window_mean(steps.size() - 1), config.settled_step);  // not one image earlier
  // The step is the law's estimate of the way left: at the end the pose is about that close.
  EXPECT_LT(r.position_error_mm, 4 * 1e3 * config.settled_step);
  EXPECT_LT(r.iterations, limit.iterations);
}

TEST(Episode, RankAtTheTargetFollowsTheFeaturesAndTheObject) {
  // Scenario A: five features on the ellipsoid; D: three on the sphere; C: all six on the
  // asymmetric object, whose pose is then observable and recovered.
  const EpisodeResult a = run_scene("ellipsoid");
  EXPECT_EQ(a.interaction_rank_at_target, 5);
  EXPECT_EQ(a.outcome, Outcome::unobservable);
  const EpisodeResult d = run_scene("sphere", {"stop.max_iterations=5"});
  EXPECT_EQ(d.interaction_rank_at_target, 3);
  EXPECT_FALSE(d.pose_observable);
  EXPECT_EQ(d.outcome, Outcome::failed);  // stopped at 5 iterations: not converged
  const EpisodeResult c = run_scene("asymmetric");
  EXPECT_EQ(c.interaction_rank_at_target, 6);
  EXPECT_EQ(c.outcome, Outcome::recovered);
  // Observable: the projection is the whole twist, so the errors agree to first order.
  EXPECT_NEAR(c.observable_position_error_mm, c.position_error_mm, 0.1 * c.position_error_mm + 1e-6);
}

TEST(Episode, AnatomyScenesServoOnARandomOrganAtADrawnTarget) {
  // The bundled anatomy scenes: organ 0, the target of seed 0 drawn by the rule; the model-based
  // scenes (a biplane probe, one plane) and the model-free scene recover the pose, the model-free
  // one with a full-rank L(s*).
  const EpisodeResult mb = run_scene("anatomy", {"arm.mode=kinematic"});
  EXPECT_TRUE(mb.target_drawn);
  EXPECT_EQ(mb.outcome, Outcome::recovered) << mb.reason;
  const EpisodeResult one_plane = run_scene("anatomy-single-plane", {"arm.mode=kinematic"});
  EXPECT_EQ(one_plane.outcome, Outcome::recovered) << one_plane.reason;
  for (const char* model_free : {"anatomy-model-free", "anatomy-model-free-single-plane"}) {
    const EpisodeResult mf = run_scene(model_free);
    EXPECT_EQ(mf.outcome, Outcome::recovered) << model_free << ": " << mf.reason;
    EXPECT_LT(mf.position_error_mm, 0.1) << model_free;
    EXPECT_EQ(mf.interaction_rank_at_target, 6) << model_free;
  }
}

TEST(Episode, RedundantInvariantsLeaveAPoseWithTheTargetsSixFeatures) {
  // A trial of suite anatomy-study (organ 14, 3 mm / 5 deg start): with the six features the law
  // converges in the image at another pose; the three redundant invariants under them, by the
  // least-squares law, tell that pose apart and recover the target.
  auto episode = [](const std::string& redundant) {
    const SceneConfig config = load_scene(
        "anatomy-single-plane", {"arm.mode=kinematic", "object.organ.seed=14", "servo.redundant_features=" + redundant,
                    "start.offset=[0.00045342373427566501, 0.0013874508710751887, -0.0026209515442961193, "
                    "0.06329644163067831, 0.0063509203796626966, -0.05973827735960445]"});
    return run_episode(SceneModel(config), {.seed = 15896808418960037914ull});
  };
  const EpisodeResult six = episode(""), nine = episode("phi3,phi4,phi5");
  ASSERT_TRUE(six.converged) << six.reason;
  EXPECT_EQ(six.outcome, Outcome::ambiguous);
  EXPECT_GT(six.position_error_mm, 0.5);
  ASSERT_TRUE(nine.converged) << nine.reason;
  EXPECT_EQ(nine.outcome, Outcome::recovered);
  EXPECT_LT(nine.position_error_mm, 0.01);
  EXPECT_THROW(load_scene("anatomy-single-plane", {"servo.redundant_features=phi3,phi9"}), InputError);
  EXPECT_THROW(load_scene("anatomy-single-plane", {"servo.features=xg,yg,alpha,sqrt_a,phi1"}), InputError);  // needs all six
}

TEST(Episode, AFailureAtTheTargetIsNeverARecoveredPose) {
  // A field of view narrower than the section: out of view at the target, before s* is learnt,
  // with the probe still exactly there (pose error 0). Not "pose recovered"; no s* to report.
  const SceneConfig config = load_scene("asymmetric", {"probe.width=0.01"});
  const EpisodeResult r = run_episode(SceneModel(config));
  EXPECT_EQ(r.status, EpisodeStatus::out_of_view);
  EXPECT_LT(r.position_error_mm, 1e-6);
  EXPECT_FALSE(r.pose_recovered);
  EXPECT_FALSE(r.target_captured);
  EXPECT_EQ(r.outcome, Outcome::failed);
  EXPECT_EQ(outcome_label(r), "out_of_view");
  const nlohmann::json summary = summary_json(r, config);
  EXPECT_FALSE(summary["pose_recovered"].get<bool>());
  EXPECT_TRUE(summary["s_desired"].is_null());
  EXPECT_NE(outcome_line(r).find("failed"), std::string::npos);
  EXPECT_EQ(outcome_line(r).find("recovered"), std::string::npos);
}

// summary.json holds every score of score_fields() under its name with the episode's value (the
// moving object's only when the object moves), as results.csv does for those it has a column for.
TEST(Episode, SummaryHoldsEveryScore) {
  const SceneConfig config = load_scene("sphere");
  EpisodeResult r;
  for (size_t k = 0; k < score_fields().size(); ++k) {
    const ScoreField& f = score_fields()[k];
    f.set(r, f.kind == ScoreKind::boolean ? 1.0 : static_cast<double>(k) + (f.kind == ScoreKind::number ? 0.25 : 0.0));
  }
  for (const bool moving : {false, true}) {
    r.object_moving = moving;
    const nlohmann::json summary = summary_json(r, config);
    for (size_t k = 0; k < score_fields().size(); ++k) {
      const ScoreField& f = score_fields()[k];
      if (f.tracking && !moving) {
        EXPECT_FALSE(summary.contains(f.name)) << f.name;
        continue;
      }
      ASSERT_TRUE(summary.contains(f.name)) << f.name;
      const nlohmann::json& v = summary[f.name];
      switch (f.kind) {
        case ScoreKind::boolean: EXPECT_TRUE(v.is_boolean() && v.get<bool>()) << f.name; break;
        case ScoreKind::integer:
          EXPECT_TRUE(v.is_number_integer() && v.get<long long>() == static_cast<long long>(k)) << f.name;
          break;
        case ScoreKind::number:
          EXPECT_TRUE(v.is_number_float() && v.get<double>() == static_cast<double>(k) + 0.25) << f.name;
          break;
      }
    }
  }
  // The keys are a contract (scripts read them by name): a still object's episode has exactly
  // these, a moving object's these and the tracking ones.
  r.object_moving = false;
  std::set<std::string> keys;
  const nlohmann::json still_summary = summary_json(r, config);
  for (const auto& [key, value] : still_summary.items()) keys.insert(key);
  const std::set<std::string> still = {
      "condition_number_at_target", "condition_number_final", "config", "contour_error_position_mm",
      "contour_error_rotation_deg", "converged", "final_feature_error", "final_normalized_error",
      "interaction_rank_at_target", "iterations", "linear_image_error", "min_singular_value_at_target",
      "non_star_frames", "normal_error_median_deg", "normal_error_p95_deg", "observable_position_error_mm",
      "observable_rotation_error_deg", "outcome", "pose_observable", "pose_recovered", "position_error_mm",
      "position_error_mm_last25", "realtime_factor", "reason", "rotation_error_deg", "rotation_error_deg_last25",
      "s_desired", "scene", "seed", "sim_time_s", "speed_limited_iterations", "status", "target_drawn",
      "time_breakdown_s", "true_image_error", "wall_time_s",
      // target_drawn set: the rule the drawn target came from
      "target_rule"};
  EXPECT_EQ(keys, still);
  r.object_moving = true;
  keys.clear();
  const nlohmann::json moving_summary = summary_json(r, config);
  for (const auto& [key, value] : moving_summary.items()) keys.insert(key);
  std::set<std::string> moving = still;
  for (const char* k : {"still_probe_feature_rms", "still_probe_lost_frames", "still_probe_p95_deg", "still_probe_p95_mm",
                        "still_probe_rms_deg", "still_probe_rms_mm", "tracking_feature_rms", "tracking_p95_deg",
                        "tracking_p95_mm", "tracking_rms_deg", "tracking_rms_mm", "tracking_samples"})
    moving.insert(k);
  EXPECT_EQ(keys, moving);
}

TEST(Episode, AchievedTwistFollowsTheCommand) {
  const EpisodeResult r = run_scene("asymmetric");
  // Over the servo phase, after the first iterations' transient: the twist achieved at the next
  // image follows the command given at this one within a few percent of its size.
  double residual = 0, size = 0;
  for (size_t i = 5; i + 1 < r.trace.size(); ++i) {
    if (r.trace[i].phase != "servo") continue;
    residual += (r.trace[i + 1].v_achieved - r.trace[i].v_command).norm();
    size += r.trace[i].v_command.norm();
  }
  ASSERT_GT(size, 0);
  EXPECT_LT(residual / size, 0.05);
}

TEST(Episode, KinematicModeMatchesDynamicMode) {
  const EpisodeResult dynamic = run_scene("asymmetric");
  const EpisodeResult kinematic = run_scene("asymmetric", {"arm.mode=kinematic"});
  ASSERT_TRUE(kinematic.converged) << kinematic.reason;
  EXPECT_LT(kinematic.position_error_mm, 0.01);
  EXPECT_NEAR(kinematic.iterations, dynamic.iterations, 0.1 * dynamic.iterations);
}


std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Episode, SameSeedGivesByteIdenticalTraces) {
  const SceneConfig config = load_scene("asymmetric", {"stop.max_iterations=120"});
  const SceneModel model(config);
  const std::string base = ::testing::TempDir() + "/usvs_determinism";
  for (int run = 0; run < 2; ++run) write_episode(base + std::to_string(run), run_episode(model, {.seed = 3}), config);
  const std::string a = read_file(base + "0/trace.csv"), b = read_file(base + "1/trace.csv");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
}


std::string temp_path(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/usvs_episode_test";
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

// Three 1 cm spheres: one at the origin, two at object x = side_x, y = +-side_y; written to `name`.
std::string three_spheres_file(const std::string& name, double side_x, double side_y = 0.02) {
  sim::TriangleMesh mesh;
  for (const Eigen::Vector3d& centre : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(side_x, side_y, 0), Eigen::Vector3d(side_x, -side_y, 0)}) {
    const sim::TriangleMesh ball = sim::make_sphere(0.01, 3);
    const int base = static_cast<int>(mesh.vertices.size());
    for (const auto& v : ball.vertices) mesh.vertices.push_back(v + centre);
    for (const auto& f : ball.faces) mesh.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  }
  const std::string path = temp_path(name);
  sim::save_mesh(mesh, path);
  return path;
}

TEST(EpisodeFaults, UnstablePhysicsIsRecorded) {
  // The bundled arm with unlimited motors and a joint derivative gain the 2 ms step cannot
  // integrate (Kd dt = 100): MuJoCo's bad-acceleration warning ends the episode.
  std::string xml = read_file(std::string(USVS_SOURCE_DIR) + "/scenes/arm.xml");
  auto replace = [&](const std::string& from, const std::string& to) {
    for (size_t at = xml.find(from); at != std::string::npos; at = xml.find(from, at + to.size())) xml.replace(at, from.size(), to);
  };
  replace("name=\"joint_kd\" data=\"120\"", "name=\"joint_kd\" data=\"50000\"");
  replace("ctrllimited=\"true\"", "ctrllimited=\"false\"");
  const std::string path = temp_path("arm_unstable.xml");
  std::ofstream(path) << xml;
  const EpisodeResult r = run_scene("asymmetric", {"arm.mjcf=\"" + path + "\""});
  EXPECT_EQ(status_name(r.status), std::string("unstable")) << r.reason;
  EXPECT_NE(r.reason.find("mjWARN_BADQACC"), std::string::npos) << r.reason;
}

TEST(EpisodeFaults, SectionSplittingIsRecorded) {
  // Three 1 cm spheres: the target plane (object x = 4 mm) cuts the middle one only; a start
  // turned 0.8 rad about the depth axis sweeps the plane through a side sphere as well.
  const std::string path = three_spheres_file("three_spheres.stl", 0.025);
  const EpisodeResult r = run_scene("asymmetric", {"object.mesh=\"" + path + "\"", "servo.features=\"xg,yg,sqrt_a\"",
                                                   "target_pose=[0.004,0,0.06,-1.2092,1.2092,-1.2092]",
                                                   "start.offset=[0,0,0,0,0.8,0]", "probe.width=0.12"});
  EXPECT_EQ(status_name(r.status), std::string("section_split")) << r.reason;
  EXPECT_NE(r.reason.find("1 at the target"), std::string::npos) << r.reason;
}

// Three 1 cm spheres as in SectionSplittingIsRecorded, the side ones 16 mm along the plane's
// normal: a probe driven along its normal (object x) at 1.5 mm/s leaves the middle sphere's
// cut in view while the plane enters the side spheres at x = 6 mm, 33 images in. The status is
// declared at the first image whose plane shows a second component in view, not at the next
// periodic full slice (servo.full_slice_period 25); sensing.components all and tracked servo on.
std::string split_test_mesh() { return three_spheres_file("split_spheres.stl", 0.016, 0.022); }

struct DrivenEpisode {
  EpisodeStatus status;
  int images;             // servo images when it ended (or when driving stopped)
  int first_split_image;  // the first image whose full cut shows two components in view (-1: none)
};

DrivenEpisode drive_along_the_normal(const std::string& components, int images) {
  const SceneModel model(load_scene("asymmetric", {"object.mesh=\"" + split_test_mesh() + "\"",
                                                   "servo.features=\"xg,yg,sqrt_a\"", "arm.mode=kinematic",
                                                   "target_pose=[0.004,0,0.06,-1.2092,1.2092,-1.2092]",
                                                   "start.offset=[0,0,0.0002,0,0,0]", "probe.width=0.12",
                                                   "sensing.components=" + components}));
  Episode episode(model);
  EXPECT_TRUE(episode.reset(1));
  // The body twist moving the plane along object +x.
  servo::Vector6d v = servo::Vector6d::Zero();
  v.head<3>() = episode.probe_pose().linear().transpose() * Eigen::Vector3d(0.0015, 0, 0);
  DrivenEpisode out{EpisodeStatus::max_iterations, 0, -1};
  while (!episode.done() && episode.servo_images() < images) {
    episode.step(v);
    const sim::PlaneSection shown = sim::components_in_view(model.slicer.slice(episode.probe_pose()), model.config.probe);
    if (out.first_split_image < 0 && shown.contours.size() >= 2) out.first_split_image = episode.servo_images();
    if (!episode.done() && components != "one") {
      EXPECT_EQ(episode.section().contours.size(), components == "all" ? shown.contours.size() : 1u)
          << "image " << episode.servo_images();
    }
  }
  out.images = episode.servo_images();
  if (episode.done()) out.status = *episode.status();
  return out;
}

TEST(EpisodeFaults, ASplitIsDeclaredAtTheImageThatShowsIt) {
  const DrivenEpisode one = drive_along_the_normal("one", 80);
  ASSERT_GT(one.first_split_image, 1);
  EXPECT_NE(one.first_split_image % 25, 0);  // not an image a periodic full slice would catch
  EXPECT_EQ(status_name(one.status), std::string("section_split"));
  EXPECT_EQ(one.images, one.first_split_image);
  // Every component, or the one followed: the episode goes on past the split.
  for (const std::string components : {"all", "tracked"}) {
    const DrivenEpisode other = drive_along_the_normal(components, one.first_split_image + 10);
    EXPECT_EQ(other.images, one.first_split_image + 10) << components << ": " << status_name(other.status);
    EXPECT_EQ(other.first_split_image, one.first_split_image) << components;
  }
}

TEST(ModelFree, ScenarioCRecoversThePoseWithNoiseFreeSensing) {
  const SceneConfig config = load_scene("asymmetric-model-free");
  ASSERT_EQ(config.normals, NormalSource::estimated);
  ASSERT_FALSE(config.noise.any());
  const EpisodeResult r = run_scene("asymmetric-model-free");
  ASSERT_EQ(r.status, EpisodeStatus::converged) << r.reason;
  EXPECT_LT(r.position_error_mm, 0.05);
  EXPECT_LT(r.rotation_error_deg, 0.05);
  // The estimator against the truth, over the servo iterations: median normal error ~0.9 deg.
  EXPECT_GT(r.normal_error_median_deg, 0.0);
  EXPECT_LT(r.normal_error_median_deg, 2.0);
  EXPECT_LT(r.normal_error_p95_deg, 4.0);
}

TEST(ModelFree, TheEstimatorsDesiredLRecoversScenarioCAsTheCurrentOneDoes) {
  // servo.interaction desired / mean with estimated normals: L(s*) from the estimated curves at
  // the target's contour (the move-away starts there). Same endpoint as the paper's current L.
  for (const char* choice : {"desired", "mean"}) {
    const EpisodeResult r = run_scene("asymmetric-model-free", {std::string("servo.interaction=") + choice});
    ASSERT_EQ(r.status, EpisodeStatus::converged) << choice << ": " << r.reason;
    EXPECT_LT(r.position_error_mm, 0.05) << choice;
    EXPECT_LT(r.rotation_error_deg, 0.05) << choice;
  }
}

TEST(ModelFree, ScenarioDSphereConvergesInTheImage) {
  const EpisodeResult r = run_scene("sphere");
  ASSERT_EQ(r.status, EpisodeStatus::converged) << r.reason;
  EXPECT_LT(r.final_normalized_error, 5e-5);
}

TEST(ModelFree, ScenarioEEndsWithinTheTargetBoundUnderContourNoise) {
  // The bound for scenario E: within 0.3 mm and 0.5 degrees of the target (the norms of
  // the position and theta-u errors averaged over the last 25 iterations), twice better than the
  // paper's gelatin result (0.75 mm, 1.06 degrees). Measured over seeds 0-9: 0.017-0.27 mm and
  // 0.06-0.39 degrees, limited by s* learnt from 25 noisy images; seeds 0-2: <= 0.07 mm, 0.15 deg.
  const SceneConfig config = load_scene("soft-tissue");
  ASSERT_TRUE(config.noise.any());
  const SceneModel model(config);
  for (const std::uint64_t seed : {0, 1, 2}) {
    const EpisodeResult r = run_episode(model, {.seed = seed});
    ASSERT_EQ(r.status, EpisodeStatus::converged) << "seed " << seed << ": " << r.reason;
    EXPECT_LT(r.position_error_mm_last25, 0.3) << "seed " << seed;
    EXPECT_LT(r.rotation_error_deg_last25, 0.5) << "seed " << seed;
    EXPECT_TRUE(r.pose_recovered) << "seed " << seed;
  }
}

TEST(ModelFree, NoisyEpisodesAreDeterministicPerSeed) {
  const SceneConfig config = load_scene("soft-tissue", {"stop.max_iterations=150"});
  const SceneModel model(config);
  const EpisodeResult a = run_episode(model, {.seed = 4}), b = run_episode(model, {.seed = 4}),
                      c = run_episode(model, {.seed = 5});
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (size_t k = 0; k < a.trace.size(); ++k) {
    ASSERT_EQ(a.trace[k].s, b.trace[k].s) << k;
    ASSERT_EQ(a.trace[k].v_command, b.trace[k].v_command) << k;
  }
  EXPECT_NE(a.trace.back().s, c.trace.back().s);  // another seed, other noise
}

TEST(ModelFree, TheLast25PoseErrorIsTheMeanOfTheLastServoRowsTracedOrNot) {
  // A batch runs untraced; its results.csv reports the last-25 mean all the same, and it must be
  // the mean of the last 25 servo rows of the same episode traced.
  const SceneConfig config = load_scene("soft-tissue", {"stop.max_iterations=150"});
  const SceneModel model(config);
  const EpisodeResult traced = run_episode(model, {.seed = 4});
  const EpisodeResult untraced = run_episode(model, {.seed = 4, .record_trace = false});
  ASSERT_TRUE(untraced.trace.empty());
  double mm = 0, deg = 0;
  int rows = 0;
  for (auto it = traced.trace.rbegin(); it != traced.trace.rend() && rows < 25; ++it, ++rows) {
    ASSERT_EQ(it->phase, "servo");
    mm += it->position_error_mm / 25, deg += it->rotation_error_deg / 25;
  }
  ASSERT_EQ(rows, 25);
  EXPECT_NEAR(traced.position_error_mm_last25, mm, 1e-12);
  EXPECT_NEAR(traced.rotation_error_deg_last25, deg, 1e-12);
  EXPECT_EQ(untraced.position_error_mm_last25, traced.position_error_mm_last25);
  EXPECT_EQ(untraced.rotation_error_deg_last25, traced.rotation_error_deg_last25);
  // Still moving at 150 iterations: the mean is not the final value.
  EXPECT_GT(std::abs(traced.position_error_mm_last25 - traced.position_error_mm), 1e-6);
}

TEST(ModelFree, ReportsTheTargetsSensitivityToContourError) {
  // The episode's contour_error_* is servo::contour_error_effect at the reference error on the true
  // section at the target, with the true L(s*) and the scene's features, in mm and degrees; it
  // is the same with the noise model's contours (the servo's contours do not enter it).
  const SceneConfig config = load_scene("soft-tissue", {"stop.max_iterations=5"});
  const SceneModel model(config);
  const EpisodeResult r = run_episode(model, {.seed = 4, .record_trace = false});
  ASSERT_TRUE(r.target_captured);
  const sim::PlaneSection section = model.slicer.slice(r.target);
  const servo::ContourErrorEffect e =
      servo::contour_error_effect(section.contours, servo::measure_section(section.contours, config.feature_set),
                                  config.law.features, kReferenceContourError, kReferenceContourLength);
  ASSERT_TRUE(e.defined);
  EXPECT_NEAR(r.contour_error_position_mm, 1e3 * e.spread.position, 1e-9);
  EXPECT_NEAR(r.contour_error_rotation_deg, e.spread.rotation * 180 / std::numbers::pi, 1e-9);
  EXPECT_GT(r.contour_error_position_mm, 0.01);  // a real kidney section: not degenerate
  EXPECT_LT(r.contour_error_position_mm, 10);
  // Noise-free contours of the same scene and target: the same number.
  const SceneConfig exact =
      load_scene("soft-tissue", {"stop.max_iterations=5", "sensing.noise_sigma=0", "sensing.jitter_sigma=0"});
  const EpisodeResult q = run_episode(SceneModel(exact), {.seed = 4, .record_trace = false});
  EXPECT_NEAR(q.contour_error_position_mm, r.contour_error_position_mm, 1e-9);
  // A law with redundant rows (anatomy-model-free-single-plane's phi3-5) is propagated through
  // them: another number than the six alone give at the same drawn target.
  const auto anatomy = [](const char* redundant) {
    const SceneConfig c = load_scene("anatomy-model-free-single-plane", {"stop.max_iterations=1", redundant});
    return run_episode(SceneModel(c), {.seed = 3, .record_trace = false}).contour_error_position_mm;
  };
  const double stacked = anatomy("servo.redundant_features=phi3,phi4,phi5"), six = anatomy("servo.redundant_features=");
  ASSERT_TRUE(std::isfinite(stacked) && std::isfinite(six));
  EXPECT_GT(std::abs(stacked / six - 1), 0.01);
}

struct FailureCase {
  std::string scene;
  std::vector<std::string> overrides;
  EpisodeStatus expected;
};

// Names the case by its status in test listings.
void PrintTo(const FailureCase& c, std::ostream* out) { *out << status_name(c.expected); }

class EpisodeFailure : public ::testing::TestWithParam<FailureCase> {};

TEST_P(EpisodeFailure, EndsWithItsStatusAndTheProbeAtRest) {
  const FailureCase& c = GetParam();
  const EpisodeResult r = run_scene(c.scene, c.overrides);
  EXPECT_EQ(status_name(r.status), std::string(status_name(c.expected))) << r.reason;
  EXPECT_FALSE(r.reason.empty());
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.pose_recovered);
  EXPECT_EQ(r.outcome, Outcome::failed);
  EXPECT_EQ(outcome_label(r), status_name(c.expected));
}

INSTANTIATE_TEST_SUITE_P(
    Triggers, EpisodeFailure,
    ::testing::Values(
        // Driven out of plane at constant velocity until the plane leaves the object.
        FailureCase{"asymmetric", {"start.mode=velocity", "start.velocity=[0,0,0.02,0,0,0]", "start.iterations=200"},
                    EpisodeStatus::target_lost},
        // A narrow field of view (the section spans x in [-17, 15] mm): a lateral start leaves it.
        FailureCase{"asymmetric", {"probe.width=0.04", "start.offset=[0.008,0,0,0,0,0]"}, EpisodeStatus::out_of_view},
        // All six features on a sphere: its circular section has no orientation (I2 = 0).
        FailureCase{"asymmetric", {"object.mesh=\"../meshes/sphere.stl\""}, EpisodeStatus::undefined_feature},
        // A threshold no matrix passes.
        FailureCase{"asymmetric", {"servo.singular_threshold=1.0"}, EpisodeStatus::singular_interaction},
        // A gain past the discrete-time stability bound (lambda T > 2) makes the error grow.
        FailureCase{"asymmetric", {"servo.gain=10", "servo.rate_hz=2.5", "arm.mode=kinematic", "stop.divergence_factor=3",
                                   "start.offset=[0.0005,0,0,0,0,0]"},
                    EpisodeStatus::diverged},
        // Spinning about the depth axis winds a wrist joint into its limit.
        FailureCase{"asymmetric", {"start.mode=velocity", "start.velocity=[0,0,0,0,1.5,0]", "start.iterations=400",
                                   "stop.allow_split=true"},
                    EpisodeStatus::joint_limit},
        // A target out of the arm's reach.
        FailureCase{"asymmetric", {"target_pose=[1.5,0,0,0,0,0]"}, EpisodeStatus::unreachable}),
    [](const ::testing::TestParamInfo<FailureCase>& info) { return std::string(status_name(info.param.expected)); });

// A moving object: the probe follows a target fixed in the organ; the trace carries the organ's
// pose; a still probe sees the motion's full size; the compensated law tracks better than the
// paper's law on the same seed; the same seed gives the same episode.
EpisodeResult breathing_episode(const std::vector<std::string>& overrides, std::uint64_t seed = 1) {
  std::vector<std::string> o = {"stop.tracking_after_s=6", "stop.tracking_duration_s=8",
                                "object.motion.period_jitter=0", "object.motion.amplitude_jitter=0"};
  o.insert(o.end(), overrides.begin(), overrides.end());
  const SceneModel model(load_scene("breathing", o));
  return run_episode(model, {.seed = seed, .record_trace = true});
}

TEST(EpisodeMotion, CompensatedLawTracksBetterThanThePapersLaw) {
  const EpisodeResult plain = breathing_episode({});
  const EpisodeResult compensated = breathing_episode({"servo.compensation.mode=fourier"});
  ASSERT_EQ(plain.status, EpisodeStatus::tracked) << plain.reason;
  ASSERT_EQ(compensated.status, EpisodeStatus::tracked) << compensated.reason;
  EXPECT_EQ(plain.outcome, Outcome::tracked);
  EXPECT_EQ(plain.tracking.samples, 8 * 25);
  // The still probe's error is the motion's own: the same for both laws, and larger than either.
  EXPECT_EQ(plain.tracking.still_rms_mm, compensated.tracking.still_rms_mm);
  EXPECT_GT(plain.tracking.still_rms_mm, 3.0);
  EXPECT_LT(plain.tracking.rms_mm, plain.tracking.still_rms_mm);
  EXPECT_LT(compensated.tracking.rms_mm, 0.5 * plain.tracking.rms_mm);
  EXPECT_LT(compensated.tracking.feature_rms, plain.tracking.feature_rms);
  // The organ's pose is in the trace and moves by about the amplitude along object z.
  double lo = 1e9, hi = -1e9;
  for (const TraceRow& r : plain.trace) lo = std::min(lo, r.object_pose[2]), hi = std::max(hi, r.object_pose[2]);
  EXPECT_GT(hi - lo, 0.010);
}

TEST(EpisodeMotion, ModelFreeTracksAfterABreathHoldWithTheLearnedEstimateKept) {
  // The paper's estimator fits the organ's motion into its curves and loses the organ; learning
  // during a breath-hold and keeping that estimate (L(s*) of the learned curves) with the
  // feedforward tracks 12 mm / 4 s breathing to within a millimetre.
  auto episode = [](const std::vector<std::string>& extra) {
    std::vector<std::string> o = {"object.motion.period_jitter=0", "object.motion.amplitude_jitter=0",
                                  "object.motion.rotation_deg=0", "stop.tracking_after_s=8",
                                  "stop.tracking_duration_s=8"};
    o.insert(o.end(), extra.begin(), extra.end());
    return run_episode(SceneModel(load_scene("breathing-model-free", o)), {.seed = 1});
  };
  const EpisodeResult paper = episode({});
  const EpisodeResult robust = episode({"object.motion.hold_s=4", "estimator.recursive=false",
                                        "servo.interaction=desired", "servo.compensation.mode=fourier",
                                        "servo.gain=0.7"});
  EXPECT_NE(paper.status, EpisodeStatus::tracked) << paper.reason;
  ASSERT_EQ(robust.status, EpisodeStatus::tracked) << robust.reason;
  EXPECT_GT(robust.tracking.still_rms_mm, 3.0);
  EXPECT_LT(robust.tracking.rms_mm, 1.0);
  EXPECT_LT(robust.tracking.rms_deg, 1.0);
}

TEST(EpisodeMotion, DeterministicPerSeedWithJitter) {
  const std::vector<std::string> jitter = {"object.motion.period_jitter=0.1", "object.motion.amplitude_jitter=0.1",
                                           "servo.compensation.mode=fourier"};
  const EpisodeResult a = breathing_episode(jitter, 5), b = breathing_episode(jitter, 5), c = breathing_episode(jitter, 6);
  EXPECT_EQ(a.tracking.rms_mm, b.tracking.rms_mm);
  EXPECT_EQ(a.position_error_mm, b.position_error_mm);
  EXPECT_NE(a.tracking.still_rms_mm, c.tracking.still_rms_mm);
}

TEST(EpisodeMotion, AStillSceneHasNoMotionColumnsOrTrackingStatus) {
  const SceneModel model(load_scene("asymmetric"));
  const EpisodeResult r = run_episode(model, {.seed = 1, .record_trace = false});
  EXPECT_FALSE(r.object_moving);
  EXPECT_EQ(r.status, EpisodeStatus::converged);
  EXPECT_EQ(r.tracking.samples, 0);
}

}  // namespace
TEST(EpisodeTarget, EpisodesDrawTheirTargetFromTheirSeedAndSayWhenThereIsNone) {
  const SceneConfig config = load_scene("asymmetric", {"target_pose=\"auto\"", "arm.mode=kinematic"});
  ASSERT_TRUE(config.target_rule);
  const SceneModel model(config);
  const EpisodeResult a = run_episode(model, {.seed = 3, .record_trace = false});
  const EpisodeResult b = run_episode(model, {.seed = 3, .record_trace = false});
  const EpisodeResult c = run_episode(model, {.seed = 4, .record_trace = false});
  EXPECT_TRUE(a.target_drawn);
  EXPECT_TRUE(a.target.isApprox(b.target, 0));
  EXPECT_FALSE(a.target.isApprox(c.target, 1e-6));
  EXPECT_EQ(a.iterations, b.iterations);
  // The saved scene holds the drawn target, and the rule beside it.
  const nlohmann::json summary = summary_json(a, config);
  EXPECT_TRUE(summary["target_drawn"].get<bool>());
  EXPECT_TRUE(summary["config"]["target_pose"].is_array());
  EXPECT_DOUBLE_EQ(summary["target_rule"]["tilt_deg"].get<double>(), 20);
  const SceneConfig reloaded = scene_from_json(summary["config"], "summary.json", "/");
  EXPECT_FALSE(reloaded.target_rule);
  EXPECT_TRUE(reloaded.target.isApprox(a.target, 1e-12));

  const SceneModel none(load_scene("asymmetric", {"target_pose=\"auto\"", "target.min_area_cm2=500", "target.attempts=20"}));
  const EpisodeResult r = run_episode(none, {.seed = 1});
  EXPECT_EQ(r.status, EpisodeStatus::no_target);
  EXPECT_EQ(r.outcome, Outcome::failed);
  EXPECT_NE(r.reason.find("500"), std::string::npos) << r.reason;
}

}  // namespace usvs::bench
