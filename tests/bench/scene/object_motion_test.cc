#include "bench/scene/object_motion.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

TEST(BreathingJitter, DeterministicPerSeedDifferentAcrossSeeds) {
  const auto a = draw_breathing_cycles(7, 20, 0.1, 0.1), b = draw_breathing_cycles(7, 20, 0.1, 0.1);
  const auto c = draw_breathing_cycles(8, 20, 0.1, 0.1);
  int differ = 0;
  for (int j = 0; j < 20; ++j) {
    EXPECT_EQ(a[j].period_scale, b[j].period_scale);
    EXPECT_EQ(a[j].amplitude_scale, b[j].amplitude_scale);
    differ += a[j].period_scale != c[j].period_scale;
    EXPECT_LE(std::abs(a[j].period_scale - 1), 0.3 + 1e-12);  // clipped at 3 sigma
  }
  EXPECT_EQ(differ, 20);
  for (const auto& cycle : draw_breathing_cycles(7, 5, 0, 0)) EXPECT_EQ(cycle.period_scale, 1);
}

TEST(EpisodeMotion, SameSeedSameMotion) {
  MotionConfig c;
  c.model = MotionModel::breathing;
  c.period_jitter = c.amplitude_jitter = 0.1;
  const EpisodeMotion a(c, 3, 60), b(c, 3, 60), other(c, 4, 60);
  EXPECT_TRUE(a.displacement(17.3).isApprox(b.displacement(17.3), 0));
  EXPECT_FALSE(a.displacement(17.3).isApprox(other.displacement(17.3), 1e-9));
  EXPECT_TRUE(EpisodeMotion().displacement(5).isApprox(Eigen::Isometry3d::Identity(), 0));
}

TEST(EpisodeMotion, ABreathHoldDelaysTheMotionByItsLength) {
  MotionConfig c;
  c.model = MotionModel::breathing;
  c.period_jitter = c.amplitude_jitter = 0.1;
  c.breathing.lujan.phase = 0.3;  // not at exhale at t = 0: the hold keeps M(0), whatever it is
  MotionConfig held = c;
  held.hold_s = 4;
  const EpisodeMotion free(c, 5, 60), holding(held, 5, 60);
  for (double t : {0.0, 1.5, 3.999})
    EXPECT_TRUE(holding.displacement(t).isApprox(free.displacement(0), 0)) << t;
  for (double t : {4.0, 6.25, 13.7})
    EXPECT_TRUE(holding.displacement(t).isApprox(free.displacement(t - 4), 0)) << t;
  EXPECT_FALSE(free.displacement(0).isApprox(free.displacement(2), 1e-6));
  const nlohmann::json j = {{"model", "drift"}, {"twist", {0, 0, 0.001, 0, 0, 0}}, {"hold_s", 2.5}};
  EXPECT_EQ(parse_motion(JsonFields(j, "s.json", "object.motion"), "/").hold_s, 2.5);
  EXPECT_THROW(parse_motion(JsonFields({{"model", "drift"}, {"hold_s", -1}}, "s.json", "object.motion"), "/"),
               InputError);
}

TEST(MotionConfig, ParsesBreathingAndRejectsBadValues) {
  const nlohmann::json j = {{"model", "breathing"}, {"amplitude_mm", 10}, {"period_s", 3}, {"direction", {0, 2, 0}}};
  const MotionConfig c = parse_motion(JsonFields(j, "s.json", "object.motion"), "/");
  EXPECT_NEAR(c.breathing.lujan.amplitude, 0.01, 1e-15);
  EXPECT_NEAR(c.breathing.direction.y(), 1, 1e-15);
  try {
    parse_motion(JsonFields({{"model", "breathing"}, {"direction", {0, 0, 0}}}, "s.json", "object.motion"), "/");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "object.motion.direction");
  }
  try {
    parse_motion(JsonFields({{"model", "breathing"}, {"period_s", -1}}, "s.json", "object.motion"), "/");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "object.motion.period_s");
  }
  EXPECT_THROW(parse_motion(JsonFields({{"model", "wobble"}}, "s.json", "object.motion"), "/"), InputError);
}

TEST(TrajectoryCsv, ReadsKnotsWithAHeaderAndRejectsTimeGoingBack) {
  const std::string path = (std::filesystem::temp_directory_path() / "usvs_motion_test.csv").string();
  std::ofstream(path) << "t,tx,ty,tz,rx,ry,rz\n0,0,0,0,0,0,0\n1,0.01,0,0,0,0,0.1\n";
  const servo::TrajectoryMotion m = read_trajectory_csv(path);
  ASSERT_EQ(m.times.size(), 2u);
  EXPECT_NEAR(m.displacement(0.5).translation().x(), 0.005, 1e-12);
  std::ofstream(path) << "0,0,0,0,0,0,0\n0,0.01,0,0,0,0,0.1\n";
  try {
    read_trajectory_csv(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "line 2");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace usvs::bench
