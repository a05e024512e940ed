#include "sim/imaging/bmode_parameters.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace usvs::sim {
namespace {

TEST(BmodeParameters, RejectsBadValuesNamingTheFieldAndTheRange) {
  BmodeParameters p;
  p.slice_thickness = -1;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode"); }),
            "s.json: sensing.bmode.slice_thickness = -1: expected a length in [0, 2 cm]");
  p = BmodeParameters{};
  p.array = ProbeArray::convex;
  p.sector_deg = 170;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode"); }),
            "s.json: sensing.bmode.sector_deg = 170: expected an angle in (0, 150] deg");
  p = BmodeParameters{};
  p.compound_angles = 4;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode"); }),
            "s.json: sensing.bmode.compound_angles = 4: expected an odd integer in [1, 15]");
  p = BmodeParameters{};
  p.array = ProbeArray::convex;
  p.compound_angles = 3, p.compound_max_deg = 10;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode"); }),
            "s.json: sensing.bmode.compound_angles = 3: expected 1 with a convex array (compounding steers a linear array)");
  // 3.5 MHz on the 0.5 mm lattice: asin(0.44 / 2) = 12.7 deg of steering at most.
  p = BmodeParameters{};
  p.compound_angles = 5, p.compound_max_deg = 8;
  p.steering_deg = 5;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode"); }),
            "s.json: sensing.bmode.compound_max_deg = 8: expected |steering_deg| + compound_max_deg within 12.7 deg, "
            "the widest steering the scatterer lattice (asin(wavelength / 4 scatterer_spacing)) represents");
  p = BmodeParameters{};
  p.steering_deg = 15;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode", 3e-4); }),
            "s.json: sensing.bmode.steering_deg = 15: expected |steering_deg| within 12.7 deg, the widest steering "
            "the scatterer lattice (asin(wavelength / 4 scatterer_spacing)) and the pixels (atan(wavelength / 4 pixels)) represents");
  p = BmodeParameters{};
  p.compound_angles = 3, p.compound_max_deg = 0;
  EXPECT_EQ(test::input_error_of([&] { validate(p, "s.json", "sensing.bmode"); }),
            "s.json: sensing.bmode.compound_max_deg = 0: expected an angle > 0 with compound_angles > 1 (frames steered apart)");
}

}  // namespace
}  // namespace usvs::sim
