// The B-mode sensing's settings (sensing.source, sensing.bmode.*, sensing.snake.*): the image
// model's parameters (sim/imaging/bmode.h) and the polar snake's (servo/segmentation/polar_snake.h),
// declared once (config_schema.h). The sensor that uses them is bench/loop/bmode_sensing.h.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/scene/config_schema.h"
#include "bench/scene/json_fields.h"
#include "bench/scene/tissue_structures.h"
#include "servo/segmentation/polar_snake.h"
#include "sim/imaging/bmode.h"

namespace usvs::bench {

// Where the polar contour comes from.
enum class SensingSource {
  geometry,  // the true section sampled on the rays (with sensing noise): scenes A-E
  bmode,     // the polar snake on the simulated B-mode image
};

// How the snake is seeded on the first image (and the first after a jump).
enum class SnakeSeed {
  outline,  // the true section's outline, as an operator traces the object (the paper's experiment)
  point,    // a point inside the section (its centre of gravity) and a rough radius (sqrt(area / pi))
};
const std::vector<std::string>& snake_seed_names();
const char* snake_seed_name(SnakeSeed seed);
SnakeSeed snake_seed_from_name(const std::string& name);

struct BmodeSensingSettings {
  sim::BmodeParameters image;  // image.structures: the tissues of `structures`, in order
  std::vector<TissueStructure> structures;
  servo::PolarSnakeSettings snake;
  SnakeSeed seed = SnakeSeed::outline;
};

// Reads sensing.source, sensing.bmode.* and sensing.snake.* (every field optional, defaults
// from the headers). Throws InputError naming the field.
// `pixel_size`: the probe's (the steering it can sample); `base_directory`: where the structures'
// mesh files are found.
void read_bmode_sensing(const JsonFields& sensing, SensingSource& source, BmodeSensingSettings& settings,
                        double pixel_size, const std::string& base_directory = "");
// The resolved fields for the summary (empty when the source is geometry).
nlohmann::json bmode_sensing_json(SensingSource source, const BmodeSensingSettings& settings);
// The fields of sensing.bmode.* and sensing.snake.* (keys relative to "sensing."), declared once
// (config_schema.h): the two functions above read and write them through it.
const Schema<BmodeSensingSettings>& bmode_sensing_schema();

}  // namespace usvs::bench
