#include "bench/loop/scene.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "bench/loop/bundled_data.h"
#include "bench/loop/json_fields.h"
#include "bench/loop/pose_text.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_simplify.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

std::string resolve(const std::string& path, const std::string& base) {
  if (path.empty()) return path;
  const fs::path p(path);
  return (p.is_absolute() ? p : fs::path(base) / p).lexically_normal().string();
}

// A data file a scene names (its mesh, its arm): as written when absolute; else relative to the
// scene file; else, when that does not exist, the bundled file of the same name (meshes/FILE,
// scenes/FILE), so that a scene copied out of the tree still finds kidney.stl and arm.xml. Errors
// name the scene file, the field and the path as written.
std::string resolve_data_file(const std::string& source, const std::string& field, const std::string& written,
                              const std::string& base, const std::string& bundled_directory, const char* kind) {
  if (written.empty()) throw InputError(source, field, "\"\"", std::string("a ") + kind + " file path");
  const std::string beside = resolve(written, base);
  if (fs::is_regular_file(beside)) return beside;
  const fs::path bundled = fs::path(bundled_directory) / fs::path(written).filename();
  if (!fs::path(written).is_absolute() && fs::is_regular_file(bundled)) return bundled.lexically_normal().string();
  throw InputError(source, field, "\"" + written + "\"",
                   std::string("an existing ") + kind + " file (not found at " + beside +
                       (fs::path(written).is_absolute() ? "" : " nor among the bundled files in " + bundled_directory) + ")");
}

// The object's triangles: the mesh file, or the procedural organ of its seed, scaled.
sim::TriangleMesh object_mesh(const SceneConfig& c) {
  if (!c.organ_seed) return sim::load_mesh(c.mesh_path, {.scale = c.mesh_scale});
  sim::TriangleMesh mesh = sim::make_organ_shape(*c.organ_seed, c.organ);
  for (Eigen::Vector3d& v : mesh.vertices) v *= c.mesh_scale;
  return mesh;
}

Eigen::Isometry3d pose_field(const JsonFields& f, const std::string& key, const std::vector<double>& fallback) {
  const std::vector<double> v = f.numbers(key, fallback, 6);
  return servo::pose_from_vector(Eigen::Map<const servo::Vector6d>(v.data()));
}

std::vector<double> as_vector(const Eigen::Isometry3d& X) {
  const servo::Vector6d v = servo::pose_to_vector(X);
  return {v.data(), v.data() + 6};
}

}  // namespace

std::string inactive_setting(const SceneConfig& c, const std::string& key) {
  auto under = [&](const std::string& prefix) { return key == prefix || key.rfind(prefix + ".", 0) == 0; };
  if (c.start_mode == StartMode::velocity && under("start.offset"))
    return "start.mode is \"velocity\": the start is a move-away at start.velocity for start.iterations images";
  if (c.start_mode == StartMode::offset && (under("start.velocity") || under("start.iterations")))
    return "start.mode is \"offset\": the start is a jump to start.offset";
  if (c.normals == NormalSource::mesh && (under("odometry") || under("estimator")))
    return "servo.normals is \"mesh\": only the model-free estimator (servo.normals = \"estimated\") reads it";
  if (!c.target_rule && under("target"))
    return "target_pose is a fixed pose: the rule applies with target_pose = \"auto\"";
  if (!c.motion.moving() && (under("stop.tracking_after_s") || under("stop.tracking_duration_s")))
    return "object.motion is absent: a still object's episode stops when the features converge";
  if (c.contour == ContourSensing::exact &&
      (under("sensing.polar_angles") || under("sensing.smoothing_half_window") || under("sensing.desired_average_frames")))
    return "sensing.contour is \"exact\": only polar sensing reads it";
  if (c.sensing_source == SensingSource::geometry && (under("sensing.bmode") || under("sensing.snake")))
    return "sensing.source is \"geometry\": only B-mode sensing (sensing.source = \"bmode\") reads it";
  if (c.sensing_source == SensingSource::bmode && (under("sensing.noise_sigma") || under("sensing.jitter_sigma") ||
                                                   under("sensing.jitter_correlation") || under("sensing.dropout")))
    return "sensing.source is \"bmode\": the snake's contours replace the noise model";
  return "";
}

std::vector<std::string> bundled_scene_names() { return json_names_in(bundled_scenes_directory()); }

std::string default_scene_name() { return "asymmetric-model-free"; }

const char* start_mode_name(StartMode mode) { return mode == StartMode::offset ? "offset" : "velocity"; }

SceneConfig scene_from_json(const nlohmann::json& root, const std::string& source, const std::string& base) {
  const JsonFields f(root, source);
  SceneConfig c;
  c.source = source;
  c.name = f.text("name", fs::path(source).stem().string());
  c.description = f.text("description", "");
  // A resolved configuration (summary.json's "config") names the file it came from.
  const std::string original = f.text("source", "");
  if (!original.empty()) c.source = original;

  const JsonFields object = f.object("object");
  // "organ": null (what usvs run --mesh sets) is no organ.
  const nlohmann::json* organ_value = object.value("organ");
  if (organ_value && !organ_value->is_null()) {
    if (const nlohmann::json* m = object.value("mesh"); m && !m->is_null())
      throw InputError(source, "object.mesh", m->dump(), "either object.mesh or object.organ, not both");
    const JsonFields organ = object.object("organ");
    c.organ_seed = static_cast<std::uint64_t>(organ.number("seed", 0, 0, 9007199254740992.0));
    if (static_cast<double>(*c.organ_seed) != organ.value("seed")->get<double>())
      throw InputError(source, "object.organ.seed", organ.value("seed")->dump(), "a whole number >= 0");
    c.organ.size_mm = organ.number("size_mm", c.organ.size_mm, 1, 2000);
    c.organ.irregularity = organ.number("irregularity", c.organ.irregularity, 0, 2);
    c.organ.target_faces = organ.integer("faces", c.organ.target_faces, 20, 2621440);
    organ.finish();
  } else {
    c.mesh_path = resolve_data_file(source, "object.mesh", object.text("mesh", ""), base, bundled_meshes_directory(), "mesh");
  }
  c.mesh_scale = object.number("mesh_scale", 1.0, 0, 1e6, /*low_open=*/true);
  if (const nlohmann::json* m = object.value("motion"); m && !m->is_null()) c.motion = parse_motion(object.object("motion"), base);
  object.finish();

  const JsonFields arm = f.object("arm");
  c.mjcf_path = resolve_data_file(source, "arm.mjcf", arm.text("mjcf", "arm.xml"), base, bundled_scenes_directory(), "MJCF");
  c.arm.kinematic = arm.choice("mode", "dynamic", {"dynamic", "kinematic"}) == "kinematic";
  c.arm.physics_dt = 1.0 / arm.number("physics_rate_hz", 500, 50, 20000);
  c.arm.dls_damping = arm.number("dls_damping", c.arm.dls_damping, 0, 1);
  c.arm.gravity = arm.boolean("gravity", true);
  arm.finish();

  const JsonFields probe = f.object("probe");
  c.probe.width = probe.number("width", c.probe.width, 0.005, 0.5);
  c.probe.depth = probe.number("depth", c.probe.depth, 0.005, 0.5);
  c.probe.pixel_size = probe.number("pixel_size", c.probe.pixel_size, 1e-5, 5e-3);
  c.probe_frame_rate_hz = probe.number("frame_rate_hz", 0, 0, 100000);
  probe.finish();

  const JsonFields law = f.object("servo");
  const std::string features = law.text("features", "all");
  std::string bad;
  if (!servo::parse_feature_mask(features, c.law.features, bad))
    throw InputError(source, law.field("features"), "'" + features + "'",
                     "a comma-separated subset of xg, yg, alpha, sqrt_a, phi1, phi2, or 'all'");
  c.law.gain = law.number("gain", 0.7, 0, 10, /*low_open=*/true);
  c.law.singular_threshold = law.number("singular_threshold", c.law.singular_threshold, 0, 1);
  // Speed limits of the probe holder (issue 13): absent or 0 = none (the paper's law).
  const double max_mm_s = law.number("max_translation_mm_s", 0, 0, 1e6);
  const double max_deg_s = law.number("max_rotation_deg_s", 0, 0, 1e6);
  if (max_mm_s > 0) c.law.max_translation_speed = 1e-3 * max_mm_s;
  if (max_deg_s > 0) c.law.max_rotation_speed = max_deg_s * std::numbers::pi / 180;
  servo::parse_interaction_choice(law.choice("interaction", "current", {"current", "desired", "mean"}), c.interaction);
  servo::parse_shape_invariants(law.choice("shape_invariants", "paper", {"paper", "bounded"}), c.shape_invariants);
  const std::string redundant = law.text("redundant_features", "");
  std::string bad_redundant;
  if (!servo::parse_redundant_mask(redundant, c.redundant, bad_redundant))
    throw InputError(source, law.field("redundant_features"), "'" + redundant + "'",
                     "a comma-separated list of phi3, phi4, phi5 (unknown '" + bad_redundant + "')");
  if (c.redundant.any() && c.law.features.count() != servo::kFeatureCount)
    throw InputError(source, law.field("redundant_features"), "'" + redundant + "'",
                     "none, or servo.features = \"all\": the redundant invariants stack under the six features");
  c.normals = law.choice("normals", "mesh", {"mesh", "estimated"}) == "mesh" ? NormalSource::mesh : NormalSource::estimated;
  c.servo_rate_hz = law.number("rate_hz", 25, 1, 1000);
  c.full_slice_period = law.integer("full_slice_period", c.full_slice_period, 1, 1000000);
  c.latency_frames = law.integer("latency_frames", c.latency_frames, 0, 1000);
  c.interaction_filter_frames = law.integer("interaction_filter_frames", 0, 0, 100000);
  if (law.has("compensation")) {
    const JsonFields comp = law.object("compensation");
    c.compensation = comp.choice("mode", "fourier", {"none", "fourier"}) == "fourier";
    c.compensation_period_s = comp.number("period_s", 0, 0, 1000);
    c.compensation_harmonics = comp.integer("harmonics", c.compensation_harmonics, 0, 50);
    c.compensation_memory_s = comp.number("memory_s", c.compensation_memory_s, 0, 1e6, /*low_open=*/true);
    comp.finish();
  }
  law.finish();
  if (c.probe_frame_rate_hz > 0 && c.servo_rate_hz > c.probe_frame_rate_hz)
    throw InputError(source, "servo.rate_hz", InputError::number(c.servo_rate_hz),
                     "at most probe.frame_rate_hz (" + InputError::number(c.probe_frame_rate_hz) + "): one image per servo period");
  if (c.compensation && c.compensation_period_s == 0 && c.motion.nominal_period() == 0)
    throw InputError(source, "servo.compensation.period_s", "0",
                     "a period > 0 s (0 takes the breathing period of object.motion, and there is none)");

  const JsonFields sensing = f.object("sensing");
  c.contour = sensing.choice("contour", "exact", {"exact", "polar"}) == "exact" ? ContourSensing::exact : ContourSensing::polar;
  c.polar_angles = sensing.integer("polar_angles", c.polar_angles, 8, 100000);
  c.smoothing_half_window = sensing.integer("smoothing_half_window", 0, 0, c.polar_angles / 4);
  c.noise.sigma = sensing.number("noise_sigma", 0, 0, 0.01);
  c.noise.jitter_sigma = sensing.number("jitter_sigma", 0, 0, 0.01);
  c.noise.jitter_correlation = sensing.number("jitter_correlation", c.noise.jitter_correlation, 0, 0.999999);
  c.noise.dropout = sensing.number("dropout", 0, 0, 0.5);
  c.desired_average_frames = sensing.integer("desired_average_frames", 1, 1, 100000);
  read_bmode_sensing(sensing, c.sensing_source, c.bmode, c.probe.pixel_size);
  sensing.finish();
  if (c.sensing_source == SensingSource::bmode && c.contour != ContourSensing::polar)
    throw InputError(source, "sensing.source", "\"bmode\"", "sensing.contour = \"polar\" (the snake gives polar contours)");
  if (c.noise.any() && c.contour != ContourSensing::polar)
    throw InputError(source, "sensing.contour", "\"exact\"", "\"polar\" when sensing noise is set (noise acts on polar samples)");

  const JsonFields odometry = f.object("odometry");
  const std::vector<double> tb = odometry.numbers("translation_bias", {0, 0, 0}, 3);
  const std::vector<double> rb = odometry.numbers("rotation_bias", {0, 0, 0}, 3);
  c.odometry_bias = servo::pose_from_vector((servo::Vector6d() << tb[0], tb[1], tb[2], rb[0], rb[1], rb[2]).finished());
  odometry.finish();

  const JsonFields estimator = f.object("estimator");
  c.estimator.rls.beta = estimator.number("beta", c.estimator.rls.beta, 0, 1, /*low_open=*/true);
  c.estimator.rls.f0 = estimator.number("f0", c.estimator.rls.f0, 0, 1e300, /*low_open=*/true);
  c.estimator.rls.beta0 = estimator.number("beta0", 1.0 / (20 * c.estimator.rls.f0), 0, 1e300);
  c.estimator.window = estimator.integer("window", c.estimator.window, 3, 100000);
  c.estimator.min_depth_step = estimator.number("min_depth_step", c.estimator.min_depth_step, 0, 0.1);
  c.estimator.batch_prior = estimator.boolean("batch_prior", c.estimator.batch_prior);
  c.estimator.recursive = estimator.boolean("recursive", c.estimator.recursive);
  estimator.finish();
  if (c.estimator.rls.beta0 > 1.0 / c.estimator.rls.f0)
    throw InputError(source, "estimator.f0", InputError::number(c.estimator.rls.f0), "0 < f0 <= 1/beta0 (paper section IV)");
  const double physics_rate = 1.0 / c.arm.physics_dt;
  const double substeps = physics_rate / c.servo_rate_hz;
  if (std::abs(substeps - std::round(substeps)) > 1e-9 || substeps < 1)
    throw InputError(source, "servo.rate_hz", InputError::number(c.servo_rate_hz),
                     "a rate that divides arm.physics_rate_hz (" + InputError::number(physics_rate) + ")");

  if (!f.has("target_pose"))
    throw InputError(source, "target_pose", "", "six numbers (the probe pose in the object frame) or \"auto\"");
  const nlohmann::json& target_value = *f.value("target_pose");
  if (target_value.is_string()) {
    if (target_value.get<std::string>() != "auto")
      throw InputError(source, "target_pose", target_value.dump(),
                       "six numbers (the probe pose in the object frame) or \"auto\" (drawn by the neutral rule)");
    const JsonFields rule = f.object("target");
    TargetRule r;
    r.tilt_deg = rule.number("tilt_deg", r.tilt_deg, 0, 90);
    r.offset_fraction = rule.number("offset_fraction", r.offset_fraction, 0, 1);
    r.min_area_cm2 = rule.number("min_area_cm2", r.min_area_cm2, 0, 1000);
    r.attempts = rule.integer("attempts", r.attempts, 1, 10000000);
    rule.finish();
    c.target_rule = r;
  } else {
    c.target = pose_field(f, "target_pose", {0, 0, 0, 0, 0, 0});
    if (f.has("target"))
      throw InputError(source, "target", f.value("target")->dump(),
                       "no \"target\" rule with a numeric target_pose (set \"target_pose\": \"auto\" to draw targets)");
  }

  const JsonFields start = f.object("start");
  c.start_mode = start.choice("mode", "offset", {"offset", "velocity"}) == "offset" ? StartMode::offset : StartMode::velocity;
  c.start_offset = pose_field(start, "offset", {0, 0, 0, 0, 0, 0});
  const std::vector<double> v = start.numbers("velocity", {0, 0, 0, 0, 0, 0}, 6);
  c.start_velocity = Eigen::Map<const servo::Vector6d>(v.data());
  c.start_iterations = start.integer("iterations", c.start_iterations, 0, 1000000);
  start.finish();
  if (c.normals == NormalSource::estimated) {
    if (c.contour != ContourSensing::polar)
      throw InputError(source, "servo.normals", "\"estimated\"", "sensing.contour = \"polar\" (the estimator follows polar samples)");
    if (c.start_mode != StartMode::velocity || c.start_iterations < 3)
      throw InputError(source, "start.mode", start_mode_name(c.start_mode),
                       "\"velocity\" with iterations >= 3 for servo.normals = \"estimated\" (the move-away is the learning phase)");
  }

  const JsonFields stop = f.object("stop");
  c.feature_tolerance = stop.number("feature_tolerance", c.feature_tolerance, 0, 1, /*low_open=*/true);
  c.settle_iterations = stop.integer("settle_iterations", c.settle_iterations, 1, 100000);
  c.max_iterations = stop.integer("max_iterations", c.max_iterations, 1, 10000000);
  c.divergence_factor = stop.number("divergence_factor", c.divergence_factor, 1, 1e9);
  c.allow_split = stop.boolean("allow_split", c.allow_split);
  c.tracking_after_s = stop.number("tracking_after_s", c.tracking_after_s, 0, 1e6);
  c.tracking_duration_s = stop.number("tracking_duration_s", c.tracking_duration_s, 0, 1e6, /*low_open=*/true);
  stop.finish();

  const JsonFields success = f.object("success");
  c.success_position_mm = success.number("position_mm", c.success_position_mm, 0, 1000, true);
  c.success_rotation_deg = success.number("rotation_deg", c.success_rotation_deg, 0, 180, true);
  success.finish();
  f.finish();
  return c;
}

SceneConfig load_scene(const std::string& name_or_file, const std::vector<std::string>& overrides) {
  const std::string path = resolve_named_file(name_or_file, bundled_scenes_directory(), "scene");
  nlohmann::json root = read_json_file(path);
  for (const auto& o : overrides) apply_override(root, o, "command line");
  try {
    return scene_from_json(root, path, fs::path(path).parent_path().string());
  } catch (const InputError& e) {
    // A field that an override set (or created) is the command line's fault, not the file's.
    for (auto o = overrides.rbegin(); o != overrides.rend(); ++o) {
      const std::string key = o->substr(0, o->find('='));
      const std::string& field = e.field();
      if (field == key || field.rfind(key + ".", 0) == 0 || field.rfind(key + "[", 0) == 0)
        throw InputError("command line", "--set " + field, e.value(), e.expected());
    }
    throw;
  }
}

nlohmann::json SceneConfig::to_json() const {
  nlohmann::json j;
  j["name"] = name;
  j["source"] = source;
  j["description"] = description;
  if (organ_seed) {
    j["object"] = {{"organ", {{"seed", *organ_seed}, {"size_mm", organ.size_mm}, {"irregularity", organ.irregularity},
                              {"faces", organ.target_faces}}},
                   {"mesh_scale", mesh_scale}};
  } else {
    j["object"] = {{"mesh", mesh_path}, {"mesh_scale", mesh_scale}};
  }
  // New fields appear only when set, so a still scene's resolved configuration is as before.
  if (motion.moving()) j["object"]["motion"] = motion.to_json();
  j["arm"] = {{"mjcf", mjcf_path}, {"mode", arm.kinematic ? "kinematic" : "dynamic"},
              {"physics_rate_hz", 1.0 / arm.physics_dt}, {"dls_damping", arm.dls_damping}, {"gravity", arm.gravity}};
  j["probe"] = {{"width", probe.width}, {"depth", probe.depth}, {"pixel_size", probe.pixel_size}};
  if (probe_frame_rate_hz > 0) j["probe"]["frame_rate_hz"] = probe_frame_rate_hz;
  j["servo"] = {{"features", servo::format_feature_mask(law.features)}, {"gain", law.gain},
                {"singular_threshold", law.singular_threshold},
                {"max_translation_mm_s", std::isfinite(law.max_translation_speed) ? 1e3 * law.max_translation_speed : 0.0},
                {"max_rotation_deg_s",
                 std::isfinite(law.max_rotation_speed) ? law.max_rotation_speed * 180 / std::numbers::pi : 0.0},
                {"interaction", servo::interaction_choice_name(interaction)},
                {"shape_invariants", servo::shape_invariants_name(shape_invariants)},
                {"normals", normals == NormalSource::mesh ? "mesh" : "estimated"},
                {"rate_hz", servo_rate_hz}, {"full_slice_period", full_slice_period},
                {"latency_frames", latency_frames}, {"interaction_filter_frames", interaction_filter_frames}};
  if (redundant.any()) j["servo"]["redundant_features"] = servo::format_redundant_mask(redundant);
  if (compensation)
    j["servo"]["compensation"] = {{"mode", "fourier"}, {"period_s", compensation_period_s},
                                  {"harmonics", compensation_harmonics}, {"memory_s", compensation_memory_s}};
  j["sensing"] = {{"contour", contour == ContourSensing::exact ? "exact" : "polar"}, {"polar_angles", polar_angles},
                  {"smoothing_half_window", smoothing_half_window},
                  {"noise_sigma", noise.sigma}, {"jitter_sigma", noise.jitter_sigma},
                  {"jitter_correlation", noise.jitter_correlation}, {"dropout", noise.dropout},
                  {"desired_average_frames", desired_average_frames}};
  // Only a B-mode scene lists its image and snake, so every other resolved scene is as before.
  if (sensing_source == SensingSource::bmode) {
    j["sensing"]["source"] = "bmode";
    j["sensing"].update(bmode_sensing_json(sensing_source, bmode));
  }
  const servo::Vector6d bias = servo::pose_to_vector(odometry_bias);
  j["odometry"] = {{"translation_bias", {bias[0], bias[1], bias[2]}}, {"rotation_bias", {bias[3], bias[4], bias[5]}}};
  j["estimator"] = {{"beta", estimator.rls.beta}, {"f0", estimator.rls.f0}, {"beta0", estimator.rls.beta0},
                    {"window", estimator.window}, {"min_depth_step", estimator.min_depth_step},
                    {"batch_prior", estimator.batch_prior}};
  if (!estimator.recursive) j["estimator"]["recursive"] = false;
  if (target_rule) {
    j["target_pose"] = "auto";
    j["target"] = {{"tilt_deg", target_rule->tilt_deg}, {"offset_fraction", target_rule->offset_fraction},
                   {"min_area_cm2", target_rule->min_area_cm2}, {"attempts", target_rule->attempts}};
  } else {
    j["target_pose"] = as_vector(target);
  }
  j["start"] = {{"mode", start_mode_name(start_mode)},
                {"offset", as_vector(start_offset)},
                {"velocity", std::vector<double>(start_velocity.data(), start_velocity.data() + 6)},
                {"iterations", start_iterations}};
  j["stop"] = {{"feature_tolerance", feature_tolerance}, {"settle_iterations", settle_iterations},
               {"max_iterations", max_iterations}, {"divergence_factor", divergence_factor},
               {"allow_split", allow_split}};
  if (motion.moving()) {
    j["stop"]["tracking_after_s"] = tracking_after_s;
    j["stop"]["tracking_duration_s"] = tracking_duration_s;
  }
  j["success"] = {{"position_mm", success_position_mm}, {"rotation_deg", success_rotation_deg}};
  return j;
}

SceneWorld::SceneWorld(const SceneConfig& c)
    : mesh(object_mesh(c), c.object_name()),
      slicer(mesh),
      arm(c.mjcf_path, sim::physics_mesh(mesh), c.arm),
      X_WO(arm.object_pose_world()) {}

std::string SceneWorld::key(const SceneConfig& config) {
  nlohmann::json j = config.to_json();
  // The motion is the episode's, not the world's: one mesh and arm serve every motion setting.
  j["object"].erase("motion");
  return j.at("object").dump() + "|" + j.at("arm").dump();
}

SceneModel::SceneModel(const SceneConfig& c) : SceneModel(c, std::make_shared<const SceneWorld>(c)) {}

SceneModel::SceneModel(const SceneConfig& c, std::shared_ptr<const SceneWorld> w)
    : config(c), world(std::move(w)), mesh(world->mesh), slicer(world->slicer), arm(world->arm), X_WO(world->X_WO) {}

}  // namespace usvs::bench
