#include "bench/cli/target_search.h"
#include "bench/loop/episode.h"
#include "sim/mesh/mesh_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace usvs::bench {
namespace {

SceneModel soft_tissue(const std::vector<std::string>& overrides = {}) {
  return SceneModel(load_scene("soft-tissue", overrides));
}

TEST(TargetSearch, NoiseFreeSensingGivesZeroPoseNoise) {
  const SceneModel model = soft_tissue({"sensing.noise_sigma=0", "sensing.jitter_sigma=0", "sensing.dropout=0"});
  TargetCandidate c;
  ASSERT_TRUE(evaluate_target(model, model.config.target, 20, 1, c));
  // Identical images: only the rounding of their mean is left.
  EXPECT_LT(c.position_noise_mm, 1e-9);
  EXPECT_LT(c.rotation_noise_deg, 1e-9);
  EXPECT_GT(c.min_singular_value, 0.1);
  EXPECT_GT(c.sqrt_area_mm, 12.0);
}

TEST(TargetSearch, PoseNoiseScalesWithTheContourNoise) {
  // White contour noise only: the features, and through L^-1 the pose, are linear in it to
  // first order, so halving sigma halves the pose noise (within the sampling error of 300 images).
  const std::vector<std::string> white = {"sensing.jitter_sigma=0", "sensing.dropout=0"};
  auto with_sigma = [&](const char* sigma) {
    std::vector<std::string> o = white;
    o.push_back(std::string("sensing.noise_sigma=") + sigma);
    return soft_tissue(o);
  };
  const SceneModel coarse = with_sigma("0.0003"), fine = with_sigma("0.00015");
  TargetCandidate a, b;
  ASSERT_TRUE(evaluate_target(coarse, coarse.config.target, 300, 3, a));
  ASSERT_TRUE(evaluate_target(fine, fine.config.target, 300, 3, b));
  EXPECT_NEAR(a.position_noise_mm / b.position_noise_mm, 2.0, 0.3);
  EXPECT_NEAR(a.rotation_noise_deg / b.rotation_noise_deg, 2.0, 0.3);
}

TEST(TargetSearch, PlaneMissingTheObjectIsNotUsable) {
  const SceneModel model = soft_tissue();
  Eigen::Isometry3d far = model.config.target;
  far.translation() += far.linear() * Eigen::Vector3d(0, 0, 0.2);  // 20 cm along the plane normal
  TargetCandidate c;
  EXPECT_FALSE(evaluate_target(model, far, 20, 1, c));
}

TEST(TargetSearch, UsesTheScenesShapeInvariants) {
  // The same plane, images and noise draws: only phi1 and phi2 differ between the paper's pair
  // and the bounded one, and with them the feature noise and L, so the pose noise differs.
  const SceneModel paper = soft_tissue(), bounded = soft_tissue({"servo.shape_invariants=bounded"});
  TargetCandidate a, b;
  ASSERT_TRUE(evaluate_target(paper, paper.config.target, 50, 3, a));
  ASSERT_TRUE(evaluate_target(bounded, bounded.config.target, 50, 3, b));
  EXPECT_EQ(a.sqrt_area_mm, b.sqrt_area_mm);
  EXPECT_GT(std::abs(a.rotation_noise_deg / b.rotation_noise_deg - 1), 0.01)
      << a.rotation_noise_deg << " deg with either pair: the scene's invariants were not used";
}

TEST(TargetSearch, CandidatesAreRankedAndDeterministic) {
  const SceneModel model = soft_tissue();
  TargetSearchOptions options;
  options.candidates = 400;
  options.noise_images = 30;
  options.verify_episodes = 0;  // ranked by score alone
  const std::vector<TargetCandidate> a = search_targets(model, options), b = search_targets(model, options);
  ASSERT_GE(a.size(), 3u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(a[k].X_OS.isApprox(b[k].X_OS, 0)) << k;
    EXPECT_EQ(a[k].score, b[k].score) << k;
    if (k > 0) {
      EXPECT_LE(a[k - 1].score, a[k].score) << k;
    }
    EXPECT_GE(a[k].min_singular_value, options.min_singular_value);
    EXPECT_GE(a[k].sqrt_area_mm, 1e3 * options.min_sqrt_area);
    EXPECT_DOUBLE_EQ(a[k].score, std::max(a[k].position_noise_mm / options.position_bound_mm,
                                          a[k].rotation_noise_deg / options.rotation_bound_deg));
  }
}

}  // namespace
}  // namespace usvs::bench

namespace usvs::bench {
namespace {

// The best candidates run episodes of the scene; their measured recovery orders them, and is what
// usvs run at that target gives.
TEST(TargetSearch, TheBestAreVerifiedByEpisodesAndOrderedByRecovery) {
  const SceneModel model(load_scene("asymmetric", {"arm.mode=kinematic"}));
  TargetSearchOptions options;
  options.candidates = 300;
  options.noise_images = 5;
  options.verify_top = 4;
  options.verify_episodes = 3;
  options.threads = 2;
  const std::vector<TargetCandidate> found = search_targets(model, options);
  ASSERT_GE(found.size(), 5u);
  for (size_t k = 0; k < found.size(); ++k) {
    EXPECT_EQ(found[k].episodes, k < 4 ? 3 : 0) << k;
    EXPECT_LE(found[k].recovered, found[k].episodes);
    if (k > 0 && k < 4) {
      EXPECT_GE(found[k - 1].recovered, found[k].recovered) << k;
    }
  }
  SceneConfig at = model.config;
  at.target = found[0].X_OS;
  const SceneModel direct(at, model.world);
  int recovered = 0;
  for (std::uint64_t seed = 0; seed < 3; ++seed) recovered += run_episode(direct, {.seed = seed, .record_trace = false}).pose_recovered;
  EXPECT_EQ(found[0].recovered, recovered);
}

// Candidates are drawn around the mesh's centre: the kidney in millimetres, left 300 mm from its
// origin as a CT export would be, gets usable targets, and the best recovers.
TEST(TargetSearch, FindsTargetsOnAMeshFarFromItsOrigin) {
  sim::TriangleMesh kidney = sim::load_mesh(std::string(USVS_SOURCE_DIR) + "/meshes/kidney.stl");
  for (Eigen::Vector3d& v : kidney.vertices) v = 1e3 * v + Eigen::Vector3d(120, -80, 300);
  const std::string path = (std::filesystem::temp_directory_path() / "usvs_target_search_offset_kidney.stl").string();
  sim::save_mesh(kidney, path);
  const SceneModel model(load_scene("anatomy", {"arm.mode=kinematic", "object.organ=null",
                                                "object.mesh=\"" + path + "\"", "object.mesh_scale=0.001"}));
  TargetSearchOptions options;
  options.candidates = 600;
  options.noise_images = 3;
  options.verify_top = 1;
  options.verify_episodes = 2;
  const std::vector<TargetCandidate> found = search_targets(model, options);
  ASSERT_GE(found.size(), 3u);
  EXPECT_NEAR(found[0].X_OS.translation().z(), 0.3, 0.08);  // around the mesh, not its origin
  EXPECT_EQ(found[0].recovered, 2);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace usvs::bench
