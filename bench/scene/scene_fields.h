// The scene file's fields, declared once (bench/scene/config_schema.h): scene_from_json reads
// them, SceneConfig::to_json writes them, inactive_setting asks their rules, and `usvs fields`
// prints the reference (scenes/FIELDS.md) from the same table. The B-mode image's and snake's
// fields (sensing.bmode.*, sensing.snake.*) are bmode_sensing_schema()'s.
#pragma once

#include <string>

#include "bench/scene/config_schema.h"
#include "bench/scene/scene.h"

namespace usvs::bench {

const Schema<SceneConfig>& scene_schema();

// The whole field reference as Markdown (scenes/FIELDS.md).
std::string scene_field_reference();

}  // namespace usvs::bench
