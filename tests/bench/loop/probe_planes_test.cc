#include "bench/loop/probe_planes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bench/loop/episode.h"
#include "bench/loop/sensing.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

TEST(ProbePlanes, LayoutsShareTheDepthAxis) {
  EXPECT_TRUE(probe_plane_layout("single").empty());
  EXPECT_TRUE(probe_plane_layout("quadplane").empty());
  const auto bi = probe_plane_layout("biplane");
  ASSERT_EQ(bi.size(), 1u);
  EXPECT_LT((bi[0].linear().col(1) - Eigen::Vector3d::UnitY()).norm(), 1e-15);    // the beam axis shared
  EXPECT_NEAR(bi[0].linear().col(2).dot(Eigen::Vector3d::UnitZ()), 0, 1e-15);     // orthogonal planes
  const auto tri = probe_plane_layout("triplane");
  ASSERT_EQ(tri.size(), 2u);
  EXPECT_NEAR(std::acos(tri[0].linear().col(2).dot(Eigen::Vector3d::UnitZ())), std::numbers::pi / 3, 1e-12);
  EXPECT_NEAR(std::acos(tri[1].linear().col(2).dot(Eigen::Vector3d::UnitZ())), 2 * std::numbers::pi / 3, 1e-12);
}

// A further plane's rows, Ad-transformed into the probe's twist, predict how its features move when
// the probe moves: finite differences of the features of the plane's cut along a probe twist.
TEST(ProbePlanes, APlanesRowsInTheProbesTwistMatchFiniteDifferences) {
  const SceneModel model(load_scene("ellipsoid", {"probe.planes=triplane", "arm.mode=kinematic"}));
  const Eigen::Isometry3d X_OS = model.config.target;
  for (const Eigen::Isometry3d& X_SP : model.config.extra_planes) {
    ImagePlane plane(X_SP, std::make_unique<ExactContourSensor>(), servo::FeatureSet{});
    ASSERT_FALSE(observe_plane(plane, 2, model.slicer, X_OS, model.config, false).has_value());
    const servo::Matrix6d L = plane.measurement.L * plane.Ad_PS;
    const servo::FeatureVector s0 = plane.measurement.features.s;
    for (int axis = 0; axis < 6; ++axis) {
      servo::Vector6d v = servo::Vector6d::Zero();
      v[axis] = axis < 3 ? 1e-3 : 1e-2;  // 1 mm/s, 0.57 deg/s
      const double dt = 0.01;
      ImagePlane moved(X_SP, std::make_unique<ExactContourSensor>(), servo::FeatureSet{});
      ASSERT_FALSE(observe_plane(moved, 2, model.slicer, X_OS * servo::twist_exp(v, dt), model.config, false).has_value());
      const servo::FeatureVector finite = (moved.measurement.features.s - s0) / dt;
      const servo::FeatureVector predicted = L * v;
      for (int f = 0; f < servo::kFeatureCount; ++f) {
        if (!model.config.law.features[f]) continue;
        EXPECT_NEAR(finite[f], predicted[f], 0.02 * L.row(f).norm() * v.norm() + 1e-7)
            << "feature " << servo::kFeatureNames[f] << ", twist axis " << axis;
      }
    }
  }
}

// servo.registration on a further plane: its L is the misplaced model's section's by the plane, its
// features still the image's; with the model where the object is, the image's own L.
TEST(ProbePlanes, AFurtherPlanesLIsTheModelsWhereTheModelIsPlaced) {
  const SceneModel model(load_scene("ellipsoid", {"probe.planes=biplane", "arm.mode=kinematic"}));
  const SceneConfig& config = model.config;
  const Eigen::Isometry3d X_OS = config.target;
  const Eigen::Isometry3d& X_SP = config.extra_planes[0];
  ModelPlacement misplaced;
  misplaced.offset = Eigen::Vector3d(0.003, -0.002, 0.001);
  misplaced.scale = 1.05;
  const ModelPlacement exact;
  ImagePlane image(X_SP, std::make_unique<ExactContourSensor>(), config.feature_set),
      at_model(X_SP, std::make_unique<ExactContourSensor>(), config.feature_set),
      at_exact(X_SP, std::make_unique<ExactContourSensor>(), config.feature_set);
  ASSERT_FALSE(observe_plane(image, 2, model.slicer, X_OS, config, false).has_value());
  ASSERT_FALSE(observe_plane(at_model, 2, model.slicer, X_OS, config, false,
                             {PlaneNormals::Source::mesh, Eigen::Isometry3d::Identity(), &misplaced}).has_value());
  ASSERT_FALSE(observe_plane(at_exact, 2, model.slicer, X_OS, config, false,
                             {PlaneNormals::Source::mesh, Eigen::Isometry3d::Identity(), &exact}).has_value());
  EXPECT_EQ(at_model.measurement.features.s, image.measurement.features.s);
  const servo::SectionMeasurement expected =
      measure_exact_cut(model_section(model.slicer, misplaced, X_OS * X_SP, config.probe), config, false);
  EXPECT_TRUE(at_model.measurement.L.isApprox(expected.L, 1e-12));
  EXPECT_FALSE(at_model.measurement.L.isApprox(image.measurement.L, 1e-3));
  EXPECT_TRUE(at_exact.measurement.L.isApprox(image.measurement.L, 1e-12));
}

// The probe's own plane twice: the stacked least squares of duplicated rows is the plane's own law.
TEST(ProbePlanes, ACopyOfTheProbesPlaneLeavesItsLawUnchanged) {
  SceneConfig config = load_scene("asymmetric");
  const SceneModel model(config);
  const Eigen::Isometry3d X_OS = config.target * servo::pose_from_vector((servo::Vector6d() << 0.002, -0.001, 0.001, 0.03, -0.02, 0.04).finished());
  const servo::SectionMeasurement own = servo::measure_section(model.slicer.slice(X_OS).contours, config.feature_set);
  const servo::SectionMeasurement target = servo::measure_section(model.slicer.slice(config.target).contours, config.feature_set);
  std::vector<ImagePlane> planes;
  planes.emplace_back(Eigen::Isometry3d::Identity(), std::make_unique<ExactContourSensor>(), servo::FeatureSet{});
  ASSERT_FALSE(observe_plane(planes[0], 2, model.slicer, X_OS, config, false).has_value());
  planes[0].s_desired = target.features.s;
  planes[0].L_desired = target.L;
  const servo::FeatureVector error = servo::masked(servo::feature_error(own.features.s, target.features.s), config.law.features);
  planes[0].error = error;
  const servo::ControlCommand stacked = multi_plane_command(config, own.L, target.L, error, target.features.s, planes);
  const servo::ControlCommand single =
      servo::velocity_command(servo::choose_interaction(config.interaction, own.L, target.L), error, config.law);
  ASSERT_FALSE(stacked.singular);
  EXPECT_LT((stacked.velocity - single.velocity).norm(), 1e-9 * single.velocity.norm());
}

TEST(ProbePlanes, ATriplaneProbeConvergesExponentiallyAndRecoversThePose) {
  const SceneModel model(load_scene("ellipsoid", {"probe.planes=triplane", "arm.mode=kinematic"}));
  EpisodeResult r = run_episode(model, {.seed = 1, .record_trace = true});
  ASSERT_EQ(status_name(r.status), std::string("converged")) << r.reason;
  EXPECT_LT(r.position_error_mm, 0.05);
  EXPECT_LT(r.rotation_error_deg, 0.05);
  // The stacked error falls by about exp(-lambda t): within a factor 2 of it after one second.
  std::vector<double> norms;
  for (const TraceRow& row : r.trace) {
    if (row.phase != "servo") continue;
    double squared = row.error.squaredNorm();
    ASSERT_EQ(row.plane_errors.size(), 2u);
    for (const auto& e : row.plane_errors) squared += e.squaredNorm();
    norms.push_back(std::sqrt(squared));
  }
  ASSERT_GT(norms.size(), 30u);
  const double ratio = norms[25] / norms[0], expected = std::exp(-0.7 * 1.0);
  EXPECT_GT(ratio, 0.5 * expected);
  EXPECT_LT(ratio, 2 * expected);
}

// Each plane is sensed as the scene says, on its own: polar samples of its own cut (here with
// the scene's noise model, each plane its own stream), their L from the mesh normals where the
// plane's rays meet its section.
TEST(ProbePlanes, EachPlaneIsSensedAsTheSceneSaysWithItsOwnNoise) {
  const SceneConfig config = load_scene("ellipsoid", {"probe.planes=biplane", "arm.mode=kinematic", "sensing.contour=polar"});
  const SceneModel model(config);
  const Eigen::Isometry3d X_OS = config.target;
  ImagePlane exact(config.extra_planes[0], std::make_unique<ExactContourSensor>(), config.feature_set);
  ImagePlane polar(config.extra_planes[0], make_sensor(model, 3), config.feature_set);
  ASSERT_FALSE(observe_plane(exact, 2, model.slicer, X_OS, config, false).has_value());
  ASSERT_FALSE(observe_plane(polar, 2, model.slicer, X_OS, config, false).has_value());
  ASSERT_TRUE(polar.sensor->polar());
  const servo::FeatureVector ds = polar.measurement.features.s - exact.measurement.features.s;
  EXPECT_GT(ds.norm(), 0);  // the polygon of the rays, not the cut
  EXPECT_LT(std::abs(ds[servo::kSqrtA]), 0.01 * exact.measurement.features.s[servo::kSqrtA]);
  // (phi2's row is left out: this section is near the invariant's pole, where its row is ~1e4.)
  EXPECT_LT((polar.measurement.L - exact.measurement.L).topRows<5>().norm(), 0.05 * exact.measurement.L.topRows<5>().norm());

  const SceneConfig noisy = load_scene("ellipsoid", {"probe.planes=biplane", "arm.mode=kinematic", "sensing.contour=polar",
                                                     "sensing.noise_sigma=0.0003"});
  const SceneModel noisy_model(noisy);
  ImagePlane a(noisy.extra_planes[0], make_sensor(noisy_model, 3), noisy.feature_set),
      b(noisy.extra_planes[0], make_sensor(noisy_model, 4), noisy.feature_set);
  ASSERT_FALSE(observe_plane(a, 2, noisy_model.slicer, X_OS, noisy, false).has_value());
  ASSERT_FALSE(observe_plane(b, 2, noisy_model.slicer, X_OS, noisy, false).has_value());
  EXPECT_GT((a.measurement.features.s - b.measurement.features.s).norm(), 0);

  // The whole loop on both planes' polar contours converges to the pose.
  const EpisodeResult r = run_episode(model, {.seed = 1, .record_trace = false});
  ASSERT_EQ(status_name(r.status), std::string("converged")) << r.reason;
  EXPECT_LT(r.position_error_mm, 0.5);
  EXPECT_LT(r.rotation_error_deg, 0.5);
}

// Model-free: each plane's own estimator, fed the plane's contours at the plane's odometry pose
// X_BS X_SP (not the probe's). A second plane moved along the path the probe's own plane took
// sees the same images at the same plane poses, so it learns the same normals and the same L, to
// round-off; fed the probe's pose instead, it learns another.
TEST(ProbePlanes, EachPlanesEstimatorLearnsItsOwnNormals) {
  const SceneConfig config = load_scene("asymmetric-model-free", {"probe.planes=biplane", "arm.mode=kinematic"});
  const SceneModel model(config);
  servo::Vector6d away;
  away << 0.0005, -0.0005, 0.001, 0.01, -0.01, 0.005;  // the scene's move-away (m/s, rad/s), 2 s of it
  // The plane X_SP's estimated L after its plane poses X_OP_k = X* exp(k dt away), the probe at X_OP_k X_SP^-1.
  const auto learned_L = [&](const Eigen::Isometry3d& X_SP, bool feed_plane_pose) {
    ImagePlane plane(X_SP, make_sensor(model, 3), servo::FeatureSet{});
    plane.model_free_normals.emplace(config);
    Eigen::Isometry3d X_OP = config.target, X_OS = X_OP * X_SP.inverse();
    for (int k = 0; k < 50; ++k) {
      X_OS = X_OP * X_SP.inverse();
      const auto failure = observe_plane(plane, 2, model.slicer, X_OS, config, true, {PlaneNormals::Source::none});
      EXPECT_FALSE(failure.has_value()) << k << ": " << failure->reason;
      // The object frame as the base.
      plane.model_free_normals->learn(plane.polar, plane.tracker.section(), feed_plane_pose ? X_OP : X_OS);
      X_OP = X_OP * servo::twist_exp(away, 0.04);
    }
    plane.model_free_normals->finish_learning();
    const PlaneNormals estimated{PlaneNormals::Source::estimated, feed_plane_pose ? X_OS * X_SP : X_OS};
    EXPECT_FALSE(observe_plane(plane, 2, model.slicer, X_OS, config, true, estimated).has_value());
    return plane.measurement.L;
  };
  const servo::Matrix6d own = learned_L(Eigen::Isometry3d::Identity(), true);
  const servo::Matrix6d second = learned_L(config.extra_planes[0], true);
  const servo::Matrix6d misfed = learned_L(config.extra_planes[0], false);
  EXPECT_LT((second - own).norm(), 1e-6 * own.norm());
  EXPECT_GT((misfed - own).norm(), 0.1 * own.norm());
  // The whole model-free loop on both planes' estimated L converges to the pose (after a 2 s
  // move-away: over the scene's 4 s the second plane's section leaves the view).
  const SceneModel shorter(load_scene("asymmetric-model-free", {"probe.planes=biplane", "start.iterations=50"}));
  const EpisodeResult r = run_episode(shorter, {.seed = 1, .record_trace = false});
  ASSERT_EQ(status_name(r.status), std::string("converged")) << r.reason;
  EXPECT_LT(r.position_error_mm, 1.0);
  EXPECT_LT(r.rotation_error_deg, 1.0);
}

TEST(ProbePlanes, EveryPlanesFeedforwardTracksBreathingAlongTheOrgansLongAxis) {
  // The breathing kidney moving along its long axis, out of the transverse plane: a biplane probe
  // (its second plane along the axis, clipped to the view) follows it; the feed-forward, each
  // plane's own disturbance fit on the probe plane's period, brings the tracking error within a
  // millimetre and a degree, less than half the paper's law's.
  auto episode = [](const char* compensation) {
    const SceneModel model(load_scene("breathing", {"object.motion.direction=[1,0,0]", "probe.planes=biplane",
                                                    "sensing.partial_view=clip", "stop.tracking_after_s=6",
                                                    "stop.tracking_duration_s=8", "object.motion.period_jitter=0",
                                                    "object.motion.amplitude_jitter=0",
                                                    std::string("servo.compensation.mode=") + compensation}));
    return run_episode(model, {.seed = 1});
  };
  const EpisodeResult plain = episode("none"), compensated = episode("fourier");
  ASSERT_EQ(plain.status, EpisodeStatus::tracked) << plain.reason;
  ASSERT_EQ(compensated.status, EpisodeStatus::tracked) << compensated.reason;
  EXPECT_GT(compensated.tracking.still_rms_mm, 3.0);  // the motion's own size
  EXPECT_LT(compensated.tracking.rms_mm, 1.0);
  EXPECT_LT(compensated.tracking.rms_deg, 1.0);
  EXPECT_LT(compensated.tracking.rms_mm, 0.5 * plain.tracking.rms_mm);
  EXPECT_EQ(compensated.compensation_period_s, 4.0);  // the respiratory sensor's
}

TEST(ProbePlanes, AMultiPlaneProbeRefusesWhatOnlyOnePlaneHas) {
  EXPECT_NO_THROW(load_scene("asymmetric", {"probe.planes=biplane", "sensing.contour=polar"}));
  EXPECT_NO_THROW(load_scene("asymmetric-model-free", {"probe.planes=biplane"}));  // an estimator per plane
  try {
    load_scene("soft-tissue", {"probe.planes=biplane"});
    FAIL() << "accepted the probe plane's L filter with a biplane probe";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("servo.interaction_filter_frames"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_scene("anatomy-single-plane", {"probe.planes=biplane"}), InputError);  // redundant invariants
  EXPECT_THROW(load_scene("asymmetric", {"probe.planes=quadplane"}), InputError);
  EXPECT_THROW(load_scene("asymmetric", {"probe.planes=[[0,0,0,0,0]]"}), InputError);
  const SceneConfig custom = load_scene("asymmetric", {"probe.planes=[[0,0,0,0,1.5707963267948966,0]]"});
  ASSERT_EQ(custom.extra_planes.size(), 1u);
  EXPECT_EQ(custom.to_json()["probe"]["planes"].size(), 1u);
  EXPECT_EQ(load_scene("asymmetric", {"probe.planes=biplane"}).to_json()["probe"]["planes"], "biplane");
}

}  // namespace
}  // namespace usvs::bench
