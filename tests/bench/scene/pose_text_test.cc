#include "bench/scene/pose_text.h"

#include <gtest/gtest.h>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

TEST(PoseText, ParsesSixNumbersAndRejectsTheRest) {
  const Eigen::Isometry3d X = parse_pose("0.01, 0.02 0.03 0 0 1.5707963267948966", "cli", "--pose");
  EXPECT_NEAR(X.translation().y(), 0.02, 1e-15);
  EXPECT_NEAR((X.linear() * Eigen::Vector3d::UnitX()).y(), 1.0, 1e-12);
  for (const char* bad : {"1 2 3", "1 2 3 4 5 6 7", "1 2 3 4 5 x", "1 2 3 4 5 nan"}) {
    try {
      parse_pose(bad, "cli", "--pose");
      FAIL() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("cli: --pose = '"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("six finite numbers"), std::string::npos) << e.what();
    }
  }
}

TEST(PoseText, FormatRoundTrips) {
  const Eigen::Isometry3d X = parse_pose("0.01 -0.02 0.03 0.1 -0.2 0.3", "cli", "--pose");
  const Eigen::Isometry3d Y = parse_pose(format_pose(X), "cli", "--pose");
  EXPECT_LT((X.matrix() - Y.matrix()).norm(), 1e-8);
}

}  // namespace
}  // namespace usvs::bench
