#include "bench/scene/bmode_settings.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

TEST(BmodeSettings, GeometryIsTheDefaultAndFieldsAreRead) {
  SensingSource source = SensingSource::bmode;
  BmodeSensingSettings settings;
  read_bmode_sensing(JsonFields(nlohmann::json::object(), "scene.json", "sensing"), source, settings, 3e-4);
  EXPECT_EQ(source, SensingSource::geometry);
  EXPECT_TRUE(bmode_sensing_json(source, settings).is_null());

  const auto fields = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"slice_thickness": 0.004,
      "dynamic_range_db": 60}, "snake": {"search_band": 0.002, "region_threshold_db": -18, "line_min_cos": 0.5}})");
  read_bmode_sensing(JsonFields(fields, "scene.json", "sensing"), source, settings, 3e-4);
  EXPECT_EQ(source, SensingSource::bmode);
  EXPECT_DOUBLE_EQ(settings.image.slice_thickness, 0.004);
  EXPECT_DOUBLE_EQ(settings.snake.search_band, 0.002);
  EXPECT_DOUBLE_EQ(settings.snake.region_threshold_db, -18);
  EXPECT_DOUBLE_EQ(settings.snake.line_min_cos, 0.5);
  EXPECT_DOUBLE_EQ(settings.snake.tangential_width, servo::PolarSnakeSettings{}.tangential_width);
  // The snake reads the image through the display's own compression.
  EXPECT_DOUBLE_EQ(settings.snake.dynamic_range_db, 60);
  EXPECT_EQ(bmode_sensing_json(source, settings)["bmode"]["slice_thickness"], 0.004);
  EXPECT_EQ(settings.image.array, sim::ProbeArray::linear);

  const auto convex = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"array": "convex", "sector_deg": 70}})");
  read_bmode_sensing(JsonFields(convex, "scene.json", "sensing"), source, settings, 3e-4);
  EXPECT_EQ(settings.image.array, sim::ProbeArray::convex);
  EXPECT_DOUBLE_EQ(settings.image.sector_deg, 70);
  EXPECT_EQ(bmode_sensing_json(source, settings)["bmode"]["array"], "convex");

  const auto compound = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"compound_angles": 5, "compound_max_deg": 8}})");
  settings = BmodeSensingSettings{};
  read_bmode_sensing(JsonFields(compound, "scene.json", "sensing"), source, settings, 3e-4);
  EXPECT_EQ(settings.image.compound_angles, 5);
  EXPECT_DOUBLE_EQ(settings.image.compound_max_deg, 8);
  EXPECT_EQ(bmode_sensing_json(source, settings)["bmode"]["compound_angles"], 5);

  // The edge locator and its blur model: read, and written back under the same keys.
  EXPECT_EQ(settings.snake.edge_locator, servo::EdgeLocator::step);
  settings = BmodeSensingSettings{};
  const auto likelihood = nlohmann::json::parse(R"({"source": "bmode", "snake": {"edge_locator": "likelihood",
      "axial_blur": 2e-4, "lateral_blur_per_depth": 0.004, "min_lateral_blur": 3e-4, "likelihood_width": 1e-3,
      "noise_intensity": 0.002, "likelihood_line": true}})");
  read_bmode_sensing(JsonFields(likelihood, "scene.json", "sensing"), source, settings, 3e-4);
  EXPECT_EQ(settings.snake.edge_locator, servo::EdgeLocator::likelihood);
  EXPECT_DOUBLE_EQ(settings.snake.axial_blur, 2e-4);
  EXPECT_DOUBLE_EQ(settings.snake.lateral_blur_per_depth, 0.004);
  EXPECT_DOUBLE_EQ(settings.snake.noise_intensity, 0.002);
  EXPECT_DOUBLE_EQ(settings.snake.min_lateral_blur, 3e-4);
  EXPECT_DOUBLE_EQ(settings.snake.likelihood_width, 1e-3);
  EXPECT_TRUE(settings.snake.likelihood_line);
  const nlohmann::json written = bmode_sensing_json(source, settings)["snake"];
  EXPECT_EQ(written["edge_locator"], "likelihood");
  EXPECT_EQ(written["axial_blur"], 2e-4);
  EXPECT_EQ(written["min_lateral_blur"], 3e-4);
  EXPECT_EQ(written["likelihood_width"], 1e-3);
  EXPECT_EQ(written["likelihood_line"], true);

  // Unless the scene sets it, the blur is the simulated probe's: a 5 MHz probe with 80 %
  // bandwidth has the axial blur 0.883 c / (2 B) / (2 sqrt(2 ln 2) sqrt(2)) and a 30 mm aperture
  // the lateral lambda / aperture per depth, both in the same units.
  settings = BmodeSensingSettings{};
  const auto probe = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"centre_frequency_hz": 5e6,
      "fractional_bandwidth": 0.8, "aperture": 0.03}})");
  read_bmode_sensing(JsonFields(probe, "scene.json", "sensing"), source, settings, 3e-4);
  const double to_sigma = 1 / (2 * std::sqrt(2 * std::log(2.0)) * std::sqrt(2.0));
  EXPECT_NEAR(settings.snake.axial_blur, 0.883 * 1540 / (2 * 0.8 * 5e6) * to_sigma, 1e-12);
  EXPECT_NEAR(settings.snake.lateral_blur_per_depth, 1540 / 5e6 / 0.03 * to_sigma, 1e-12);
  EXPECT_NEAR(settings.snake.min_lateral_blur, 1540 / 5e6 * 1.0 * to_sigma, 1e-12);
}

TEST(BmodeSettings, CompoundingErrorsNameTheFileAndField) {
  SensingSource source;
  BmodeSensingSettings settings;
  auto error = [&](const char* text) {
    settings = BmodeSensingSettings{};
    try {
      read_bmode_sensing(JsonFields(nlohmann::json::parse(text), "scene.json", "sensing"), source, settings, 3e-4);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error(R"({"bmode": {"compound_angles": 4}})"),
            "scene.json: sensing.bmode.compound_angles = 4: expected an odd integer in [1, 15]");
  EXPECT_EQ(error(R"({"bmode": {"array": "convex", "compound_angles": 3}})"),
            "scene.json: sensing.bmode.compound_angles = 3: expected 1 with a convex array (compounding steers a linear array)");
  // 3.5 MHz on the 0.5 mm lattice: 12.7 deg of steering at most (the pixels allow 20.1).
  const std::string wide = error(R"({"bmode": {"compound_angles": 5, "compound_max_deg": 20}})");
  EXPECT_EQ(wide.rfind("scene.json: sensing.bmode.compound_max_deg = 20: expected |steering_deg| + compound_max_deg within 12.7", 0), 0u)
      << wide;
  EXPECT_EQ(error(R"({"bmode": {"compound_angles": 5, "compound_max_deg": 12}})"), "accepted");
  // A finer lattice raises the bound to the pixels' atan(0.44 / 1.2) = 20.1 deg.
  EXPECT_EQ(error(R"({"bmode": {"compound_angles": 5, "compound_max_deg": 20, "scatterer_spacing": 2e-4}})"), "accepted");
  const std::string pixels = error(R"({"bmode": {"compound_angles": 5, "compound_max_deg": 21, "scatterer_spacing": 2e-4}})");
  EXPECT_EQ(pixels.rfind("scene.json: sensing.bmode.compound_max_deg = 21: expected |steering_deg| + compound_max_deg within 20.1", 0), 0u)
      << pixels;
}

TEST(BmodeSettings, BadFieldsAreInputErrorsNamingThem) {
  SensingSource source;
  BmodeSensingSettings settings;
  const auto bad_source = nlohmann::json::parse(R"({"source": "mri"})");
  EXPECT_THROW(read_bmode_sensing(JsonFields(bad_source, "scene.json", "sensing"), source, settings, 3e-4), InputError);
  const auto bad_array = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"array": "phased"}})");
  EXPECT_THROW(read_bmode_sensing(JsonFields(bad_array, "scene.json", "sensing"), source, settings, 3e-4), InputError);
  const auto bad_locator = nlohmann::json::parse(R"({"source": "bmode", "snake": {"edge_locator": "gradient"}})");
  try {
    read_bmode_sensing(JsonFields(bad_locator, "scene.json", "sensing"), source, settings, 3e-4);
    FAIL() << "accepted an unknown edge locator";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensing.snake.edge_locator"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("likelihood"), std::string::npos) << e.what();
  }
  // The likelihood's blur model has its beams along +y: refused with a convex or steered array.
  for (const char* array : {R"("array": "convex")", R"("steering_deg": 5)", R"("compound_angles": 3)"}) {
    const auto fanned = nlohmann::json::parse(std::string(R"({"source": "bmode", "bmode": {)") + array +
                                              R"(}, "snake": {"edge_locator": "likelihood"}})");
    settings = BmodeSensingSettings{};
    try {
      read_bmode_sensing(JsonFields(fanned, "scene.json", "sensing"), source, settings, 3e-4);
      FAIL() << "accepted the likelihood locator with " << array;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("scene.json: sensing.snake.edge_locator = \"likelihood\": expected \"step\"", 0), 0u)
          << e.what();
    }
  }
  const auto bad_thickness = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"slice_thickness": -1}})");
  try {
    read_bmode_sensing(JsonFields(bad_thickness, "scene.json", "sensing"), source, settings, 3e-4);
    FAIL() << "accepted a negative slice thickness";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("slice_thickness"), std::string::npos) << e.what();
  }
}

TEST(BmodeSettings, TheSnakesRegionModelAndSeedAreRead) {
  SensingSource source = SensingSource::geometry;
  BmodeSensingSettings settings;
  EXPECT_EQ(settings.seed, SnakeSeed::outline);
  EXPECT_EQ(settings.snake.region, servo::RegionModel::threshold);
  const auto fields = nlohmann::json::parse(R"({"source": "bmode", "snake": {"region": "likelihood_ratio", "seed": "point",
      "region_pool_width": 0.002}})");
  read_bmode_sensing(JsonFields(fields, "scene.json", "sensing"), source, settings, 3e-4);
  EXPECT_EQ(settings.seed, SnakeSeed::point);
  EXPECT_EQ(settings.snake.region, servo::RegionModel::likelihood_ratio);
  EXPECT_DOUBLE_EQ(settings.snake.region_pool_width, 0.002);
  const nlohmann::json written = bmode_sensing_json(source, settings);
  EXPECT_EQ(written["snake"]["region"], "likelihood_ratio");
  EXPECT_EQ(written["snake"]["seed"], "point");
  const auto bad = nlohmann::json::parse(R"({"source": "bmode", "snake": {"seed": "outlines"}})");
  try {
    read_bmode_sensing(JsonFields(bad, "scene.json", "sensing"), source, settings, 3e-4);
    FAIL() << "accepted seed \"outlines\"";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensing.snake.seed"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace usvs::bench
