// A search on the known model for the target's pose, before the image servo (servo.model_search:
// a departure from the paper, off by default). The paper's servo is local: from far starts (a
// clinician's coarse placement, 16 mm / 20 degrees from the target) it ends where the moments
// have another minimum, or one of the probe's planes leaves the object and the section is lost
// (bench/suites/README.md, "Anatomy nobody tuned"). A model-based servo already assumes the
// object's model registered to the robot: its L takes the model's normals at the current image
// (eq. 25-26). The same model answers what any pose's image would show, so the robot can run the
// servo on it first, from the pose it is at and from poses drawn around it, without moving:
//   1. candidates X_k = X_0 exp(delta_k): delta_0 = 0, the others uniform in a ball of
//      servo.model_search.translation_mm and rotation_deg (seeded per episode);
//   2. from each, the scene's law on the model's images (every plane of the probe, every component
//      in view, clipped as the scene clips), X <- X exp(v h) with lambda h = kVirtualStep, until
//      every driven feature's normalized error is within kConvergedError (or the run fails: the
//      model's section is lost, a feature undefined, L singular, the image limit);
//   3. of the runs that reached the target's image, the end pose nearest the start
//      (|dt| / translation + |theta| / rotation), or none.
// The episode then moves the probe there by a planned motion (position-based, on the arm's
// kinematics) and starts the image servo, which corrects what the model's placement got wrong
// (servo.registration measures that). Coarse-to-fine in the manner of image-guided navigation
// with a registered pre-operative model followed by visual servoing for the last millimetres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "bench/loop/model_registration.h"
#include "bench/scene/scene.h"
#include "servo/features.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// One image plane of the probe as the search sees it: its pose in the probe frame and the
// target's features and L there (what the image servo drives to).
struct SearchPlane {
  Eigen::Isometry3d X_SP = Eigen::Isometry3d::Identity();
  servo::FeatureVector s_desired = servo::FeatureVector::Zero();
  servo::Matrix6d L_desired = servo::Matrix6d::Zero();
};

struct ModelSearchResult {
  std::optional<Eigen::Isometry3d> pose;  // X_OS the image servo should start from; none found
  int runs = 0;                           // virtual runs made
  int converged = 0;                      // of them, those that reached the target's image
};

// The virtual servo's step, lambda h: each virtual image moves a quarter of the way the law's
// linear model says is left, about nine times the servo's own lambda T (0.7 / s at 25 Hz: 0.028),
// so a run from a far start takes tens of images where the servo takes hundreds; small enough that
// the discrete iteration follows the continuous law's path (its basin), not a faster one of its
// own. The runs are the law of the image alone: the scene's interaction choice and speed limits,
// no filter of L, latency or feed-forward (scene.cc refuses those with the search).
constexpr double kVirtualStep = 0.25;
// Reached: every driven feature of every plane within this normalized error of the target's
// (servo::normalized_feature_error). Loose against stop.feature_tolerance: the search only has to
// bring the probe into the image servo's basin.
constexpr double kConvergedError = 2e-3;

// The search from X_OS_start (the robot's belief of the probe in the object frame) on the model
// `placement` of the mesh `slicer` slices, under `config`'s features, law and probe;
// `planes[0]` is the probe's own plane.
ModelSearchResult search_model(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                               const SceneConfig& config, const std::vector<SearchPlane>& planes,
                               const Eigen::Isometry3d& X_OS_start, std::uint64_t seed);

// One virtual run of the law on the model from X_OS: its end pose when it reached the target's
// image within `iterations` images (search_model's step 2).
std::optional<Eigen::Isometry3d> virtual_servo(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                                               const SceneConfig& config, const std::vector<SearchPlane>& planes,
                                               Eigen::Isometry3d X_OS, int iterations);

}  // namespace usvs::bench
