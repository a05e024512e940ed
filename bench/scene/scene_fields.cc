#include "bench/scene/scene_fields.h"

#include <cmath>
#include <numbers>
#include <type_traits>

namespace usvs::bench {
namespace {


using Scene = SceneConfig;
using Rule = InactiveRule<SceneConfig>;

const Rule kVelocityStart{
    "start.mode is \"velocity\": the start is a move-away at start.velocity for start.iterations images",
    [](const Scene& c) { return c.start_mode == StartMode::velocity; }};
const Rule kOffsetStart{"start.mode is \"offset\": the start is a jump to start.offset",
                        [](const Scene& c) { return c.start_mode == StartMode::offset; }};
const Rule kModelBased{"servo.normals is \"mesh\": only the model-free estimator (servo.normals = \"estimated\") reads it",
                       [](const Scene& c) { return c.normals == NormalSource::mesh; }};
const Rule kNotCurves{"servo.normals is \"mesh\" or estimator.method is \"surface_patch\": only the curve estimator (section IV) reads it",
                      [](const Scene& c) { return c.normals == NormalSource::mesh || c.estimator_method != EstimatorMethod::curves; }};
const Rule kNotPatch{"servo.normals is \"mesh\" or estimator.method is \"curves\": only the surface-patch estimator reads it",
                     [](const Scene& c) { return c.normals == NormalSource::mesh || c.estimator_method != EstimatorMethod::surface_patch; }};
const Rule kFixedTarget{"target_pose is a fixed pose: the rule applies with target_pose = \"auto\"",
                        [](const Scene& c) { return !c.target_rule.has_value(); }};
const Rule kStill{"object.motion is absent: a still object's episode stops when the features converge",
                  [](const Scene& c) { return !c.motion.moving(); }};
const Rule kExactContour{"sensing.contour is \"exact\": only polar sensing reads it",
                         [](const Scene& c) { return c.contour == ContourSensing::exact; }};
const Rule kGeometry{"sensing.source is \"geometry\": only B-mode sensing (sensing.source = \"bmode\") reads it",
                     [](const Scene& c) { return c.sensing_source == SensingSource::geometry; }};
const Rule kBmodeNoise{"sensing.source is \"bmode\": the snake's contours replace the noise model",
                       [](const Scene& c) { return c.sensing_source == SensingSource::bmode; }};

const Rule kMomentLaw{"servo.law is \"moments\": only the intensity-based law (servo.law = \"intensity\") reads it",
                      [](const Scene& c) { return c.law_features == LawFeatures::moments; }};

const Rule kIntensityLaw{"servo.law is \"intensity\": the law reads the image's grey levels, no contour or normal",
                         [](const Scene& c) { return c.law_features == LawFeatures::intensity; }};

const Rule kIntensityStep{"servo.law is \"intensity\": its step test is servo.intensity.settled_step_mm",
                          [](const Scene& c) { return c.law_features == LawFeatures::intensity; }};

const Rule kOneInteraction{"servo.intensity.wide_parallel_offset_mm is 0 (or servo.law is \"moments\"): one L(I*), "
                           "no hand-over",
                           [](const Scene& c) {
                             return c.law_features == LawFeatures::moments || c.intensity.wide_parallel_offset == 0;
                           }};

constexpr double kDegreesPerRadian = 180 / std::numbers::pi;

std::vector<Field<Scene>> scene_fields() {
  using K = FieldKind;
  return {
      // object
      {.key = "object.mesh", .kind = K::custom, .doc = "the object's mesh file (STL, OBJ, PLY, OFF), relative to the "
                                                      "scene file or a bundled mesh's name; or object.organ"},
      {.key = "object.organ", .kind = K::custom, .doc = "a procedural shape instead of a file: {\"seed\": N, \"family\" (organ, bone, "
                                                       "vessel, lobed, limbed), \"size_mm\", \"irregularity\", \"faces\"} "
                                                       "(`usvs mesh organ`); null: none"},
      {.key = "object.mesh_scale", .kind = K::number, .doc = "factor from the file's units to metres (0.001 for mm)",
       .low = 0, .high = 1e6, .low_open = true, USVS_FIELD_MEMBER(Scene, mesh_scale)},
      {.key = "object.motion", .kind = K::custom, .doc = "the object moves: {\"model\": \"breathing\", \"drift\" or "
                                                        "\"trajectory\", ...} (bench/scene/object_motion.h); absent: still"},
      // arm
      {.key = "arm.mjcf", .kind = K::custom, .doc = "the arm's MJCF file (default the bundled arm.xml)"},
      {.key = "arm.mode", .kind = K::choice, .doc = "dynamic: MuJoCo joint dynamics under a joint controller; kinematic: "
                                                   "the joints follow the command exactly",
       .choices = {"dynamic", "kinematic"},
       .get_choice = [](const Scene& c) -> std::string { return c.arm.kinematic ? "kinematic" : "dynamic"; },
       .set_choice = [](Scene& c, const std::string& v) { c.arm.kinematic = v == "kinematic"; }},
      {.key = "arm.physics_rate_hz", .kind = K::number, .unit = "Hz", .doc = "physics steps per second (a multiple of servo.rate_hz)",
       .low = 50, .high = 20000, .get = [](const Scene& c) { return 1.0 / c.arm.physics_dt; },
       .set = [](Scene& c, double v) { c.arm.physics_dt = 1.0 / v; }},
      {.key = "arm.dls_damping", .kind = K::number, .doc = "damping of the probe Jacobian's damped least-squares inverse",
       .low = 0, .high = 1, USVS_FIELD_MEMBER(Scene, arm.dls_damping)},
      {.key = "arm.gravity", .kind = K::boolean, .doc = "gravity acts on the arm (dynamic mode)", USVS_FIELD_MEMBER(Scene, arm.gravity)},
      // probe
      {.key = "probe.planes", .kind = K::custom,
       .doc = "image planes: single (the paper), biplane (and the plane turned 90 deg about the depth axis), triplane "
              "(and those at 60 and 120 deg), or a list of further planes' poses [tx ty tz rx ry rz] in the probe frame"},
      {.key = "probe.width", .kind = K::number, .unit = "m", .doc = "field of view, lateral (image x)",
       .low = 0.005, .high = 0.5, USVS_FIELD_MEMBER(Scene, probe.width)},
      {.key = "probe.depth", .kind = K::number, .unit = "m", .doc = "field of view, depth (image y)",
       .low = 0.005, .high = 0.5, USVS_FIELD_MEMBER(Scene, probe.depth)},
      {.key = "probe.pixel_size", .kind = K::number, .unit = "m", .doc = "image pixel (binary and B-mode images)",
       .low = 1e-5, .high = 5e-3, USVS_FIELD_MEMBER(Scene, probe.pixel_size)},
      {.key = "probe.frame_rate_hz", .kind = K::number, .unit = "Hz",
       .doc = "the probe's image rate, an upper bound of servo.rate_hz (0: no limit of its own)", .low = 0,
       .high = 100000, USVS_FIELD_MEMBER(Scene, probe_frame_rate_hz),
       .written = [](const Scene& c) { return c.probe_frame_rate_hz > 0; }},
      // servo
      {.key = "servo.features", .kind = K::custom,
       .doc = "the driving features: a comma-separated subset of xg, yg, alpha, sqrt_a, phi1, phi2 (with servo.orientation "
              "eccentricity_vector: xg, yg, ecc_cos, sqrt_a, ecc_sin, phi2), or \"all\" (default)"},
      {.key = "servo.gain", .kind = K::number, .unit = "1/s", .doc = "lambda of the law v = -lambda L^+ (s - s*) (eq. 55)",
       .low = 0, .high = 10, .low_open = true, USVS_FIELD_MEMBER(Scene, law.gain)},
      {.key = "servo.singular_threshold", .kind = K::number,
       .doc = "smallest admissible scaled singular value of L_hat (below: singular_interaction)", .low = 0, .high = 1,
       USVS_FIELD_MEMBER(Scene, law.singular_threshold)},
      {.key = "servo.max_translation_mm_s", .kind = K::number, .unit = "mm/s",
       .doc = "the probe holder's speed limit, translation (0: none, the paper's law); a command beyond it is scaled down whole",
       .low = 0, .high = 1e6,
       .get = [](const Scene& c) { return std::isfinite(c.law.max_translation_speed) ? 1e3 * c.law.max_translation_speed : 0.0; },
       .set = [](Scene& c, double v) {
         if (v > 0) c.law.max_translation_speed = 1e-3 * v;
       }},
      {.key = "servo.max_rotation_deg_s", .kind = K::number, .unit = "deg/s",
       .doc = "the probe holder's speed limit, rotation (0: none)", .low = 0, .high = 1e6,
       .get = [](const Scene& c) {
         return std::isfinite(c.law.max_rotation_speed) ? c.law.max_rotation_speed * kDegreesPerRadian : 0.0;
       },
       .set = [](Scene& c, double v) {
         if (v > 0) c.law.max_rotation_speed = v * std::numbers::pi / 180;
       }},
      {.key = "servo.interaction", .kind = K::choice,
       .doc = "L_hat: current L(s), desired L(s*) or their mean (section V)", .choices = {"current", "desired", "mean"},
       .get_choice = [](const Scene& c) -> std::string { return servo::interaction_choice_name(c.interaction); },
       .set_choice = [](Scene& c, const std::string& v) { servo::parse_interaction_choice(v, c.interaction); }},
      {.key = "servo.law", .kind = K::choice,
       .doc = "what the law servos on: the six moment features (the paper's) or the B-mode image's grey levels "
              "(the intensity-based law of Nadeau & Krupa 2013; sensing.source bmode; on every plane of probe.planes, their rows stacked)",
       .choices = {"moments", "intensity"},
       .get_choice = [](const Scene& c) -> std::string {
         return c.law_features == LawFeatures::moments ? "moments" : "intensity";
       },
       .set_choice = [](Scene& c, const std::string& v) {
         c.law_features = v == "moments" ? LawFeatures::moments : LawFeatures::intensity;
       },
       .written = [](const Scene& c) { return c.law_features != LawFeatures::moments; }},
      {.key = "servo.intensity", .kind = K::section, .doc = "the intensity-based law's features and convergence"},
      {.key = "servo.intensity.blur_mm", .kind = K::number, .unit = "mm",
       .doc = "the images' Gaussian smoothing (standard deviation) before their grey levels are features", .low = 0,
       .high = 5, .get = [](const Scene& c) { return 1e3 * c.intensity.blur; },
       .set = [](Scene& c, double v) { c.intensity.blur = 1e-3 * v; }, .inactive = &kMomentLaw},
      {.key = "servo.intensity.stride", .kind = K::integer, .doc = "every N-th pixel in each direction is a feature",
       .low = 1, .high = 16, USVS_FIELD_MEMBER(Scene, intensity.stride), .inactive = &kMomentLaw},
      {.key = "servo.intensity.parallel_offset_mm", .kind = K::number, .unit = "mm",
       .doc = "the two parallel frames, at -d and +d along the plane's normal, whose difference is the gradient out of "
              "the plane",
       .low = 0.01, .high = 10, .get = [](const Scene& c) { return 1e3 * c.intensity.parallel_offset; },
       .set = [](Scene& c, double v) { c.intensity.parallel_offset = 1e-3 * v; }, .inactive = &kMomentLaw},
      {.key = "servo.intensity.settled_step_mm", .kind = K::number, .unit = "mm",
       .doc = "converged when the law's Gauss-Newton step L^+ (I - I*) (translation; rotation times the law's 20 mm "
              "rotation length), averaged over stop.settle_iterations images, is below this",
       .low = 0, .high = 100, .low_open = true, .get = [](const Scene& c) { return 1e3 * c.intensity.settled_step; },
       .set = [](Scene& c, double v) { c.intensity.settled_step = 1e-3 * v; }, .inactive = &kMomentLaw},
      {.key = "servo.intensity.wide_parallel_offset_mm", .kind = K::number, .unit = "mm",
       .doc = "wide to narrow: 0, or a parallel-frame offset above parallel_offset_mm whose L(I*) the law starts with "
              "(a wider basin), handing over to parallel_offset_mm's at wide_settled_step_mm",
       .low = 0, .high = 10, .get = [](const Scene& c) { return 1e3 * c.intensity.wide_parallel_offset; },
       .set = [](Scene& c, double v) { c.intensity.wide_parallel_offset = 1e-3 * v; }, .inactive = &kMomentLaw},
      {.key = "servo.intensity.wide_settled_step_mm", .kind = K::number, .unit = "mm",
       .doc = "the wide L(I*) hands over to the narrow one when its Gauss-Newton step, averaged over "
              "stop.settle_iterations images, is below this",
       .low = 0, .high = 100, .low_open = true, .get = [](const Scene& c) { return 1e3 * c.intensity.wide_settled_step; },
       .set = [](Scene& c, double v) { c.intensity.wide_settled_step = 1e-3 * v; }, .inactive = &kOneInteraction},
      {.key = "servo.shape_invariants", .kind = K::choice,
       .doc = "phi1, phi2: the paper's (eq. 50-51) or the bounded pair without a pole (servo/features.h)",
       .choices = {"paper", "bounded"},
       .get_choice = [](const Scene& c) -> std::string { return servo::shape_invariants_name(c.feature_set.invariants); },
       .set_choice = [](Scene& c, const std::string& v) { servo::parse_shape_invariants(v, c.feature_set.invariants); }},
      {.key = "servo.orientation", .kind = K::choice,
       .doc = "the second moments in slots 2 and 4: alpha and phi1 (angle, the paper's) or the eccentricity vector "
              "ecc_cos, ecc_sin = e (cos 2 alpha, sin 2 alpha), without alpha's pole at a circular section "
              "(servo/features.h); servo.features then names ecc_cos and ecc_sin",
       .choices = {"angle", "eccentricity_vector"},
       .get_choice = [](const Scene& c) -> std::string { return servo::orientation_name(c.feature_set.orientation); },
       .set_choice = [](Scene& c, const std::string& v) { servo::parse_orientation(v, c.feature_set.orientation); }},
      {.key = "servo.redundant_features", .kind = K::custom,
       .doc = "invariants stacked under the six for a least-squares law: a subset of phi3, phi4, phi5 (needs features \"all\")"},
      {.key = "servo.normals", .kind = K::choice,
       .doc = "the normals of L: the mesh's (model-based) or the online estimator's (model-free, section IV)",
       .choices = {"mesh", "estimated"},
       .get_choice = [](const Scene& c) -> std::string { return c.normals == NormalSource::mesh ? "mesh" : "estimated"; },
       .set_choice = [](Scene& c, const std::string& v) {
         c.normals = v == "mesh" ? NormalSource::mesh : NormalSource::estimated;
       },
       .inactive = &kIntensityLaw},
      {.key = "servo.rate_hz", .kind = K::number, .unit = "Hz", .doc = "servo images per second", .low = 1, .high = 1000,
       USVS_FIELD_MEMBER(Scene, servo_rate_hz)},
      {.key = "servo.full_slice_period", .kind = K::integer,
       .doc = "a full slice every N images; the face walk of the previous cut in between", .low = 1, .high = 1000000,
       USVS_FIELD_MEMBER(Scene, full_slice_period)},
      {.key = "servo.latency_frames", .kind = K::integer, .doc = "the command of image k reaches the arm after image k + N",
       .low = 0, .high = 1000, USVS_FIELD_MEMBER(Scene, latency_frames)},
      {.key = "servo.interaction_filter_frames", .kind = K::integer,
       .doc = "low-pass of L_hat over images, L_f <- L_f + (L - L_f) / (1 + N) (0: none, the paper's)", .low = 0,
       .high = 100000, USVS_FIELD_MEMBER(Scene, interaction_filter_frames), .inactive = &kIntensityLaw},
      {.key = "servo.registration", .kind = K::section,
       .doc = "model-based: the model placed with an error, drawn per episode (all zero: the exact model)"},
      {.key = "servo.registration.translation_mm", .kind = K::number, .unit = "mm",
       .doc = "the model's offset from the object, in a random direction", .low = 0, .high = 1000,
       .get = [](const Scene& c) { return 1e3 * c.registration.translation; },
       .set = [](Scene& c, double v) { c.registration.translation = 1e-3 * v; }},
      {.key = "servo.registration.rotation_deg", .kind = K::number, .unit = "deg",
       .doc = "its rotation about the mesh's centre, about a random axis", .low = 0, .high = 180,
       .get = [](const Scene& c) { return c.registration.rotation * kDegreesPerRadian; },
       .set = [](Scene& c, double v) { c.registration.rotation = v / kDegreesPerRadian; }},
      {.key = "servo.registration.scale", .kind = K::number, .unit = "",
       .doc = "its relative size error: the model is 1 + scale or 1 - scale times the object (random sign)",
       .low = 0, .high = 0.5, .get = [](const Scene& c) { return c.registration.scale; },
       .set = [](Scene& c, double v) { c.registration.scale = v; }},
      {.key = "servo.model_search", .kind = K::section,
       .doc = "model-based: before servoing, the law run on the model from poses around the start, then a planned "
              "move to the nearest that reaches the target's image (absent: none, the paper's)"},
      {.key = "servo.model_search.starts", .kind = K::integer, .doc = "virtual runs: from the start and from poses drawn around it",
       .low = 1, .high = 100000, .get = [](const Scene& c) { return double(c.model_search.starts); },
       .set = [](Scene& c, double v) { c.model_search.starts = static_cast<int>(v); }},
      {.key = "servo.model_search.translation_mm", .kind = K::number, .unit = "mm",
       .doc = "the radius of the ball the other starts' positions are drawn in", .low = 0, .high = 1000, .low_open = true,
       .get = [](const Scene& c) { return 1e3 * c.model_search.translation; },
       .set = [](Scene& c, double v) { c.model_search.translation = 1e-3 * v; }},
      {.key = "servo.model_search.rotation_deg", .kind = K::number, .unit = "deg",
       .doc = "the radius of the ball their rotations are drawn in", .low = 0, .high = 180, .low_open = true,
       .get = [](const Scene& c) { return c.model_search.rotation * kDegreesPerRadian; },
       .set = [](Scene& c, double v) { c.model_search.rotation = v / kDegreesPerRadian; }},
      {.key = "servo.model_search.iterations", .kind = K::integer, .doc = "each virtual run's images at most",
       .low = 1, .high = 1000000, .get = [](const Scene& c) { return double(c.model_search.iterations); },
       .set = [](Scene& c, double v) { c.model_search.iterations = static_cast<int>(v); }},
      {.key = "servo.model_search.approach_gain", .kind = K::number, .unit = "1/s",
       .doc = "the planned move's gain, v = gain log(X^-1 X_found) on the arm's kinematics, at most servo.rate_hz (each "
              "servo period steps gain / rate_hz of the way: 1 is a dead-beat step, above it overshoots)",
       .low = 0, .high = 1000, .low_open = true,
       .get = [](const Scene& c) { return c.model_search.approach_gain; },
       .set = [](Scene& c, double v) { c.model_search.approach_gain = v; },
       .high_of = [](const Scene& c) { return c.servo_rate_hz; }},
      {.key = "servo.compensation", .kind = K::section,
       .doc = "feed-forward of a moving object's periodic feature disturbance (servo/motion/motion_compensation.h)"},
      {.key = "servo.compensation.mode", .kind = K::choice, .doc = "fourier (the default when the block is given) or none",
       .choices = {"none", "fourier"},
       .get_choice = [](const Scene& c) -> std::string { return c.compensation ? "fourier" : "none"; },
       .set_choice = [](Scene& c, const std::string& v) { c.compensation = v == "fourier"; }},
      {.key = "servo.compensation.period_s", .kind = K::number, .unit = "s",
       .doc = "the disturbance's period, given (0: from period_source)", .low = 0, .high = 1000,
       USVS_FIELD_MEMBER(Scene, compensation_period_s)},
      {.key = "servo.compensation.period_source", .kind = K::choice,
       .doc = "with period_s 0: sensor, a respiratory sensor's mean period (object.motion's nominal one), or "
              "estimated from the feature disturbance itself (no sensor)",
       .choices = {"estimated", "sensor"},
       .get_choice = [](const Scene& c) -> std::string {
         return c.compensation_period_source == SceneConfig::PeriodSource::sensor ? "sensor" : "estimated";
       },
       .set_choice = [](Scene& c, const std::string& v) {
         c.compensation_period_source =
             v == "sensor" ? SceneConfig::PeriodSource::sensor : SceneConfig::PeriodSource::estimated;
       }},
      {.key = "servo.compensation.harmonics", .kind = K::integer, .doc = "Fourier harmonics of the disturbance model",
       .low = 0, .high = 50, USVS_FIELD_MEMBER(Scene, compensation_harmonics)},
      {.key = "servo.compensation.memory_s", .kind = K::number, .unit = "s",
       .doc = "RLS memory: forgetting beta = exp(-1 / (rate_hz memory_s))", .low = 0, .high = 1e6, .low_open = true,
       USVS_FIELD_MEMBER(Scene, compensation_memory_s)},
      // sensing
      {.key = "sensing.contour", .kind = K::choice,
       .doc = "exact: the cut's polygon; polar: points on rays from the previous contour's centre", .choices = {"exact", "polar"},
       .get_choice = [](const Scene& c) -> std::string { return c.contour == ContourSensing::exact ? "exact" : "polar"; },
       .set_choice = [](Scene& c, const std::string& v) {
         c.contour = v == "exact" ? ContourSensing::exact : ContourSensing::polar;
       }},
      {.key = "sensing.components", .kind = K::choice,
       .doc = "components in view the servo uses: one (the paper: a split is a failure), all (moments over every "
              "component), tracked (the nearest to the previous image's; sensing.contour exact or polar)",
       .choices = {"one", "all", "tracked"},
       .get_choice = [](const Scene& c) -> std::string {
         return c.components == SectionComponents::one ? "one" : c.components == SectionComponents::all ? "all" : "tracked";
       },
       .set_choice = [](Scene& c, const std::string& v) {
         c.components = v == "one" ? SectionComponents::one : v == "all" ? SectionComponents::all : SectionComponents::tracked;
       }},
      {.key = "sensing.split_check_period", .kind = K::integer,
       .doc = "look for another component entering the view every N images (1: every split at the image that shows "
              "it; each look costs about a full slice)", .low = 1, .high = 1000000,
       USVS_FIELD_MEMBER(Scene, split_check_period)},
      {.key = "sensing.partial_view", .kind = K::choice,
       .doc = "a section partly out of view: fail (out_of_view, the paper) or clip (servo on its part in view: "
              "exact or sampled contours clipped to the view's border, the model-free estimator learning from the "
              "samples in view; not B-mode)", .choices = {"fail", "clip"},
       .get_choice = [](const Scene& c) -> std::string { return c.clip_to_view ? "clip" : "fail"; },
       .set_choice = [](Scene& c, const std::string& v) { c.clip_to_view = v == "clip"; }},
      {.key = "sensing.polar_angles", .kind = K::integer, .doc = "rays of polar sensing", .low = 8, .high = 100000,
       USVS_FIELD_MEMBER(Scene, polar_angles), .inactive = &kExactContour},
      {.key = "sensing.smoothing_half_window", .kind = K::integer,
       .doc = "rays on each side of the polar contour's smoothing (at most polar_angles / 4; 0: none)", .low = 0,
       USVS_FIELD_MEMBER(Scene, smoothing_half_window),
       .high_of = [](const Scene& c) { return static_cast<double>(c.polar_angles / 4); }, .inactive = &kExactContour},
      {.key = "sensing.noise_sigma", .kind = K::number, .unit = "m", .doc = "white noise along the contour normal, per point",
       .low = 0, .high = 0.01, USVS_FIELD_MEMBER(Scene, noise.sigma), .inactive = &kBmodeNoise},
      {.key = "sensing.jitter_sigma", .kind = K::number, .unit = "m",
       .doc = "a per-ray offset correlated from image to image (AR(1))", .low = 0, .high = 0.01,
       USVS_FIELD_MEMBER(Scene, noise.jitter_sigma), .inactive = &kBmodeNoise},
      {.key = "sensing.jitter_correlation", .kind = K::number, .doc = "the jitter's correlation per image", .low = 0,
       .high = 0.999999, USVS_FIELD_MEMBER(Scene, noise.jitter_correlation), .inactive = &kBmodeNoise},
      {.key = "sensing.dropout", .kind = K::number, .doc = "probability that a point is missing, per point and image",
       .low = 0, .high = 0.5, USVS_FIELD_MEMBER(Scene, noise.dropout), .inactive = &kBmodeNoise},
      {.key = "sensing.desired_average_frames", .kind = K::integer, .doc = "s* is the mean of s over this many images at the target",
       .low = 1, .high = 100000, USVS_FIELD_MEMBER(Scene, desired_average_frames), .inactive = &kExactContour},
      {.key = "sensing.source", .kind = K::custom,
       .doc = "geometry: the true section (with the noise model); bmode: the polar snake on simulated B-mode images"},
      {.key = "sensing.bmode", .kind = K::section, .doc = "the B-mode image (rows sensing.bmode.* below)", .inactive = &kGeometry},
      {.key = "sensing.snake", .kind = K::section, .doc = "the polar snake (rows sensing.snake.* below)", .inactive = &kGeometry},
      // odometry
      {.key = "odometry", .kind = K::section, .doc = "the pose the robot reports is FK(q) * bias, a calibration error",
       .inactive = &kModelBased},
      {.key = "odometry.translation_bias", .kind = K::custom, .unit = "m", .doc = "three numbers (probe frame)",
       .inactive = &kModelBased},
      {.key = "odometry.rotation_bias", .kind = K::custom, .unit = "rad", .doc = "three numbers, theta u", .inactive = &kModelBased},
      // estimator
      {.key = "estimator", .kind = K::section, .doc = "the model-free normal estimator (section IV's curves, or the surface patch)", .inactive = &kModelBased},
      {.key = "estimator.method", .kind = K::choice,
       .doc = "curves: the paper's quadratic curve per polar angle (section IV, polar contours); surface_patch: a "
              "height-field fit over the surface points seen near each contour segment (any contour)",
       .choices = {"curves", "surface_patch"},
       .get_choice = [](const Scene& c) -> std::string {
         return c.estimator_method == EstimatorMethod::curves ? "curves" : "surface_patch";
       },
       .set_choice = [](Scene& c, const std::string& v) {
         c.estimator_method = v == "curves" ? EstimatorMethod::curves : EstimatorMethod::surface_patch;
       },
       .inactive = &kModelBased},
      {.key = "estimator.patch_radius_mm", .kind = K::number, .unit = "mm",
       .doc = "the neighbourhood of a normal's height-field fit", .low = 0.1, .high = 100,
       .get = [](const Scene& c) { return 1e3 * c.surface_patch.radius; },
       .set = [](Scene& c, double v) { c.surface_patch.radius = 1e-3 * v; }, .inactive = &kNotPatch},
      {.key = "estimator.point_spacing_mm", .kind = K::number, .unit = "mm",
       .doc = "one stored surface point per voxel of this size (a point whose voxel holds one is not stored)",
       .low = 0.001, .high = 10,
       .get = [](const Scene& c) { return 1e3 * c.surface_patch.spacing; },
       .set = [](Scene& c, double v) { c.surface_patch.spacing = 1e-3 * v; }, .inactive = &kNotPatch},
      {.key = "estimator.beta", .kind = K::number, .doc = "RLS forgetting factor (eq. 46-47)", .low = 0, .high = 1,
       .low_open = true, USVS_FIELD_MEMBER(Scene, estimator.rls.beta), .inactive = &kNotCurves},
      {.key = "estimator.f0", .kind = K::number, .doc = "initial covariance f0 I (0 < f0 <= 1 / beta0)", .low = 0,
       .high = 1e300, .low_open = true, USVS_FIELD_MEMBER(Scene, estimator.rls.f0), .inactive = &kNotCurves},
      {.key = "estimator.beta0", .kind = K::number, .doc = "the covariance's floor term (default 1 / (20 f0))", .low = 0,
       .high = 1e300, USVS_FIELD_MEMBER(Scene, estimator.rls.beta0),
       .fallback = [](const Scene& c) { return 1.0 / (20 * c.estimator.rls.f0); }, .inactive = &kNotCurves},
      {.key = "estimator.window", .kind = K::integer, .doc = "images of the move-away's batch fit (the initial estimate)",
       .low = 3, .high = 100000, USVS_FIELD_MEMBER(Scene, estimator.window), .inactive = &kNotCurves},
      {.key = "estimator.min_depth_step", .kind = K::number, .unit = "m",
       .doc = "a ray's fit takes a new point only once it moved this far out of plane (0: every point)", .low = 0,
       .high = 0.1, USVS_FIELD_MEMBER(Scene, estimator.min_depth_step), .inactive = &kNotCurves},
      {.key = "estimator.batch_prior", .kind = K::boolean,
       .doc = "the batch fit shrinks towards 0 with the recursive prior (the paper's has none: false)",
       USVS_FIELD_MEMBER(Scene, estimator.batch_prior), .inactive = &kNotCurves},
      {.key = "estimator.recursive", .kind = K::boolean,
       .doc = "false: keep what the move-away taught for the whole servo (the curves' fit, the surface points)",
       USVS_FIELD_MEMBER(Scene, estimator.recursive), .written = [](const Scene& c) { return !c.estimator.recursive; },
       .inactive = &kModelBased},
      // target
      {.key = "target_pose", .kind = K::custom,
       .doc = "the probe pose in the object frame (six numbers, m and theta u in rad), or \"auto\": drawn by the rule below"},
      {.key = "target", .kind = K::section, .doc = "the neutral target rule of target_pose = \"auto\" (bench/scene/target_rule.h)",
       .inactive = &kFixedTarget},
      {.key = "target.tilt_deg", .kind = K::number, .unit = "deg", .doc = "largest turn from the home orientation", .low = 0,
       .high = 90, USVS_FIELD_MEMBER(Scene, target_rule->tilt_deg), .inactive = &kFixedTarget},
      {.key = "target.offset_fraction", .kind = K::number,
       .doc = "the plane's point within this fraction of the mesh's half-extents around its centre", .low = 0, .high = 1,
       USVS_FIELD_MEMBER(Scene, target_rule->offset_fraction), .inactive = &kFixedTarget},
      {.key = "target.min_area_cm2", .kind = K::number, .unit = "cm^2", .doc = "smallest section area", .low = 0,
       .high = 1000, USVS_FIELD_MEMBER(Scene, target_rule->min_area_cm2), .inactive = &kFixedTarget},
      {.key = "target.attempts", .kind = K::integer, .doc = "draws before no_target", .low = 1, .high = 10000000,
       USVS_FIELD_MEMBER(Scene, target_rule->attempts), .inactive = &kFixedTarget},
      {.key = "target.also_in_view", .kind = K::choice,
       .doc = "single: the probe's plane shows the target section; biplane, triplane: so do that layout's other planes "
              "(the same targets for single- and multi-plane methods)",
       .choices = {"single", "biplane", "triplane"},
       .get_choice = [](const Scene& c) -> std::string { return c.target_rule->also_in_view; },
       .set_choice = [](Scene& c, const std::string& v) { c.target_rule->also_in_view = v; },
       .inactive = &kFixedTarget},
      // start
      {.key = "start.mode", .kind = K::choice, .doc = "offset: a jump to target * offset; velocity: a move-away at a constant twist",
       .choices = {"offset", "velocity"},
       .get_choice = [](const Scene& c) -> std::string { return start_mode_name(c.start_mode); },
       .set_choice = [](Scene& c, const std::string& v) {
         c.start_mode = v == "offset" ? StartMode::offset : StartMode::velocity;
       }},
      {.key = "start.offset", .kind = K::custom, .unit = "m, rad", .doc = "six numbers in the target probe frame (t, theta u)",
       .inactive = &kVelocityStart},
      {.key = "start.velocity", .kind = K::custom, .unit = "m/s, rad/s", .doc = "the move-away's body twist (six numbers)",
       .inactive = &kOffsetStart},
      {.key = "start.iterations", .kind = K::integer, .doc = "images of the move-away (the estimator's learning phase)",
       .low = 0, .high = 1000000, USVS_FIELD_MEMBER(Scene, start_iterations), .inactive = &kOffsetStart},
      // stop
      {.key = "stop.feature_tolerance", .kind = K::number,
       .doc = "converged when max_i |mean e_i| / scale_i is below it over settle_iterations images", .low = 0, .high = 1,
       .low_open = true, USVS_FIELD_MEMBER(Scene, feature_tolerance)},
      {.key = "stop.settled_step_mm", .kind = K::number, .unit = "mm",
       .doc = "also converged when the law's step v / lambda (L_hat^+ e: translation; rotation times servo's 20 mm "
              "rotation length), averaged over settle_iterations images, is below this: features that stop improving "
              "end the episode, judged by its pose (0: the feature tolerance alone, the paper)",
       .low = 0, .high = 100, .get = [](const Scene& c) { return 1e3 * c.settled_step; },
       .set = [](Scene& c, double v) { c.settled_step = 1e-3 * v; },
       .written = [](const Scene& c) { return c.settled_step > 0; }, .inactive = &kIntensityStep},
      {.key = "stop.settle_iterations", .kind = K::integer, .doc = "images the convergence test averages", .low = 1,
       .high = 100000, USVS_FIELD_MEMBER(Scene, settle_iterations)},
      {.key = "stop.max_iterations", .kind = K::integer, .doc = "servo images before max_iterations", .low = 1,
       .high = 10000000, USVS_FIELD_MEMBER(Scene, max_iterations)},
      {.key = "stop.divergence_factor", .kind = K::number, .doc = "diverged when |e| > factor max(|e_0|, 1e-3)", .low = 1,
       .high = 1e9, USVS_FIELD_MEMBER(Scene, divergence_factor)},
      {.key = "stop.allow_split", .kind = K::boolean,
       .doc = "true: as sensing.components = all (a split is not a failure)", USVS_FIELD_MEMBER(Scene, allow_split)},
      {.key = "stop.tracking_after_s", .kind = K::number, .unit = "s",
       .doc = "a moving object: the tracking metrics start after this much servoing", .low = 0, .high = 1e6,
       USVS_FIELD_MEMBER(Scene, tracking_after_s), .written = [](const Scene& c) { return c.motion.moving(); },
       .inactive = &kStill},
      {.key = "stop.tracking_duration_s", .kind = K::number, .unit = "s",
       .doc = "a moving object: servoed for tracking_after_s + this", .low = 0, .high = 1e6, .low_open = true,
       USVS_FIELD_MEMBER(Scene, tracking_duration_s), .written = [](const Scene& c) { return c.motion.moving(); },
       .inactive = &kStill},
      // success
      {.key = "success.position_mm", .kind = K::number, .unit = "mm", .doc = "a converged pose within this counts as recovered",
       .low = 0, .high = 1000, .low_open = true, USVS_FIELD_MEMBER(Scene, success_position_mm)},
      {.key = "success.rotation_deg", .kind = K::number, .unit = "deg", .doc = "and within this", .low = 0, .high = 180,
       .low_open = true, USVS_FIELD_MEMBER(Scene, success_rotation_deg)},
      {.key = "success.same_image_within", .kind = K::number, .unit = "",
       .doc = "a converged, observable pose outside those thresholds is imprecise when its true image differs "
              "from the target's by more than this many times stop.feature_tolerance, or to first order should "
              "differ by less; else ambiguous (another pose with the same image)",
       .low = 0, .high = 1e6, .low_open = true, USVS_FIELD_MEMBER(Scene, success_same_image_within)},
  };
}

}  // namespace

const Schema<SceneConfig>& scene_schema() {
  static const Schema<SceneConfig> schema(scene_fields());
  return schema;
}

std::string scene_field_reference() {
  const std::string header = "| field | type | default | range | unit | meaning |\n|---|---|---|---|---|---|\n";
  SceneConfig defaults;
  defaults.target_rule = TargetRule{};  // the rule's defaults
  return "# Scene fields\n\n"
         "Every field of a scene file (`scenes/*.json`), generated by `usvs fields` from the table the parser reads "
         "(bench/scene/scene_fields.cc), so it cannot drift. Units are SI unless the key names another. A field that "
         "cannot act in a scene says when; `usvs run --set` warns about it and a suite refuses it.\n\n"
         "A scene may build on another: `\"base\": \"anatomy\"` (a bundled scene's name, or a scene file relative to "
         "this one) takes that scene's fields and merges this file's over them, object by object; a value replaces, "
         "null puts a field back to its default, and `object.mesh` replaces the base's `object.organ` and "
         "`object.mesh_scale` (and the reverse). The base's name and description are not inherited; the files it "
         "names beside itself stay its own.\n\n" +
         header + scene_schema().reference(defaults) +
         "\n## B-mode sensing (`sensing.source` = \"bmode\")\n\n" + header +
         bmode_sensing_schema().reference(BmodeSensingSettings{}, "sensing.");
}

}  // namespace usvs::bench
