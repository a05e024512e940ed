#include "bench/scene/tissue_structures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "bench/scene/bmode_settings.h"
#include "sim/mesh/mesh.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {

std::vector<TissueStructure> read(const std::string& text) {
  const JsonFields bmode(nlohmann::json::parse(text), "s.json", "sensing.bmode");
  std::vector<TissueStructure> out = read_tissue_structures(bmode, "structures", "/tmp");
  bmode.finish();
  return out;
}

TEST(TissueStructures, PresetsAndCustomTissuesAreRead) {
  const auto structures = read(R"({"structures": [
      {"name": "rib", "shape": "cylinder", "size_mm": [6, 4, 120], "pose": [0, 0.03, 0.04, 0, 1.5707963, 0], "tissue": "bone"},
      {"shape": "ellipsoid", "size_mm": [8, 5, 5], "tissue": {"echogenicity": 0.2, "impedance_mrayl": 1.7}}]})");
  ASSERT_EQ(structures.size(), 2u);
  EXPECT_EQ(structures[0].name, "rib");
  EXPECT_DOUBLE_EQ(structures[0].tissue.impedance_mrayl, sim::tissue_preset("bone")->impedance_mrayl);
  EXPECT_NEAR(structures[0].pose.translation().z(), 0.04, 1e-15);
  EXPECT_EQ(structures[1].name, "structure 1");
  EXPECT_EQ(structures[1].shape, StructureShape::ellipsoid);
  // A custom tissue's missing properties are soft tissue's.
  EXPECT_DOUBLE_EQ(structures[1].tissue.echogenicity, 0.2);
  EXPECT_DOUBLE_EQ(structures[1].tissue.attenuation_db_cm_mhz, sim::tissue_preset("soft_tissue")->attenuation_db_cm_mhz);
}

TEST(TissueStructures, NoneIsAnEmptyList) {
  EXPECT_TRUE(read(R"({})").empty());
  EXPECT_TRUE(read(R"({"structures": null})").empty());
  EXPECT_TRUE(read(R"({"structures": []})").empty());
  EXPECT_EQ(test::input_error_of([] { read(R"({"structures": {"tissue": "bone"}})"); }),
            "s.json: sensing.bmode.structures = {\"tissue\":\"bone\"}: expected a list of structures ({\"shape\", "
            "\"size_mm\", \"pose\", \"tissue\"})");
}

TEST(TissueStructures, TheResolvedListReadsBackTheSame) {
  const auto structures = read(R"({"structures": [
      {"name": "vessel", "size_mm": [4, 4, 100], "pose": [0.01, -0.02, 0, 0.3, 0, 0], "tissue": "blood"}]})");
  const nlohmann::json written = {{"structures", tissue_structures_json(structures)}};
  const auto again = read(written.dump());
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(tissue_structures_json(again), tissue_structures_json(structures));
  EXPECT_TRUE(again[0].pose.isApprox(structures[0].pose, 1e-12));
}

TEST(TissueStructures, BadEntriesAreNamedWithWhatWasExpected) {
  EXPECT_EQ(test::input_error_of([] { read(R"({"structures": [{"tissue": "bones"}]})"); }),
            "s.json: sensing.bmode.structures[0].tissue = \"bones\": expected one of the tissue presets: soft_tissue, fat, "
            "blood, bone, gas, water");
  EXPECT_EQ(test::input_error_of([] { read(R"({"structures": [{"tissue": "bone", "pose": [0, 30, 40, 0, 0, 0]}]})"); }),
            "s.json: sensing.bmode.structures[0].pose = [0.0,30.0,40.0,0.0,0.0,0.0]: expected metres and radians in the "
            "object frame (these look like millimetres: divide t by 1000)");
  EXPECT_EQ(test::input_error_of([] { read(R"({"structures": [{"tissue": "bone", "size_mm": [5, 0, 10]}]})"); }),
            "s.json: sensing.bmode.structures[0].size_mm = [5.0,0.0,10.0]: expected three sizes in (0, 2000] mm "
            "(cylinder: radii across and length; ellipsoid: semi-axes)");
  EXPECT_EQ(test::input_error_of([] { read(R"({"structures": [{"tissue": "bone", "colour": 1}]})"); }).find("colour") != std::string::npos,
            true);
  EXPECT_EQ(test::input_error_of([] { read(R"({"structures": [{"tissue": "gas", "mesh": "no_such_rib.stl"}]})"); }),
            "s.json: sensing.bmode.structures[0].mesh = \"no_such_rib.stl\": expected an existing mesh file (not found at "
            "/tmp/no_such_rib.stl)");
}

TEST(TissueStructures, TheMeshIsTheShapePlacedInTheObjectFrame) {
  const auto structures = read(R"({"structures": [
      {"shape": "cylinder", "size_mm": [6, 4, 120], "pose": [0.01, 0.03, 0.04, 0, 1.5707963267948966, 0], "tissue": "bone"},
      {"shape": "ellipsoid", "size_mm": [8, 5, 3], "pose": [0, 0, -0.02, 0, 0, 0], "tissue": "gas"}]})");
  const sim::SlicingMesh rib(structure_mesh(structures[0]), "rib");
  // pi a b L, less the inscribed polygon's deficit (0.1 % at 0.5 mm facets).
  EXPECT_NEAR(rib.volume() / (std::numbers::pi * 0.006 * 0.004 * 0.12), 1.0, 2e-3);
  // The cylinder's z (its length) along the object's x after a quarter turn about y, centred at the pose.
  EXPECT_NEAR(rib.upper().x() - rib.lower().x(), 0.12, 1e-9);
  EXPECT_NEAR(0.5 * (rib.upper().y() + rib.lower().y()), 0.03, 1e-9);
  EXPECT_NEAR(0.5 * (rib.upper().z() + rib.lower().z()), 0.04, 1e-9);
  const sim::SlicingMesh gas(structure_mesh(structures[1]), "gas");
  EXPECT_NEAR(gas.volume() / (4.0 / 3 * std::numbers::pi * 0.008 * 0.005 * 0.003), 1.0, 0.01);
}

TEST(TissueStructures, AScenesBmodeSettingsCarryTheirTissuesInOrder) {
  SensingSource source;
  BmodeSensingSettings settings;
  const auto fields = nlohmann::json::parse(R"({"source": "bmode", "bmode": {"structures": [
      {"tissue": "bone"}, {"tissue": "blood"}]}})");
  read_bmode_sensing(JsonFields(fields, "s.json", "sensing"), source, settings, 3e-4);
  ASSERT_EQ(settings.image.structures.size(), 2u);
  EXPECT_DOUBLE_EQ(settings.image.structures[0].impedance_mrayl, 7.8);
  EXPECT_DOUBLE_EQ(settings.image.structures[1].impedance_mrayl, 1.61);
  EXPECT_EQ(bmode_sensing_json(source, settings)["bmode"]["structures"].size(), 2u);
}

}  // namespace
}  // namespace usvs::bench
