// A scene: the object, the arm, the probe, the servo law and the episode protocol, as read from
// scenes/NAME.json. SceneConfig is data only, with documented defaults; load_scene() validates
// every field (unknown keys are errors naming the field). SceneModel is the read-only world
// built from it once and shared by every episode and thread.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/scene/bmode_settings.h"
#include "bench/scene/object_motion.h"
#include "bench/scene/target_rule.h"
#include "servo/control_law.h"
#include "servo/estimation/normal_estimator.h"
#include "servo/estimation/surface_patch_estimator.h"
#include "servo/features.h"
#include "sim/arm/arm.h"
#include "sim/mesh/organ_shape.h"
#include "sim/mesh/shape_families.h"
#include "sim/imaging/contour_noise.h"
#include "sim/imaging/imager.h"
#include "sim/mesh/mesh.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// How the probe leaves the target before servoing (paper section VI).
enum class StartMode {
  offset,    // teleported (inverse kinematics) to target * offset
  velocity,  // driven by the arm at a constant body twist for `iterations` servo periods
};

// What the servo sees of the section.
enum class ContourSensing {
  exact,  // the exact polygon of the cut (every mesh face crossing)
  polar,  // points on `polar_angles` rays from the centre of gravity, with the sensing noise
};

// Which components of the section in the field of view the servo uses
// (sim/imaging/section_components.h).
enum class SectionComponents {
  one,      // the paper: more components than at the target is a failure (section_split)
  all,      // moments over every component in view: they add, and so does L's contour integral
  tracked,  // the components nearest the previous image's, the others masked out
};

// Where the interaction matrix's surface normals come from.
enum class NormalSource {
  mesh,       // exact: the normals of the mesh faces the contour lies on (model-based, A and B)
  estimated,  // model-free: the online estimator of section IV (C, D, E)
};

// The model-free estimator (estimator.method, bench/loop/model_free_normals.h).
enum class EstimatorMethod {
  curves,         // the paper's section IV: a quadratic curve per polar angle
  surface_patch,  // a height-field fit over the surface points seen near each contour segment
};

// What the law servos on (servo.law).
enum class LawFeatures {
  moments,    // the six moment features of the section (the paper's; SceneLaw)
  intensity,  // the B-mode image's grey levels (servo/intensity/intensity_law.h; sensing.source bmode)
};

// servo.intensity: the intensity-based law's image features and its convergence test.
struct IntensityLawSettings {
  double blur = 2e-3;             // the Gaussian smoothing's standard deviation [m]
  int stride = 2;                 // every stride-th pixel (each direction) is a feature
  double parallel_offset = 5e-4;  // the parallel frames at -d and +d along z, for gz [m]
  // Converged when the law's Gauss-Newton step (translation, and rotation times
  // servo.rotation_length), averaged over stop.settle_iterations images, is below this [m].
  double settled_step = 5e-5;
  // Wide to narrow: when > parallel_offset, the law starts with L(I*) from parallel frames this
  // far apart (a secant over the tissue's structure, valid over a wider offset than the tangent),
  // and hands over to parallel_offset's L(I*) when its step, averaged as for convergence, is
  // below wide_settled_step. 0: one L. Chosen on organ seeds 100-109 (bench/suites/README.md,
  // "Moments or intensities").
  double wide_parallel_offset = 2e-3;  // [m]
  double wide_settled_step = 5e-5;     // [m]
};

struct SceneConfig {
  std::string name;
  std::string source;            // the file it was read from
  std::string description;
  // Object
  std::string mesh_path;         // absolute after loading; empty for a procedural organ
  double mesh_scale = 1.0;       // file units -> metres
  // "object": {"organ": {"seed": N, ...}} instead of a mesh file: sim::make_organ_shape (a shape
  // nobody tuned on; a suite sweeps object.organ.seed to run over many).
  std::optional<std::uint64_t> organ_seed;
  sim::OrganShapeParameters organ;
  sim::ShapeFamily organ_family = sim::ShapeFamily::organ;  // object.organ.family (shape_families.h)
  // The object as messages name it: the mesh file, or "organ N".
  std::string object_name() const {
    return organ_seed ? sim::shape_family_name(organ_family) + " " + std::to_string(*organ_seed) : mesh_path;
  }
  // "object": {"motion": {...}}: the object moves (bench/scene/object_motion.h); absent: still.
  MotionConfig motion;
  // Arm
  std::string mjcf_path;
  sim::ArmConfig arm;            // physics_dt from physics_rate_hz, kinematic from mode
  // Probe
  sim::ProbeGeometry probe;
  // probe.planes: the image planes beyond the probe's own (z = 0 of the probe frame), as poses in
  // the probe frame; "biplane" adds the plane turned 90 degrees about the depth axis y (X-plane
  // imaging of a matrix-array probe), "triplane" those turned 60 and 120 degrees. Empty: "single",
  // the paper's probe. Each plane has its section, features and L (in its frame, Ad-transformed
  // to the probe's twist); the stacked rows drive one twist (bench/loop/probe_planes.h).
  std::string planes_layout = "single";  // single, biplane, triplane or custom (a list)
  std::vector<Eigen::Isometry3d> extra_planes;
  // The probe's image rate: servo.rate_hz may not exceed it. Absent: no limit of its own.
  double probe_frame_rate_hz = 0;
  // Servo
  servo::ControlLawParameters law;  // gain, features, singular threshold
  servo::InteractionChoice interaction = servo::InteractionChoice::current;
  LawFeatures law_features = LawFeatures::moments;
  IntensityLawSettings intensity;
  // servo.shape_invariants (phi1, phi2) and servo.orientation (alpha and phi1, or the eccentricity
  // vector): which functions of the moments the six slots hold (features.h).
  servo::FeatureSet feature_set;
  // servo.redundant_features: invariants stacked under the six (features.h), the least-squares law.
  servo::RedundantMask redundant;
  NormalSource normals = NormalSource::mesh;
  double servo_rate_hz = 25;     // images per second
  int full_slice_period = 25;    // a full (AABB-seeded) slice every N frames; tracked in between
  int latency_frames = 0;        // the command computed at image k is applied after image k + N
  // Low-pass of L_hat over images: L_f <- L_f + (L - L_f) / (1 + N). With estimated normals each
  // image's L carries that image's contour noise; without filtering, its occasional near-singular
  // draws command large velocities. 0: none (the paper's law).
  int interaction_filter_frames = 0;
  // servo.registration: how far the model-based servo's model is from where the object is (a
  // registration error), drawn per episode: a translation of this length and a rotation of this
  // angle about the mesh's centre, in random directions, and a scale 1 +- `scale`. All zero: the
  // exact model (the paper's assumption). bench/loop/known_model.h.
  struct RegistrationError {
    double translation = 0;  // m
    double rotation = 0;     // rad
    double scale = 0;        // relative
    bool active() const { return translation > 0 || rotation > 0 || scale > 0; }
  } registration;
  // servo.model_search: before the image servo, the law run on the known model from the start and
  // from poses drawn around it, and a planned move to the nearest pose whose image is the target's
  // (bench/loop/known_model.h). Absent: none (the paper's servo from wherever the probe starts).
  struct ModelSearch {
    bool active = false;
    int starts = 32;             // virtual runs: from the start pose and 31 drawn around it
    double translation = 0.02;   // m: the ball the other starts are drawn in
    double rotation = 0.4363323129985824;  // rad (25 deg)
    int iterations = 150;        // virtual images per run at most
    double approach_gain = 1.5;  // 1/s: the planned move, v = gain * log(X^-1 X_found)
  } model_search;
  // servo.compensation: feedforward of the periodic feature disturbance of a moving object
  // (servo/motion/motion_compensation.h).
  bool compensation = false;
  double compensation_period_s = 0;  // > 0: given; 0: from compensation_period_source
  // Where the period comes from when not given: a respiratory sensor's (a belt's mean breathing
  // period: object.motion's nominal one, without the cycles' jitter), or estimated from the
  // feature disturbance itself (servo/motion/period_estimator.h), which needs no sensor.
  enum class PeriodSource { estimated, sensor };
  PeriodSource compensation_period_source = PeriodSource::sensor;
  int compensation_harmonics = 2;
  double compensation_memory_s = 1;  // RLS forgetting beta = exp(-1 / (rate_hz * memory_s))
  // Sensing
  ContourSensing contour = ContourSensing::exact;
  int polar_angles = 360;
  int smoothing_half_window = 0;    // rays on each side of the contour smoothing (0: none)
  sim::ContourNoiseSettings noise;
  int desired_average_frames = 1;   // s* = mean of s over this many images at the target
  SectionComponents components = SectionComponents::one;
  // Another component entering the view is looked for every N images between full slices: 1
  // declares every split at the image that shows it; the look costs about a full slice
  // (bench/perf/sensing_benchmark.cc, BM_ImageSensing), which a CT-sized mesh may trade for a
  // split seen up to N - 1 images late.
  int split_check_period = 1;
  // sensing.partial_view: a section partly outside the field of view ends the episode
  // (out_of_view, the paper's protocol), or its part in view is servoed on ("clip": the moments of
  // the clipped region, whose edges on the image border do not move with the tissue; exact contours).
  bool clip_to_view = false;
  // sensing.source: the true section ("geometry") or the polar snake on simulated B-mode images
  // ("bmode", bench/loop/bmode_sensing.h; needs polar contours; the noise model is then unused).
  SensingSource sensing_source = SensingSource::geometry;
  BmodeSensingSettings bmode;
  // Odometry: the pose the robot reports is FK(q) * bias, a constant calibration error
  Eigen::Isometry3d odometry_bias = Eigen::Isometry3d::Identity();
  // Model-free estimator (section IV, or estimator.method surface_patch)
  EstimatorMethod estimator_method = EstimatorMethod::curves;
  servo::NormalEstimatorSettings estimator;
  servo::SurfacePatchSettings surface_patch;
  // Protocol
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();  // probe pose in the object frame
  // "target_pose": "auto": each episode draws its target by this rule from its seed (target_rule.h)
  // and `target` is unused.
  std::optional<TargetRule> target_rule;
  StartMode start_mode = StartMode::offset;
  Eigen::Isometry3d start_offset = Eigen::Isometry3d::Identity();  // in the target probe frame
  servo::Vector6d start_velocity = servo::Vector6d::Zero();        // body twist, m/s, rad/s
  int start_iterations = 100;
  // Stop
  // Converged when max_i |mean e_i| / scale_i < this, the mean over the last settle_iterations
  // images, with scale sqrt(a*) for xg, yg, sqrt_a, 1 rad for alpha, max(|phi*|, 1) for phi1, phi2.
  double feature_tolerance = 1e-4;
  int settle_iterations = 10;
  // stop.settled_step_mm: also converged when the moment law's step v / lambda (the Gauss-Newton
  // step L_hat^+ e; rotations times law.rotation_length), averaged over settle_iterations images, is
  // below this [m]: a servo whose features stop improving ends there and is judged by its pose (a
  // least-squares fixed point of several planes' estimated rows, a noise floor above the feature
  // tolerance). 0: the feature tolerance alone (the paper).
  double settled_step = 0;
  int max_iterations = 2000;
  double divergence_factor = 20;     // diverged when |e| > factor * max(|e_0|, 1e-3)
  // A moving object: the episode servos for tracking_after_s + tracking_duration_s seconds (no
  // convergence stop; max_iterations still caps it); the tracking metrics are taken after
  // tracking_after_s of servoing (the initial convergence window).
  double tracking_after_s = 8;
  double tracking_duration_s = 24;
  bool allow_split = false;          // true: as sensing.components = all
  SectionComponents section_components() const {
    return allow_split && components == SectionComponents::one ? SectionComponents::all : components;
  }
  // Success: the pose counts as recovered within these
  double success_position_mm = 1.0;
  double success_rotation_deg = 1.0;
  // Where a converged, observable pose outside those is `imprecise` or `ambiguous`, in multiples of
  // feature_tolerance (episode_result.h).
  double success_same_image_within = 3.0;

  nlohmann::json to_json() const;  // the resolved configuration, for the summary
};

// Reads the scene file at `path` into one document. A file with "base" (a bundled scene's name,
// or a scene file path relative to this one: a '/' or a .json name) builds on that scene: the
// base's document, itself read this way, with this file's fields merged over it as an RFC 7386
// merge patch (objects merge key by key, any other value replaces, null removes a field, i.e.
// puts it back to its default). object.mesh and object.organ are alternatives: the one a file
// sets removes the other and the base's object.mesh_scale. The base's name and description are
// not inherited; its relative data files (object.mesh, arm.mjcf, object.motion.file,
// sensing.bmode.structures[].mesh) found beside the base are made absolute, others resolve as
// the building scene's own. Throws InputError naming the file and "base" for a missing base or
// a cycle.
nlohmann::json read_scene_file(const std::string& path);

// Resolves NAME (scenes/NAME.json in the source tree) or a file path, applies the --set
// overrides, validates. Relative paths inside a scene are relative to the scene file.
// `override_source` names the overrides in errors ("command line": as --set KEY).
SceneConfig load_scene(const std::string& name_or_file, const std::vector<std::string>& overrides = {},
                       const std::string& override_source = "command line");
SceneConfig scene_from_json(const nlohmann::json& root, const std::string& source,
                            const std::string& base_directory);
// Names of the bundled scenes.
// Why setting `key` (a dotted path, as in --set) cannot change an episode of `config`, or "" when
// it can act: e.g. start.offset in a scene that moves away at a velocity, odometry.* or
// estimator.* in a model-based scene, polar-sampling fields with exact contours. `usvs run`
// warns; a suite refuses such an override.
std::string inactive_setting(const SceneConfig& config, const std::string& key);

std::vector<std::string> bundled_scene_names();
std::string default_scene_name();
const char* start_mode_name(StartMode mode);

// The read-only world of a scene's object and arm: the mesh with its face tree, the slicer, the
// arm's MuJoCo model (with the object as its collision body) and the object's rest pose. Built
// once and shared, as std::shared_ptr<const SceneWorld>, by every episode and worker thread whose
// configuration has the same object and arm (key()); nothing in it is written after construction.
struct SceneWorld {
  explicit SceneWorld(const SceneConfig& config);
  SceneWorld(const SceneWorld&) = delete;
  SceneWorld& operator=(const SceneWorld&) = delete;
  // What a world is built from: the resolved "object" (without its motion, which is the
  // episode's) and "arm" sections. Two configurations with one key can share a world.
  static std::string key(const SceneConfig& config);

  sim::SlicingMesh mesh;
  sim::MeshSlicer slicer;
  sim::ArmModel arm;
  Eigen::Isometry3d X_WO;  // object frame in the world (at rest)
  // The other tissues of the scene's B-mode images (sensing.bmode.structures), in order: what
  // they show besides the object (never the servo's geometry).
  struct Structure {
    Structure(sim::TriangleMesh triangles, const std::string& name) : mesh(std::move(triangles), name), slicer(mesh) {}
    sim::SlicingMesh mesh;
    sim::MeshSlicer slicer;
  };
  std::vector<std::unique_ptr<const Structure>> structures;
  std::vector<const sim::MeshSlicer*> structure_slicers() const;
};

// A scene as an episode reads it: its configuration (servo, sensing, protocol) and its shared
// world. Copying one copies the configuration and shares the world.
struct SceneModel {
  // Builds the configuration's own world.
  explicit SceneModel(const SceneConfig& config);
  // Shares `world`, which must have been built from a configuration of the same SceneWorld::key.
  SceneModel(const SceneConfig& config, std::shared_ptr<const SceneWorld> world);
  SceneModel(const SceneModel& other) : SceneModel(other.config, other.world) {}
  SceneModel& operator=(const SceneModel&) = delete;

  SceneConfig config;
  std::shared_ptr<const SceneWorld> world;
  // The world's parts, by the names episodes use.
  const sim::SlicingMesh& mesh;
  const sim::MeshSlicer& slicer;
  const sim::ArmModel& arm;
  const Eigen::Isometry3d& X_WO;
};

}  // namespace usvs::bench
