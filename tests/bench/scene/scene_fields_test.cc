#include "bench/scene/scene_fields.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <sstream>

#include "bench/scene/bundled_data.h"
#include "bench/scene/json_fields.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {

// A value inside the field's range other than its default (the midpoint, or low + 7).
double other_value(const Field<SceneConfig>& f, double current) {
  const double high = std::isinf(f.high) || f.high > 1e6 ? f.low + 10 : f.high;
  double v = f.kind == FieldKind::integer ? std::floor(f.low) + 7 : 0.5 * (f.low + high);
  if (v == current) v = f.kind == FieldKind::integer ? v + 1 : 0.25 * (f.low + 3 * high);
  return v;
}

// Every number and integer field of the table, set in a scene file, reads back from the resolved
// configuration (to_json) with the value written: its get and set agree and it reaches the struct.
TEST(SceneFields, EveryNumericFieldRoundTripsThroughTheFileAndToJson) {
  int checked = 0;
  for (const Field<SceneConfig>& f : scene_schema().fields()) {
    if (f.kind != FieldKind::number && f.kind != FieldKind::integer) continue;
    if (f.high_of) continue;  // its bound depends on another field
    // A scene in which the field is written and read: model-free with polar sensing and a drawn
    // target, moving for the tracking fields.
    std::vector<std::string> overrides = {"target_pose=\"auto\""};
    if (f.key.rfind("stop.tracking", 0) == 0) overrides.push_back("object.motion={\"model\":\"drift\"}");
    if (f.key.rfind("servo.compensation", 0) == 0)
      overrides.push_back("object.motion={\"model\":\"breathing\"}"), overrides.push_back("servo.compensation={}");
    if (f.key.rfind("servo.registration", 0) == 0) overrides.push_back("servo.normals=mesh");  // a model to misplace
    if (f.key.rfind("servo.model_search", 0) == 0)  // a search on the model: its exact cut, every component
      overrides.insert(overrides.end(), {"servo.normals=mesh", "sensing.contour=exact", "sensing.noise_sigma=0", "sensing.jitter_sigma=0", "sensing.dropout=0", "servo.interaction_filter_frames=0",
                                         "sensing.components=all", "servo.model_search={}"});
    if (f.key.rfind("servo.intensity", 0) == 0)  // the intensity-based law, on B-mode images
      overrides.push_back("sensing.source=bmode"), overrides.push_back("servo.law=intensity");
    if (f.key == "servo.intensity.parallel_offset_mm")  // the wide offset must stay the wider
      overrides.push_back("servo.intensity.wide_parallel_offset_mm=0");
    const SceneConfig base = load_scene("soft-tissue", overrides);
    const double current = f.get(base);
    // Values that keep the scene valid where other fields constrain them.
    const double v = f.key == "arm.physics_rate_hz" ? 1000
                     : f.key == "servo.rate_hz"    ? 50
                     : f.key == "sensing.polar_angles" ? 720
                     : f.key == "estimator.beta0"      ? 1e-8
                                                       : other_value(f, current);
    std::ostringstream set;
    set.precision(17);
    set << f.key << "=" << v;
    overrides.push_back(set.str());
    const SceneConfig c = load_scene("soft-tissue", overrides);
    EXPECT_DOUBLE_EQ(f.get(c), v) << f.key;
    // to_json writes it at its path.
    const nlohmann::json j = c.to_json();
    const nlohmann::json* node = &j;
    std::stringstream path(f.key);
    for (std::string part; std::getline(path, part, '.');) {
      ASSERT_TRUE(node->contains(part)) << f.key << " is not in to_json";
      node = &(*node)[part];
    }
    EXPECT_DOUBLE_EQ(node->get<double>(), v) << f.key;
    ++checked;
  }
  EXPECT_GT(checked, 40);
}

// Every key the bundled scenes use is declared (itself, or inside a custom field or section).
TEST(SceneFields, TheTableCoversEveryKeyOfTheBundledScenes) {
  auto declared = [](const std::string& key) {
    for (const Field<SceneConfig>& f : scene_schema().fields())
      if (key == f.key || (f.kind == FieldKind::custom && key.rfind(f.key + ".", 0) == 0)) return true;
    if (key.rfind("sensing.", 0) == 0)
      for (const Field<BmodeSensingSettings>& f : bmode_sensing_schema().fields())
        if (key == "sensing." + f.key) return true;
    return false;
  };
  int keys = 0;
  std::function<void(const nlohmann::json&, const std::string&, const std::string&)> walk =
      [&](const nlohmann::json& j, const std::string& prefix, const std::string& scene) {
        for (const auto& [k, v] : j.items()) {
          const std::string key = prefix.empty() ? k : prefix + "." + k;
          if (prefix.empty() && (k == "name" || k == "description")) continue;
          if (v.is_object() && !declared(key)) {
            walk(v, key, scene);
          } else {
            EXPECT_TRUE(declared(key)) << scene << ": " << key;
            ++keys;
          }
        }
      };
  for (const std::string& name : bundled_scene_names())
    walk(read_scene_file(bundled_scenes_directory() + "/" + name + ".json"), "", name);
  EXPECT_GT(keys, 200);
}

TEST(SceneFields, RulesSayWhyASettingCannotAct) {
  const SceneConfig mesh_normals = load_scene("asymmetric");
  EXPECT_NE(inactive_setting(mesh_normals, "estimator.beta").find("servo.normals is \"mesh\""), std::string::npos);
  EXPECT_NE(inactive_setting(mesh_normals, "odometry").find("servo.normals"), std::string::npos);
  EXPECT_NE(inactive_setting(mesh_normals, "sensing.bmode.slice_thickness").find("sensing.source"), std::string::npos);
  EXPECT_EQ(inactive_setting(mesh_normals, "servo.gain"), "");
  EXPECT_EQ(inactive_setting(mesh_normals, "start"), "");  // a whole section may hold active fields
  const SceneConfig model_free = load_scene("asymmetric-model-free");
  EXPECT_EQ(inactive_setting(model_free, "estimator.beta"), "");
  EXPECT_NE(inactive_setting(model_free, "start.offset").find("start.mode is \"velocity\""), std::string::npos);
}

// scenes/FIELDS.md is the generated reference as committed: regenerate with `usvs fields > scenes/FIELDS.md`.
TEST(SceneFields, TheCommittedReferenceIsTheGeneratedOne) {
  std::ifstream in(std::string(USVS_SOURCE_DIR) + "/scenes/FIELDS.md");
  ASSERT_TRUE(in) << "scenes/FIELDS.md is missing";
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), scene_field_reference()) << "regenerate it: build/usvs fields > scenes/FIELDS.md";
  EXPECT_NE(text.str().find("| `servo.gain` | number | `0.7` | (0, 10] | 1/s |"), std::string::npos);
}

}  // namespace
}  // namespace usvs::bench
