#include "sim/core/input_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace usvs {
namespace {

TEST(InputError, MessageNamesTheFileTheFieldTheValueAndWhatWasExpected) {
  const InputError e("scenes/a.json", "servo.gain", "-1", "a number in (0, 10]");
  EXPECT_STREQ(e.what(), "scenes/a.json: servo.gain = -1: expected a number in (0, 10]");
  EXPECT_EQ(e.field(), "servo.gain");
  EXPECT_STREQ(InputError("", "mesh", "", "a file").what(), "<input>: mesh: expected a file");
}

TEST(InputError, NumbersAreShortAndTellTheirValueApart) {
  EXPECT_EQ(InputError::number(4), "4");
  EXPECT_EQ(InputError::number(-1), "-1");
  EXPECT_EQ(InputError::number(0.0015), "0.0015");
  EXPECT_EQ(InputError::number(1e6), "1000000");
  EXPECT_EQ(InputError::number(1e12), "1e+12");
  EXPECT_EQ(InputError::number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(InputError::number(-std::numeric_limits<double>::infinity()), "-inf");
  // Nine digits would show 25.000000005 as 25 (a rate that "does not divide 500"): it reads back exactly.
  for (double x : {25.000000005, 0.1 + 0.2, 1.0 / 3, 6.02214076e23, 5e-324}) {
    const std::string text = InputError::number(x);
    EXPECT_EQ(std::strtod(text.c_str(), nullptr), x) << text;
  }
  EXPECT_NE(InputError::number(25.000000005), "25");
}

}  // namespace
}  // namespace usvs
