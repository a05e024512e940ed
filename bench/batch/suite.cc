#include "bench/batch/suite.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <set>

#include "bench/scene/json_fields.h"
#include "bench/scene/bundled_data.h"
#include "bench/scene/scene.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

constexpr double kRadians = std::numbers::pi / 180.0;


[[noreturn]] void bad(const JsonFields& f, const std::string& key, const nlohmann::json& value,
                      const std::string& expected) {
  throw InputError(f.file(), f.field(key), value.is_null() ? "(missing)" : value.dump(), expected);
}

// A key=value assignment as `usvs run --set` takes it.
void check_assignment(const JsonFields& f, const std::string& field, const nlohmann::json& v) {
  if (!v.is_string()) bad(f, field, v, "a string key=value, e.g. \"servo.gain=0.5\"");
  const std::string s = v.get<std::string>();
  const auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0) bad(f, field, v, "a string key=value, e.g. \"servo.gain=0.5\"");
}

std::vector<std::string> assignments(const JsonFields& f, const std::string& key, const nlohmann::json& v) {
  if (!v.is_array()) bad(f, key, v, "an array of key=value strings");
  std::vector<std::string> out;
  for (size_t k = 0; k < v.size(); ++k) {
    check_assignment(f, key + "[" + std::to_string(k) + "]", v[k]);
    out.push_back(v[k].get<std::string>());
  }
  return out;
}

StartDistribution parse_distribution(const std::string& s) {
  if (s == "sphere") return StartDistribution::sphere;
  if (s == "ball") return StartDistribution::ball;
  if (s == "box") return StartDistribution::box;
  if (s == "velocity") return StartDistribution::velocity;
  if (s == "around_scene") return StartDistribution::around_scene;
  return StartDistribution::scene;
}

Eigen::Vector3d non_negative3(const JsonFields& f, const std::string& key, const Eigen::Vector3d& fallback,
                              double high) {
  const std::vector<double> v = f.numbers(key, {fallback.x(), fallback.y(), fallback.z()}, 3);
  for (double x : v)
    if (x < 0 || x > high) bad(f, key, *f.value(key), "an array of 3 numbers in [0, " + std::to_string(high) + "]");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// The magnitude fields of a level for distribution d, with `base` as the defaults.
StartLevel parse_level(const JsonFields& f, StartDistribution d, const StartLevel& base) {
  StartLevel l = base;
  switch (d) {
    case StartDistribution::scene: break;
    case StartDistribution::sphere:
    case StartDistribution::ball:
      l.translation_mm = f.number("translation_mm", base.translation_mm, 0, 1000);
      l.rotation_deg = f.number("rotation_deg", base.rotation_deg, 0, 180);
      break;
    case StartDistribution::box:
      l.box_translation_mm = non_negative3(f, "translation_mm", base.box_translation_mm, 1000);
      l.box_rotation_deg = non_negative3(f, "rotation_deg", base.box_rotation_deg, 180);
      break;
    case StartDistribution::velocity:
      l.speed_mm_s = f.number("speed_mm_s", base.speed_mm_s, 0, 1000);
      l.angular_speed_deg_s = f.number("angular_speed_deg_s", base.angular_speed_deg_s, 0, 1000);
      l.iterations = f.integer("iterations", base.iterations, -1, 1000000);
      break;
    case StartDistribution::around_scene:
      l.scale = f.number("scale", base.scale, 0, 1000);
      break;
  }
  return l;
}

// A drawn start needs its size: "sphere" without translation_mm or rotation_deg would start every
// trial at the target and report 100 % success. The keys may stand in the level or, for levels,
// in the start object as their defaults.
void require_magnitude(const JsonFields& f, StartDistribution d, const JsonFields* defaults) {
  std::vector<std::string> keys;
  switch (d) {
    case StartDistribution::scene:
    case StartDistribution::around_scene: return;  // the scene's own start (times scale)
    case StartDistribution::sphere:
    case StartDistribution::ball:
    case StartDistribution::box: keys = {"translation_mm", "rotation_deg"}; break;
    case StartDistribution::velocity: keys = {"speed_mm_s", "angular_speed_deg_s"}; break;
  }
  for (const std::string& k : keys)
    if (f.has(k) || (defaults && defaults->has(k))) return;
  bad(f, keys[0], nlohmann::json(), keys[0] + " and/or " + keys[1] + " for distribution " + distribution_name(d) +
                                        " (without them every trial starts at the target)");
}

Eigen::Vector3d unit_from(double ua, double ub) {
  const double z = 2 * ua - 1, phi = 2 * std::numbers::pi * ub, r = std::sqrt(std::max(0.0, 1 - z * z));
  return Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
}

std::string number_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", x);
  return buffer;
}

}  // namespace

const char* distribution_name(StartDistribution d) {
  switch (d) {
    case StartDistribution::scene: return "scene";
    case StartDistribution::sphere: return "sphere";
    case StartDistribution::ball: return "ball";
    case StartDistribution::box: return "box";
    case StartDistribution::velocity: return "velocity";
    case StartDistribution::around_scene: return "around_scene";
  }
  return "?";
}

nlohmann::json StartLevel::to_json(StartDistribution d) const {
  switch (d) {
    case StartDistribution::scene: return nlohmann::json::object();
    case StartDistribution::sphere:
    case StartDistribution::ball: return {{"translation_mm", translation_mm}, {"rotation_deg", rotation_deg}};
    case StartDistribution::box:
      return {{"translation_mm", {box_translation_mm.x(), box_translation_mm.y(), box_translation_mm.z()}},
              {"rotation_deg", {box_rotation_deg.x(), box_rotation_deg.y(), box_rotation_deg.z()}}};
    case StartDistribution::velocity: {
      nlohmann::json j = {{"speed_mm_s", speed_mm_s}, {"angular_speed_deg_s", angular_speed_deg_s}};
      if (iterations >= 0) j["iterations"] = iterations;
      return j;
    }
    case StartDistribution::around_scene: return {{"scale", scale}};
  }
  return nlohmann::json::object();
}

std::string StartLevel::label(StartDistribution d) const {
  switch (d) {
    case StartDistribution::scene: return "scene start";
    case StartDistribution::sphere: return number_text(translation_mm) + " mm, " + number_text(rotation_deg) + " deg";
    case StartDistribution::ball:
      return "<=" + number_text(translation_mm) + " mm, <=" + number_text(rotation_deg) + " deg";
    case StartDistribution::box:
      return "+-(" + number_text(box_translation_mm.x()) + " " + number_text(box_translation_mm.y()) + " " +
             number_text(box_translation_mm.z()) + ") mm, +-(" + number_text(box_rotation_deg.x()) + " " +
             number_text(box_rotation_deg.y()) + " " + number_text(box_rotation_deg.z()) + ") deg";
    case StartDistribution::velocity:
      return number_text(speed_mm_s) + " mm/s, " + number_text(angular_speed_deg_s) + " deg/s" +
             (iterations >= 0 ? " x " + std::to_string(iterations) : "");
    case StartDistribution::around_scene: return "scene start x " + number_text(scale);
  }
  return "?";
}

int Suite::sweep_cell_count() const {
  int n = 1;
  for (const SuiteSweep& s : sweeps) n *= static_cast<int>(s.values.size());
  return n;
}

int Suite::configuration_count() const {
  return static_cast<int>(scenes.size() * methods.size()) * cell_count();
}

JobKey Suite::job_key(long job) const {
  JobKey k;
  const long configurations = configuration_count();
  k.trial = static_cast<int>(job / configurations);
  long c = job % configurations;
  k.cell = static_cast<int>(c % cell_count());
  c /= cell_count();
  k.method = static_cast<int>(c % static_cast<long>(methods.size()));
  k.scene = static_cast<int>(c / static_cast<long>(methods.size()));
  k.level = k.cell / sweep_cell_count();
  k.sweep_cell = k.cell % sweep_cell_count();
  return k;
}

long Suite::job_index(const JobKey& k) const {
  const long cell = static_cast<long>(k.level) * sweep_cell_count() + k.sweep_cell;
  const long configuration = (static_cast<long>(k.scene) * static_cast<long>(methods.size()) + k.method) * cell_count() + cell;
  return static_cast<long>(k.trial) * configuration_count() + configuration;
}

std::vector<nlohmann::json> Suite::sweep_values(int sweep_cell) const {
  std::vector<nlohmann::json> out(sweeps.size());
  for (size_t s = sweeps.size(); s-- > 0;) {
    const int n = static_cast<int>(sweeps[s].values.size());
    out[s] = sweeps[s].values[sweep_cell % n];
    sweep_cell /= n;
  }
  return out;
}

std::vector<std::string> Suite::configuration_overrides(const JobKey& key) const {
  std::vector<std::string> out = overrides;
  const SuiteMethod& m = methods[key.method];
  out.insert(out.end(), m.overrides.begin(), m.overrides.end());
  const std::vector<nlohmann::json> values = sweep_values(key.sweep_cell);
  for (size_t s = 0; s < sweeps.size(); ++s) out.push_back(sweeps[s].key + "=" + values[s].dump());
  return out;
}

namespace {
std::uint64_t fnv1a64(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : text) h = (h ^ c) * 0x100000001b3ull;
  return h;
}
}  // namespace

std::uint64_t Suite::job_seed(const JobKey& key) const {
  std::uint64_t seed_of_job = trial_seed(seed, static_cast<std::uint64_t>(key.trial));
  const std::vector<nlohmann::json> values = sweep_values(key.sweep_cell);
  for (size_t s = 0; s < sweeps.size(); ++s)
    if (sweeps[s].own_trials) seed_of_job = splitmix64(seed_of_job ^ fnv1a64(values[s].dump()));
  return seed_of_job;
}

std::string Suite::fingerprint() const {
  const std::uint64_t h = fnv1a64(raw.dump());
  char buffer[20];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

std::uint64_t trial_seed(std::uint64_t suite_seed, std::uint64_t index) {
  return splitmix64(splitmix64(suite_seed) ^ index);
}

StartDraw start_draw(std::uint64_t seed) {
  StartDraw u;
  for (int k = 0; k < 6; ++k)
    u[k] = static_cast<double>(splitmix64(seed + static_cast<std::uint64_t>(k) * kSplitmixGamma) >> 11) * 0x1.0p-53;
  return u;
}

nlohmann::json start_fields(StartDistribution d, const StartLevel& l, const StartDraw& u, const SceneStart& scene) {
  servo::Vector6d offset = servo::Vector6d::Zero();
  switch (d) {
    case StartDistribution::scene: return nlohmann::json::object();
    case StartDistribution::around_scene: {
      servo::Vector6d turned;
      turned.head<3>() = l.scale * scene.offset.head<3>().norm() * unit_from(u[0], u[1]);
      turned.tail<3>() = l.scale * scene.offset.tail<3>().norm() * unit_from(u[2], u[3]);
      const std::vector<double> v(turned.data(), turned.data() + 6);
      if (scene.velocity) return {{"mode", "velocity"}, {"velocity", v}};
      return {{"mode", "offset"}, {"offset", v}};
    }
    case StartDistribution::sphere:
    case StartDistribution::ball: {
      const double rt = d == StartDistribution::ball ? std::cbrt(u[4]) : 1.0;
      const double rr = d == StartDistribution::ball ? std::cbrt(u[5]) : 1.0;
      offset.head<3>() = 1e-3 * l.translation_mm * rt * unit_from(u[0], u[1]);
      offset.tail<3>() = kRadians * l.rotation_deg * rr * unit_from(u[2], u[3]);
      break;
    }
    case StartDistribution::box:
      for (int i = 0; i < 3; ++i) {
        offset[i] = 1e-3 * l.box_translation_mm[i] * (2 * u[i] - 1);
        offset[3 + i] = kRadians * l.box_rotation_deg[i] * (2 * u[3 + i] - 1);
      }
      break;
    case StartDistribution::velocity: {
      const Eigen::Vector3d v = 1e-3 * l.speed_mm_s * unit_from(u[0], u[1]);
      const Eigen::Vector3d w = kRadians * l.angular_speed_deg_s * unit_from(u[2], u[3]);
      nlohmann::json j = {{"mode", "velocity"}, {"velocity", {v.x(), v.y(), v.z(), w.x(), w.y(), w.z()}}};
      if (l.iterations >= 0) j["iterations"] = l.iterations;
      return j;
    }
  }
  return {{"mode", "offset"}, {"offset", std::vector<double>(offset.data(), offset.data() + 6)}};
}

std::vector<std::string> bundled_suite_names() { return json_names_in(bundled_suites_directory()); }

Suite suite_from_json(const nlohmann::json& root, const std::string& source, const std::string& base_directory) {
  const JsonFields f(root, source);
  Suite s;
  s.source = source;
  s.base_directory = base_directory;
  s.raw = root;
  s.name = f.text("name", fs::path(source).stem().string());
  s.description = f.text("description", "");

  // Base scenes: "scene": "NAME" or "scenes": ["NAME", "path.json", ...].
  if (f.has("scene") && f.has("scenes")) bad(f, "scenes", *f.value("scenes"), "either scene or scenes, not both");
  if (f.has("scenes")) {
    const nlohmann::json& v = *f.value("scenes");
    if (!v.is_array() || v.empty()) bad(f, "scenes", v, "a non-empty array of scene names or files");
    for (size_t k = 0; k < v.size(); ++k) {
      if (!v[k].is_string() || v[k].get<std::string>().empty())
        bad(f, "scenes[" + std::to_string(k) + "]", v[k], "a scene name or file");
      s.scenes.push_back(v[k].get<std::string>());
    }
  } else {
    // No silent default: a suite without its scene would run the default scene unasked.
    if (!f.has("scene")) bad(f, "scene", nlohmann::json(), "a scene name or file (or \"scenes\": [...])");
    s.scenes.push_back(f.text("scene", ""));
    if (s.scenes.back().empty()) bad(f, "scene", "", "a scene name or file");
  }
  {
    std::set<std::string> seen;
    for (size_t k = 0; k < s.scenes.size(); ++k)
      if (!seen.insert(s.scenes[k]).second)
        bad(f, "scenes[" + std::to_string(k) + "]", s.scenes[k], "each scene listed once");
  }

  if (const auto* v = f.value("overrides")) s.overrides = assignments(f, "overrides", *v);
  s.seed = static_cast<std::uint64_t>(f.integer("seed", 1, 0, 2147483647));
  s.trials = f.integer("trials", 10, 1, 10000000);
  s.tracking = f.boolean("tracking", false);

  const JsonFields start = f.object("start");
  s.distribution = parse_distribution(
      start.choice("distribution", f.has("start") ? "sphere" : "scene", {"scene", "sphere", "ball", "box", "velocity", "around_scene"}));
  StartLevel base;
  if (!start.has("levels")) {
    s.levels.push_back(parse_level(start, s.distribution, base));
  } else {
    if (s.distribution == StartDistribution::scene)
      bad(start, "levels", *start.value("levels"), "no levels with distribution scene");
    base = parse_level(start, s.distribution, base);
    const nlohmann::json& v = *start.value("levels");
    if (!v.is_array() || v.empty()) bad(start, "levels", v, "a non-empty array of level objects");
    for (size_t k = 0; k < v.size(); ++k) {
      const JsonFields level(v[k], source, start.field("levels[" + std::to_string(k) + "]"));
      s.levels.push_back(parse_level(level, s.distribution, base));
      level.finish();
      require_magnitude(level, s.distribution, &start);
    }
  }
  start.finish();
  if (!start.has("levels")) require_magnitude(start, s.distribution, nullptr);

  // Methods: {"name": ["key=value", ...], ...} (ordered by name, as JSON objects are) or
  // [{"name": "...", "overrides": [...]}, ...] (in the order given).
  if (const auto* v = f.value("methods")) {
    if (v->is_object()) {
      if (v->empty()) bad(f, "methods", *v, "at least one method");
      for (const auto& [name, list] : v->items())
        s.methods.push_back({name, assignments(f, "methods." + name, list)});
    } else if (v->is_array()) {
      if (v->empty()) bad(f, "methods", *v, "at least one method");
      for (size_t k = 0; k < v->size(); ++k) {
        const JsonFields m((*v)[k], source, f.field("methods[" + std::to_string(k) + "]"));
        SuiteMethod method;
        method.name = m.text("name", "");
        if (method.name.empty()) bad(m, "name", (*v)[k], "a method name");
        if (const auto* o = m.value("overrides")) method.overrides = assignments(m, "overrides", *o);
        m.finish();
        s.methods.push_back(std::move(method));
      }
    } else {
      bad(f, "methods", *v, "an object of name: [key=value, ...] or an array of {name, overrides}");
    }
  } else {
    s.methods.push_back({"scene", {}});
  }
  {
    std::set<std::string> seen;
    for (const SuiteMethod& m : s.methods)
      if (m.name.empty() || !seen.insert(m.name).second) bad(f, "methods", m.name, "unique, non-empty method names");
  }

  if (const auto* v = f.value("sweeps")) {
    if (!v->is_array()) bad(f, "sweeps", *v, "an array of {key, values}");
    std::set<std::string> seen;
    for (size_t k = 0; k < v->size(); ++k) {
      const JsonFields w((*v)[k], source, f.field("sweeps[" + std::to_string(k) + "]"));
      SuiteSweep sweep;
      sweep.key = w.text("key", "");
      if (sweep.key.empty() || sweep.key.find('=') != std::string::npos || sweep.key.front() == '.' ||
          sweep.key.back() == '.')
        bad(w, "key", (*v)[k].value("key", nlohmann::json()), "a scene field's dotted path, e.g. servo.gain");
      if (!seen.insert(sweep.key).second) bad(w, "key", sweep.key, "each sweep key once");
      const auto* values = w.value("values");
      if (!values || !values->is_array() || values->empty())
        bad(w, "values", values ? *values : nlohmann::json(), "a non-empty array of values");
      sweep.values.assign(values->begin(), values->end());
      sweep.own_trials = w.boolean("own_trials", false);
      w.finish();
      s.sweeps.push_back(std::move(sweep));
    }
  }
  f.finish();
  if (static_cast<double>(s.configuration_count()) > 1e6)
    bad(f, "sweeps", s.configuration_count(), "at most 1e6 configurations (scenes x methods x levels x sweep cells)");
  return s;
}

Suite load_suite(const std::string& name_or_file, int trials_override) {
  const std::string path = resolve_named_file(name_or_file, bundled_suites_directory(), "suite");
  nlohmann::json root = read_json_file(path);
  if (trials_override > 0 && root.is_object()) root["trials"] = trials_override;
  return suite_from_json(root, path, fs::path(path).parent_path().string());
}

}  // namespace usvs::bench
