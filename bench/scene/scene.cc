#include "bench/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "bench/scene/bundled_data.h"
#include "bench/scene/json_fields.h"
#include "bench/scene/plane_layout.h"
#include "bench/scene/pose_text.h"
#include "bench/scene/scene_fields.h"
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
  sim::TriangleMesh mesh = sim::make_family_shape(c.organ_family, *c.organ_seed, c.organ);
  for (Eigen::Vector3d& v : mesh.vertices) v *= c.mesh_scale;
  return mesh;
}

Eigen::Isometry3d pose_field(const JsonFields& f, const std::string& key, const std::vector<double>& fallback) {
  const std::vector<double> v = f.numbers(key, fallback, 6);
  return servo::pose_from_vector(Eigen::Map<const servo::Vector6d>(v.data()));
}

// A pose written in millimetres and degrees (a 2 mm offset as 2, 5 degrees as 5) reaches the
// arm as metres and radians and ends unreachable; said at once instead.
void check_pose_units(const std::string& source, const char* field, const Eigen::Isometry3d& X, double max_translation) {
  const servo::Vector6d v = servo::pose_to_vector(X);
  const double t = v.head<3>().norm();
  if (t <= max_translation) return;
  char value[64];
  std::snprintf(value, sizeof value, "%.3g m of translation", t);
  throw InputError(source, field, value,
                   "metres and radians (t of at most " + InputError::number(max_translation) +
                       " m): numbers like these are millimetres and degrees; divide t by 1000 and theta u by 57.3");
}

std::vector<double> as_vector(const Eigen::Isometry3d& X) {
  const servo::Vector6d v = servo::pose_to_vector(X);
  return {v.data(), v.data() + 6};
}

}  // namespace

std::string inactive_setting(const SceneConfig& c, const std::string& key) { return scene_schema().inactive(c, key); }

std::vector<std::string> bundled_scene_names() { return json_names_in(bundled_scenes_directory()); }

std::string default_scene_name() { return "asymmetric-model-free"; }

const char* start_mode_name(StartMode mode) { return mode == StartMode::offset ? "offset" : "velocity"; }

namespace {

// The field of servo.registration that makes it active, for messages.
const char* registration_field(const SceneConfig::RegistrationError& r) {
  return r.translation > 0 ? "servo.registration.translation_mm"
         : r.rotation > 0  ? "servo.registration.rotation_deg"
                           : "servo.registration.scale";
}

}  // namespace

SceneConfig scene_from_json(const nlohmann::json& root, const std::string& source, const std::string& base) {
  const JsonFields f(root, source);
  const Schema<SceneConfig>& schema = scene_schema();
  // The file's top-level keys: the schema's sections and fields, and the scene's own words.
  std::vector<std::string> top_level = {"name", "description", "source"};
  for (const auto& field : schema.fields()) {
    const std::string first = field.key.substr(0, field.key.find('.'));
    if (std::find(top_level.begin(), top_level.end(), first) == top_level.end()) top_level.push_back(first);
  }
  f.expect_only(top_level);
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
    c.organ_family = sim::shape_family_from_name(organ.choice("family", "organ", sim::shape_family_names()));
    c.organ.target_faces = organ.integer("faces", c.organ.target_faces, c.organ_family == sim::ShapeFamily::organ ? 20 : 200, 2621440);
    organ.finish();
  } else {
    c.mesh_path = resolve_data_file(source, "object.mesh", object.text("mesh", ""), base, bundled_meshes_directory(), "mesh");
  }
  schema.read(object, "object", c);
  if (const nlohmann::json* m = object.value("motion"); m && !m->is_null()) c.motion = parse_motion(object.object("motion"), base);
  object.finish();

  const JsonFields arm = f.object("arm");
  c.mjcf_path = resolve_data_file(source, "arm.mjcf", arm.text("mjcf", "arm.xml"), base, bundled_scenes_directory(), "MJCF");
  schema.read(arm, "arm", c);
  arm.finish();

  const JsonFields probe = f.object("probe");
  schema.read(probe, "probe", c);
  if (const nlohmann::json* planes = probe.value("planes"); planes && !planes->is_null()) {
    if (planes->is_string()) {
      c.planes_layout = planes->get<std::string>();
      c.extra_planes = probe_plane_layout(c.planes_layout);
      if (c.planes_layout == "custom" || (c.extra_planes.empty() && c.planes_layout != "single"))
        throw InputError(source, "probe.planes", planes->dump(),
                         "\"single\", \"biplane\", \"triplane\" or a list of plane poses [tx ty tz rx ry rz] in the probe frame");
    } else if (planes->is_array() && !planes->empty() && planes->size() <= 8) {
      c.planes_layout = "custom";
      for (size_t k = 0; k < planes->size(); ++k) {
        const nlohmann::json& pose = (*planes)[k];
        if (!pose.is_array() || pose.size() != 6 ||
            !std::all_of(pose.begin(), pose.end(), [](const nlohmann::json& x) { return x.is_number() && std::isfinite(x.get<double>()); }))
          throw InputError(source, "probe.planes[" + std::to_string(k) + "]", pose.dump(),
                           "six numbers, the plane's pose in the probe frame (tx ty tz in m, rx ry rz in rad)");
        servo::Vector6d v;
        for (int i = 0; i < 6; ++i) v[i] = pose[i].get<double>();
        c.extra_planes.push_back(servo::pose_from_vector(v));
      }
    } else {
      throw InputError(source, "probe.planes", planes->dump(),
                       "\"single\", \"biplane\", \"triplane\" or a list of 1 to 8 plane poses [tx ty tz rx ry rz] in the probe frame");
    }
  }
  probe.finish();

  const JsonFields law = f.object("servo");
  schema.read(law, "servo", c);
  // The features by the names of the set servo.orientation chose.
  const std::string features = law.text("features", "all");
  std::string bad;
  if (!servo::parse_feature_mask(features, c.feature_set, c.law.features, bad)) {
    std::string names;
    for (const char* name : servo::feature_names(c.feature_set)) names += std::string(names.empty() ? "" : ", ") + name;
    throw InputError(source, law.field("features"), "'" + features + "'",
                     "a comma-separated subset of " + names + " (servo.orientation " +
                         servo::orientation_name(c.feature_set.orientation) + "), or 'all'");
  }
  const std::string redundant = law.text("redundant_features", "");
  std::string bad_redundant;
  if (!servo::parse_redundant_mask(redundant, c.redundant, bad_redundant))
    throw InputError(source, law.field("redundant_features"), "'" + redundant + "'",
                     "a comma-separated list of phi3, phi4, phi5 (unknown '" + bad_redundant + "')");
  if (c.redundant.any() && c.law.features.count() != servo::kFeatureCount)
    throw InputError(source, law.field("redundant_features"), "'" + redundant + "'",
                     "none, or servo.features = \"all\": the redundant invariants stack under the six features");
  if (law.has("compensation")) {
    const JsonFields comp = law.object("compensation");
    c.compensation = true;  // a compensation block is the Fourier feed-forward unless its mode says none
    schema.read(comp, "servo.compensation", c);
    comp.finish();
  }
  if (law.has("intensity")) {
    const JsonFields intensity = law.object("intensity");
    schema.read(intensity, "servo.intensity", c);
    intensity.finish();
  }
  if (law.has("registration")) {
    const JsonFields registration = law.object("registration");
    schema.read(registration, "servo.registration", c);
    registration.finish();
  }
  if (law.has("model_search")) {
    const JsonFields search = law.object("model_search");
    c.model_search.active = true;  // the block's presence turns the search on
    schema.read(search, "servo.model_search", c);
    search.finish();
  }
  law.finish();
  if (c.probe_frame_rate_hz > 0 && c.servo_rate_hz > c.probe_frame_rate_hz)
    throw InputError(source, "servo.rate_hz", InputError::number(c.servo_rate_hz),
                     "at most probe.frame_rate_hz (" + InputError::number(c.probe_frame_rate_hz) + "): one image per servo period");
  if (c.compensation && c.compensation_period_s == 0 && c.compensation_period_source == SceneConfig::PeriodSource::sensor &&
      c.motion.nominal_period() == 0)
    throw InputError(source, "servo.compensation.period_source", "\"sensor\"",
                     "\"estimated\", or a period_s > 0 (a respiratory sensor reads the breathing period of "
                     "object.motion, and there is none)");

  const JsonFields sensing = f.object("sensing");
  schema.read(sensing, "sensing", c);
  read_bmode_sensing(sensing, c.sensing_source, c.bmode, c.probe.pixel_size, base);
  sensing.finish();
  if (c.sensing_source == SensingSource::bmode && c.contour != ContourSensing::polar)
    throw InputError(source, "sensing.source", "\"bmode\"", "sensing.contour = \"polar\" (the snake gives polar contours)");
  if (c.clip_to_view && c.sensing_source == SensingSource::bmode)
    throw InputError(source, "sensing.partial_view", "\"clip\"", "sensing.source = \"geometry\" (a snake's contour "
                                                                   "on a B-mode image ends where it meets the beams' edge)");
  if (c.section_components() == SectionComponents::all && c.contour == ContourSensing::polar)
    throw InputError(source, c.allow_split ? "stop.allow_split" : "sensing.components", c.allow_split ? "true" : "\"all\"",
                     "sensing.contour = \"exact\" (a polar contour follows one component: use sensing.components = \"tracked\")");
  if (!c.extra_planes.empty() && c.law_features == LawFeatures::moments) {
    // Every plane sensed as the scene says (exact, polar or B-mode), its L from the mesh normals
    // where its contour lies (model-based) or from its own estimator (model-free); the stacked
    // least-squares law. (The intensity-based
    // law reads no normal and filters no L: its planes are checked below.)
    const auto refuse = [&](const std::string& field, const std::string& value, const std::string& expected) {
      throw InputError(source, field, value, expected + " with probe.planes " + c.planes_layout + " (a multi-plane probe)");
    };
    if (c.redundant.any()) refuse("servo.redundant_features", "a list of invariants", "none (an empty list)");
    if (c.interaction_filter_frames != 0)
      refuse("servo.interaction_filter_frames", std::to_string(c.interaction_filter_frames), "0");
  }
  if (c.law_features == LawFeatures::intensity) {
    // The grey levels of the B-mode images (one per plane); no contour, no normals, no model.
    const auto refuse = [&](const std::string& field, const std::string& value, const std::string& expected) {
      throw InputError(source, field, value, expected + " with servo.law = \"intensity\" (the law servos on B-mode images' grey levels)");
    };
    if (c.sensing_source != SensingSource::bmode) refuse("sensing.source", "\"geometry\"", "\"bmode\"");
    if (c.redundant.any()) refuse("servo.redundant_features", "a list of invariants", "none (an empty list)");
    if (c.compensation) refuse("servo.compensation", "enabled", "none");
    if (c.registration.active())
      refuse(registration_field(c.registration), "non-zero", "0");
    if (c.intensity.wide_parallel_offset > 0 && c.intensity.wide_parallel_offset <= c.intensity.parallel_offset)
      throw InputError(source, "servo.intensity.wide_parallel_offset_mm",
                       InputError::number(1e3 * c.intensity.wide_parallel_offset),
                       "0 (one L) or more than servo.intensity.parallel_offset_mm (" +
                           InputError::number(1e3 * c.intensity.parallel_offset) + "): the wide L comes first");
  }
  if (c.noise.any() && c.contour != ContourSensing::polar)
    throw InputError(source, "sensing.contour", "\"exact\"", "\"polar\" when sensing noise is set (noise acts on polar samples)");
  if (c.registration.active()) {
    const std::string field = registration_field(c.registration);
    if (c.normals != NormalSource::mesh)
      throw InputError(source, field, "non-zero", "0 with servo.normals = \"estimated\" (the model-free servo has no model)");
    // The model's section is cut where the probe is relative to the object: a moving object's
    // model would follow motion the robot does not know.
    if (c.motion.moving())
      throw InputError(source, field, "non-zero", "0 with object.motion (the model is registered to a still object)");
  }

  if (c.model_search.active) {
    // The search runs the law on the model's exact sections, every component in view: it needs a
    // model (the mesh normals), moment features, the image's cut measured as the model's is, and
    // an object that stays where the model was registered.
    const auto refuse = [&](const std::string& field, const std::string& value, const std::string& expected) {
      throw InputError(source, field, value, expected + " with servo.model_search (a search on the known model)");
    };
    if (c.normals != NormalSource::mesh) refuse("servo.normals", "\"estimated\"", "\"mesh\"");
    if (c.law_features != LawFeatures::moments) refuse("servo.law", "\"intensity\"", "\"moments\"");
    if (c.sensing_source != SensingSource::geometry) refuse("sensing.source", "\"bmode\"", "\"geometry\"");
    if (c.contour != ContourSensing::exact) refuse("sensing.contour", "\"polar\"", "\"exact\"");
    if (c.section_components() != SectionComponents::all)
      refuse("sensing.components", c.section_components() == SectionComponents::one ? "\"one\"" : "\"tracked\"",
             "\"all\"");
    if (c.motion.moving()) refuse("object.motion", "a motion", "none (a still object)");
    if (c.redundant.any()) refuse("servo.redundant_features", "a list of invariants", "none (an empty list)");
    // The virtual runs are the law of the image alone: no filter of L, no latency queue, no
    // feed-forward (bench/loop/known_model.h).
    if (c.interaction_filter_frames != 0)
      refuse("servo.interaction_filter_frames", std::to_string(c.interaction_filter_frames), "0");
    if (c.latency_frames != 0) refuse("servo.latency_frames", std::to_string(c.latency_frames), "0");
    if (c.compensation) refuse("servo.compensation", "enabled", "none");
  }

  const JsonFields odometry = f.object("odometry");
  const std::vector<double> tb = odometry.numbers("translation_bias", {0, 0, 0}, 3);
  const std::vector<double> rb = odometry.numbers("rotation_bias", {0, 0, 0}, 3);
  c.odometry_bias = servo::pose_from_vector((servo::Vector6d() << tb[0], tb[1], tb[2], rb[0], rb[1], rb[2]).finished());
  odometry.finish();

  const JsonFields estimator = f.object("estimator");
  schema.read(estimator, "estimator", c);
  estimator.finish();
  if (c.estimator.rls.beta0 > 1.0 / c.estimator.rls.f0)
    throw InputError(source, "estimator.f0", InputError::number(c.estimator.rls.f0), "0 < f0 <= 1/beta0 (paper section IV)");
  const double physics_rate = 1.0 / c.arm.physics_dt;
  const double substeps = physics_rate / c.servo_rate_hz;
  if (std::abs(substeps - std::round(substeps)) > 1e-9 || substeps < 1)
    throw InputError(source, "servo.rate_hz", InputError::number(c.servo_rate_hz),
                     "a rate that divides arm.physics_rate_hz (" + InputError::number(physics_rate) + ")");

  if (!f.has("target_pose")) {
    // "target" holding the pose is the likely slip: say so rather than that the pose is missing.
    const nlohmann::json* target = f.value("target");
    if (target && target->is_array())
      throw InputError(source, "target", target->dump(),
                       "the target rule's fields (an object); the probe's target pose is \"target_pose\"");
    throw InputError(source, "target_pose", "", "six numbers (the probe pose in the object frame) or \"auto\"");
  }
  const nlohmann::json& target_value = *f.value("target_pose");
  if (target_value.is_string()) {
    if (target_value.get<std::string>() != "auto")
      throw InputError(source, "target_pose", target_value.dump(),
                       "six numbers (the probe pose in the object frame) or \"auto\" (drawn by the neutral rule)");
    const JsonFields rule = f.object("target");
    c.target_rule = TargetRule{};
    schema.read(rule, "target", c);
    rule.finish();
  } else {
    c.target = pose_field(f, "target_pose", {0, 0, 0, 0, 0, 0});
    check_pose_units(source, "target_pose", c.target, 5.0);
    // A rule beside a fixed pose (a scene that draws its targets, given one with --set
    // target_pose=[...]) is validated and unused; usvs run says so for its --set keys.
    if (f.has("target")) {
      SceneConfig unused;
      unused.target_rule = TargetRule{};
      const JsonFields rule = f.object("target");
      schema.read(rule, "target", unused);
      rule.finish();
    }
  }

  const JsonFields start = f.object("start");
  schema.read(start, "start", c);
  c.start_offset = pose_field(start, "offset", {0, 0, 0, 0, 0, 0});
  check_pose_units(source, "start.offset", c.start_offset, 0.2);
  const std::vector<double> v = start.numbers("velocity", {0, 0, 0, 0, 0, 0}, 6);
  c.start_velocity = Eigen::Map<const servo::Vector6d>(v.data());
  start.finish();
  if (c.normals == NormalSource::estimated) {
    if (c.contour != ContourSensing::polar && c.estimator_method == EstimatorMethod::curves)
      throw InputError(source, "servo.normals", "\"estimated\"",
                       "sensing.contour = \"polar\" (the curve estimator follows polar samples; estimator.method "
                       "\"surface_patch\" takes any contour)");
    if (c.start_mode != StartMode::velocity || c.start_iterations < 3)
      throw InputError(source, "start.mode", start_mode_name(c.start_mode),
                       "\"velocity\" with iterations >= 3 for servo.normals = \"estimated\" (the move-away is the learning phase)");
  }

  const JsonFields stop = f.object("stop");
  schema.read(stop, "stop", c);
  stop.finish();

  const JsonFields success = f.object("success");
  schema.read(success, "success", c);
  success.finish();
  f.finish();
  return c;
}

namespace {

// A base document's relative data files, made absolute where they exist beside the base, so that
// the scene building on it (maybe elsewhere) finds them. Others are left for the bundled fallback.
void anchor_data_paths(nlohmann::json& doc, const fs::path& directory) {
  auto anchor = [&](nlohmann::json* value) {
    if (!value || !value->is_string()) return;
    const fs::path written(value->get<std::string>());
    if (written.empty() || written.is_absolute()) return;
    // Absolute: the scene building on the base joins a relative path to its own folder.
    const fs::path beside = fs::absolute(directory / written).lexically_normal();
    if (fs::is_regular_file(beside)) *value = beside.string();
  };
  auto member = [](nlohmann::json* node, const char* key) -> nlohmann::json* {
    return node && node->is_object() && node->contains(key) ? &(*node)[key] : nullptr;
  };
  nlohmann::json* object = member(&doc, "object");
  anchor(member(object, "mesh"));
  anchor(member(member(object, "motion"), "file"));
  anchor(member(member(&doc, "arm"), "mjcf"));
  if (nlohmann::json* structures = member(member(member(&doc, "sensing"), "bmode"), "structures");
      structures && structures->is_array())
    for (nlohmann::json& s : *structures) anchor(member(&s, "mesh"));
}

nlohmann::json read_scene_chain(const std::string& path, std::vector<std::string>& chain) {
  const std::string canonical = fs::weakly_canonical(path).string();
  nlohmann::json doc = read_json_file(path);
  if (!doc.is_object() || !doc.contains("base")) return doc;
  if (std::find(chain.begin(), chain.end(), canonical) != chain.end())
    throw InputError(path, "base", doc["base"].dump(), "a scene that does not build on itself (a cycle of bases)");
  chain.push_back(canonical);
  const nlohmann::json written = doc["base"];
  if (!written.is_string() || written.get<std::string>().empty())
    throw InputError(path, "base", written.dump(), "a bundled scene's name or a scene file path");
  const std::string text = written.get<std::string>();
  // A path (a '/' or a .json name) is a file beside this one; a bare name, a bundled scene.
  const bool is_path = text.find('/') != std::string::npos || fs::path(text).extension() == ".json";
  const fs::path beside = (fs::path(path).parent_path() / text).lexically_normal();
  const fs::path bundled = bundled_scene_file(text);
  const fs::path base_file = is_path ? beside : bundled;
  if (!fs::is_regular_file(base_file))
    throw InputError(path, "base", written.dump(),
                     std::string(is_path ? "an existing scene file" : "a bundled scene's name") + " (not found at " +
                         base_file.lexically_normal().string() + ")");
  const std::string base_path = base_file.lexically_normal().string();
  nlohmann::json merged = read_scene_chain(base_path, chain);
  chain.pop_back();
  if (!merged.is_object())
    throw InputError(base_path, "json", merged.dump().substr(0, 40), "a JSON object (a scene)");
  anchor_data_paths(merged, fs::path(base_path).parent_path());
  merged.erase("name");
  merged.erase("description");
  merged.erase("source");  // a resolved configuration's record of its file
  doc.erase("base");
  // The object is a mesh file or a procedural organ: the one this file names replaces the other,
  // and the base's scale goes with the base's object (an organ on a millimetre mesh's base would
  // otherwise shrink a thousandfold).
  if (doc.contains("object") && doc["object"].is_object() && merged.contains("object") && merged["object"].is_object()) {
    const nlohmann::json& mine = doc["object"];
    nlohmann::json& theirs = merged["object"];
    const auto names = [&](const char* key) { return mine.contains(key) && !mine[key].is_null(); };
    if (names("mesh")) theirs.erase("organ");
    if (names("organ")) theirs.erase("mesh");
    if (names("mesh") || names("organ")) theirs.erase("mesh_scale");
  }
  merged.merge_patch(doc);
  return merged;
}

}  // namespace

nlohmann::json read_scene_file(const std::string& path) {
  std::vector<std::string> chain;
  return read_scene_chain(path, chain);
}

SceneConfig load_scene(const std::string& name_or_file, const std::vector<std::string>& overrides,
                       const std::string& override_source) {
  const std::string path = resolve_named_file(name_or_file, bundled_scenes_directory(), "scene");
  nlohmann::json root = read_scene_file(path);
  // The command line's overrides are named as its options; others (Python's) by their key.
  const std::string prefix = override_source == "command line" ? "--set " : "";
  for (const auto& o : overrides) apply_override(root, o, override_source);
  try {
    return scene_from_json(root, path, fs::path(path).parent_path().string());
  } catch (const InputError& e) {
    // A field that an override set (or created) is the command line's fault, not the file's.
    for (auto o = overrides.rbegin(); o != overrides.rend(); ++o) {
      const std::string key = o->substr(0, o->find('='));
      const std::string& field = e.field();
      if (field == key || field.rfind(key + ".", 0) == 0 || field.rfind(key + "[", 0) == 0)
        throw InputError(override_source, prefix + field, e.value(), e.expected());
    }
    throw;
  }
}

nlohmann::json SceneConfig::to_json() const {
  const Schema<SceneConfig>& schema = scene_schema();
  nlohmann::json j;
  j["name"] = name;
  j["source"] = source;
  j["description"] = description;
  j["object"] = nlohmann::json::object();
  if (organ_seed) {
    j["object"]["organ"] = {{"seed", *organ_seed}, {"size_mm", organ.size_mm}, {"irregularity", organ.irregularity},
                            {"faces", organ.target_faces}, {"family", sim::shape_family_name(organ_family)}};
  } else {
    j["object"]["mesh"] = mesh_path;
  }
  schema.write(*this, "object", j["object"]);
  // New fields appear only when set, so a still scene's resolved configuration is as before.
  if (motion.moving()) j["object"]["motion"] = motion.to_json();
  j["arm"] = {{"mjcf", mjcf_path}};
  schema.write(*this, "arm", j["arm"]);
  j["probe"] = nlohmann::json::object();
  schema.write(*this, "probe", j["probe"]);
  if (planes_layout == "custom") {
    nlohmann::json planes = nlohmann::json::array();
    for (const Eigen::Isometry3d& X : extra_planes) {
      const servo::Vector6d v = servo::pose_to_vector(X);
      planes.push_back(std::vector<double>(v.data(), v.data() + 6));
    }
    j["probe"]["planes"] = planes;
  } else {
    j["probe"]["planes"] = planes_layout;
  }
  j["servo"] = {{"features", servo::format_feature_mask(law.features, feature_set)}};
  schema.write(*this, "servo", j["servo"]);
  if (redundant.any()) j["servo"]["redundant_features"] = servo::format_redundant_mask(redundant);
  if (registration.active()) {  // only a misplaced model is written: the exact one is the default
    j["servo"]["registration"] = nlohmann::json::object();
    schema.write(*this, "servo.registration", j["servo"]["registration"]);
  }
  if (model_search.active) {
    j["servo"]["model_search"] = nlohmann::json::object();
    schema.write(*this, "servo.model_search", j["servo"]["model_search"]);
  }
  if (law_features == LawFeatures::intensity) {
    j["servo"]["intensity"] = nlohmann::json::object();
    schema.write(*this, "servo.intensity", j["servo"]["intensity"]);
  }
  if (compensation) {
    j["servo"]["compensation"] = nlohmann::json::object();
    schema.write(*this, "servo.compensation", j["servo"]["compensation"]);
  }
  j["sensing"] = nlohmann::json::object();
  schema.write(*this, "sensing", j["sensing"]);
  // Only a B-mode scene lists its image and snake, so every other resolved scene is as before.
  if (sensing_source == SensingSource::bmode) {
    j["sensing"]["source"] = "bmode";
    j["sensing"].update(bmode_sensing_json(sensing_source, bmode));
  }
  const servo::Vector6d bias = servo::pose_to_vector(odometry_bias);
  j["odometry"] = {{"translation_bias", {bias[0], bias[1], bias[2]}}, {"rotation_bias", {bias[3], bias[4], bias[5]}}};
  j["estimator"] = nlohmann::json::object();
  schema.write(*this, "estimator", j["estimator"]);
  if (target_rule) {
    j["target_pose"] = "auto";
    j["target"] = nlohmann::json::object();
    schema.write(*this, "target", j["target"]);
  } else {
    j["target_pose"] = as_vector(target);
  }
  j["start"] = {{"offset", as_vector(start_offset)},
                {"velocity", std::vector<double>(start_velocity.data(), start_velocity.data() + 6)}};
  schema.write(*this, "start", j["start"]);
  j["stop"] = nlohmann::json::object();
  schema.write(*this, "stop", j["stop"]);
  j["success"] = nlohmann::json::object();
  schema.write(*this, "success", j["success"]);
  return j;
}

SceneWorld::SceneWorld(const SceneConfig& c)
    : mesh(object_mesh(c), c.object_name()),
      slicer(mesh),
      arm(c.mjcf_path, sim::physics_mesh(mesh), c.arm),
      X_WO(arm.object_pose_world()) {
  for (const TissueStructure& s : c.bmode.structures)
    structures.push_back(std::make_unique<const Structure>(structure_mesh(s), s.mesh_path.empty() ? s.name : s.mesh_path));
}

std::vector<const sim::MeshSlicer*> SceneWorld::structure_slicers() const {
  std::vector<const sim::MeshSlicer*> out;
  for (const auto& s : structures) out.push_back(&s->slicer);
  return out;
}

std::string SceneWorld::key(const SceneConfig& config) {
  nlohmann::json j = config.to_json();
  // The motion is the episode's, not the world's: one mesh and arm serve every motion setting.
  j["object"].erase("motion");
  return j.at("object").dump() + "|" + j.at("arm").dump() + "|" + tissue_structures_json(config.bmode.structures).dump();
}

SceneModel::SceneModel(const SceneConfig& c) : SceneModel(c, std::make_shared<const SceneWorld>(c)) {}

SceneModel::SceneModel(const SceneConfig& c, std::shared_ptr<const SceneWorld> w)
    : config(c), world(std::move(w)), mesh(world->mesh), slicer(world->slicer), arm(world->arm), X_WO(world->X_WO) {}

}  // namespace usvs::bench
