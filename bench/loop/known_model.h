// The known model of a model-based servo: where the robot believes the object is (its
// registration, with an error when servo.registration says), what the model shows at a pose, and
// the search on it before the image servo (servo.model_search).
//
// Registration.
// A model-based servo whose model is not exactly where the object is: the registration error
// (servo.registration). The paper's model-based L takes the normals of the known object at the
// contour (eq. 25-26 with exact normals); a real system knows the object only through a
// registration of its model (from CT, say) to the robot, with a residual error. Here the model is
// the mesh moved by a similarity drawn per episode, x_model = c + s R (x - c) + t (c the mesh's
// centre), and L is the model's: the L of the model's section by the image plane, while the
// features still come from the image of the true object. With no error the model's section is the
// true one, so the scene's own L is kept (servo.registration zero is the exact model).
//
// The search.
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
#include <random>
#include <vector>

#include "bench/scene/scene.h"
#include "servo/features.h"
#include "servo/measurement.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// x -> scale * R x + offset (object frame): the model's placement.
struct ModelPlacement {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double scale = 1;
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (rotation * x) + offset; }
};

// A direction uniform on the unit sphere: three normal draws, normalized (Muller 1959).
Eigen::Vector3d uniform_direction(std::mt19937_64& rng);

// The placement servo.registration describes for an episode: a translation of length
// `error.translation` and a rotation of angle `error.rotation` about `centre`, each in a
// direction drawn uniformly on the sphere, and a scale 1 + `error.scale` or 1 - `error.scale`
// (even odds), all from `seed`.
ModelPlacement draw_model_placement(const SceneConfig::RegistrationError& error, const Eigen::Vector3d& centre,
                                    std::uint64_t seed);

// The model's section by the image plane X_OS (the probe in the object frame) as the image would
// show it: the section of scale * R M + offset by that plane is `scale` times the mesh M's section
// by the plane X' = (R^T R_OS, R^T (t_OS - offset) / scale), its normals (in the plane's frame) the
// same; the contours outside the field of view dropped (sim::components_in_view), as from the
// true cut.
sim::PlaneSection model_section(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                                const Eigen::Isometry3d& X_OS, const sim::ProbeGeometry& probe);

// The servo's measurement with the model's L: `measured` (from the image) with its L and
// redundant L replaced by those of the model's section: of every model component in view with
// sensing.components = all, else, per component of the image's cut `image_cut`, the model's
// component whose centre is nearest it. Where the model shows nothing (its plane misses it in
// view) the model gives no L: zero, as a model-based system without a model section has none.
servo::SectionMeasurement with_model_interaction(const servo::SectionMeasurement& measured,
                                                 const sim::PlaneSection& model_cut,
                                                 const sim::PlaneSection& image_cut, const SceneConfig& config,
                                                 bool redundant);

// ---- The search on the model (servo.model_search). ----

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
