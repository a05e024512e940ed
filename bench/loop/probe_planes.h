// Multi-plane probes (probe.planes, issue 34): a probe whose transducer images several planes at
// once, as the X-plane and tri-plane modes of matrix-array probes do. Nadeau & Krupa ("Intensity-
// based ultrasound visual servoing: modeling and validation with 2-D and 3-D probes", IEEE T-RO
// 29(4), 2013) servo a probe on its three orthogonal planes, and Mebarki, Krupa & Chaumette (the
// paper, section VII) name several planes as the way to constrain the out-of-plane motion of a thin
// section. Here each plane k has its own pose X_SP in the probe frame, its own section (tracked as
// the probe's own, bench/loop/section_tracker.h), its own sensor (the scene's: the exact cut, polar
// samples with their own noise stream, or its own B-mode image and snake), features and L_k
// (eq. 25-26 in its frame: from the mesh normals where its contour lies, model-based, or from a
// normal estimator of its own, section IV run on the plane's contours at its odometry pose
// X_BS X_SP, model-free); a feature of plane k moves as s_dot = L_k V_k = L_k Ad(X_PS) V_S (servo/se3.h), so
// the rows of every plane, stacked, drive the probe's one twist by the least-squares law
// (servo::stacked_velocity_command).
//   single    the probe's own plane (the paper)
//   biplane   and the plane turned 90 degrees about the depth axis y: both contain the beam axis
//   triplane  and the planes turned 60 and 120 degrees about it
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/scene/plane_layout.h"
#include "bench/scene/scene.h"
#include "bench/loop/model_free_normals.h"
#include "bench/loop/known_model.h"
#include "bench/loop/section_tracker.h"
#include "bench/loop/sensing.h"
#include "bench/loop/servo_law.h"
#include "servo/control_law.h"
#include "servo/features.h"
#include "servo/measurement.h"

namespace usvs::bench {

// A plane beyond the probe's own, image after image.
struct ImagePlane {
  // `sensor`: the scene's sensing on this plane (make_sensor, seeded apart from the probe's own);
  // `set`: the scene's features (the target's mean takes alpha on the circle, the eccentricity
  // vector as it is).
  ImagePlane(const Eigen::Isometry3d& X_SP, std::unique_ptr<Sensor> sensor, const servo::FeatureSet& set);
  Eigen::Isometry3d X_SP;    // the plane in the probe frame
  servo::Matrix6d Ad_PS;     // its twist from the probe's: V_P = Ad_PS V_S
  SectionTracker tracker;
  std::unique_ptr<Sensor> sensor;  // the scene's sensing, on this plane (make_sensor)
  SensedTruth truth;               // its mesh normals (the model-based L), apart from the observation
  int target_components = 0;
  servo::SectionMeasurement measurement;  // at the current image (the scene's sensing, mesh normals)
  servo::FeatureMean desired_mean;        // s* over the target's images
  servo::FeatureVector s_desired = servo::FeatureVector::Zero();
  // The true section's features at the target and its L in the probe's twist (scoring only).
  servo::FeatureVector s_true_desired = servo::FeatureVector::Zero();
  servo::Matrix6d L_true_desired = servo::Matrix6d::Zero();
  servo::Matrix6d L_desired = servo::Matrix6d::Zero();
  servo::FeatureVector error = servo::FeatureVector::Zero();  // s - s*, the law's features
  // servo.compensation: the plane's own feed-forward (on the probe plane's period) and its error
  // term d_hat / lambda at the current image, added to `error` in the stacked law.
  std::optional<FeatureFeedforward> feedforward;
  servo::FeatureVector feedforward_term = servo::FeatureVector::Zero();
  // Model-free (servo.normals estimated): the plane's own estimate, fed its contours at its
  // odometry pose, and its target's contour, where its L(s*) is evaluated as the estimate refines.
  std::optional<ModelFreeNormals> model_free_normals;
  servo::PolarContour polar;  // the last image's contour (polar sensing)
};

// The seed of plane `index`'s sensor (2, 3, ...: its noise stream, snake and B-mode frames),
// apart from the probe's own plane's (the episode's seed).
std::uint64_t plane_sensor_seed(std::uint64_t episode_seed, int index);

// How a plane's L is taken: from the mesh normals (model-based), from its estimator (model-free:
// at the plane's odometry pose X_BP), or not at all (the target's and the move-away's images:
// features only).
struct PlaneNormals {
  enum class Source { mesh, estimated, none } source = Source::mesh;
  Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();  // estimated: the plane's odometry pose
  // mesh, servo.registration: the model's placement; L is then the model's section's by the plane
  // (with_model_interaction), the features still the image's.
  const ModelPlacement* model = nullptr;
};

// Images plane `index` (2, 3, ...: the probe's own is plane 1) at probe pose X_OS: its section, or
// why it cannot be servoed on (the reason names the plane). `tracked` as SectionTracker::cut.
// `normals` as PlaneNormals says.
std::optional<SectionFailure> observe_plane(ImagePlane& plane, int index, const sim::MeshSlicer& slicer,
                                            const Eigen::Isometry3d& X_OS, const SceneConfig& config, bool tracked,
                                            const PlaneNormals& normals = {});

// One plane's rows of the stacked law: its L_hat in the probe's twist (L_k Ad(X_PS)), its error
// and its s* (which weighs the rows).
struct PlaneRows {
  servo::Matrix6d L_hat_S;
  servo::FeatureVector error;
  servo::FeatureVector s_desired;
};

// The least-squares law over the driven rows of every plane (servo::stacked_velocity_command),
// each feature row weighted as normalized_feature_error weights it.
servo::ControlCommand stacked_plane_command(const servo::ControlLawParameters& law, const std::vector<PlaneRows>& planes);

// The probe's twist from every plane: the probe's own rows (L_hat of the scene's interaction
// choice from `L_current` and `L_desired`, error `error`, s* `s_desired`) and each plane's rows
// Ad-transformed, each feature row weighted as normalized_feature_error weights it.
servo::ControlCommand multi_plane_command(const SceneConfig& config, const servo::Matrix6d& L_current,
                                          const servo::Matrix6d& L_desired, const servo::FeatureVector& error,
                                          const servo::FeatureVector& s_desired, const std::vector<ImagePlane>& planes);

}  // namespace usvs::bench
