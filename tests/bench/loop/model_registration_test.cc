#include "bench/loop/model_registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bench/loop/episode.h"
#include "bench/loop/episode_log.h"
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

}  // namespace
}  // namespace usvs::bench
