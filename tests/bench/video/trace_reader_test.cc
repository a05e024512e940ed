#include "bench/video/trace_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "bench/loop/episode_log.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

// Same bits (so NaN equals NaN and -0 differs from 0).
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

template <typename V>
void expect_same(const V& a, const V& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (int i = 0; i < a.size(); ++i) EXPECT_TRUE(same(a[i], b[i])) << what << "[" << i << "]: " << a[i] << " vs " << b[i];
}

void expect_same_rows(const std::vector<TraceRow>& a, const std::vector<TraceRow>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].iteration, b[i].iteration);
    EXPECT_EQ(a[i].phase, b[i].phase);
    EXPECT_TRUE(same(a[i].time, b[i].time));
    expect_same(a[i].s, b[i].s, "s");
    expect_same(a[i].s_desired, b[i].s_desired, "s_desired");
    expect_same(a[i].error, b[i].error, "error");
    expect_same(a[i].v_command, b[i].v_command, "v_command");
    expect_same(a[i].v_achieved, b[i].v_achieved, "v_achieved");
    expect_same(a[i].pose, b[i].pose, "pose");
    expect_same(a[i].joints, b[i].joints, "joints");
    EXPECT_TRUE(same(a[i].position_error_mm, b[i].position_error_mm));
    EXPECT_TRUE(same(a[i].rotation_error_deg, b[i].rotation_error_deg));
    EXPECT_TRUE(same(a[i].min_singular_value, b[i].min_singular_value));
    EXPECT_TRUE(same(a[i].condition_number, b[i].condition_number));
    ASSERT_EQ(a[i].plane_errors.size(), b[i].plane_errors.size());
    for (std::size_t p = 0; p < a[i].plane_errors.size(); ++p) expect_same(a[i].plane_errors[p], b[i].plane_errors[p], "plane_errors");
  }
}

EpisodeResult random_episode(int rows) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  EpisodeResult r;
  for (int i = 0; i < rows; ++i) {
    TraceRow row;
    row.iteration = i - 3;
    row.phase = i < 3 ? "move_away" : "servo";
    row.time = 0.04 * i;
    for (int k = 0; k < 6; ++k) {
      row.s[k] = u(rng) * 1e-3;
      row.s_desired[k] = u(rng) * 1e7;
      row.error[k] = row.s[k] - row.s_desired[k];
      row.v_command[k] = u(rng) / 3;
      row.v_achieved[k] = std::ldexp(u(rng), -300);  // tiny, still exact
      row.pose[k] = u(rng);
    }
    row.joints = Eigen::VectorXd::NullaryExpr(6, [&] { return 3 * u(rng); });
    row.position_error_mm = std::abs(u(rng));
    row.rotation_error_deg = std::abs(u(rng));
    row.min_singular_value = i == 1 ? std::numeric_limits<double>::quiet_NaN() : u(rng);
    row.condition_number = i == 2 ? std::numeric_limits<double>::infinity() : -0.0;
    // Two further planes (probe.planes triplane): their columns p2_e_*, p3_e_*.
    for (int p = 0; p < 2; ++p) row.plane_errors.push_back(servo::FeatureVector::NullaryExpr([&] { return u(rng); }));
    r.trace.push_back(row);
  }
  return r;
}

std::string temp_file(const std::string& name) { return testing::TempDir() + "/trace_reader_" + name; }

std::string error_of(const std::string& text) {
  try {
    parse_trace_csv(text, "dir/trace.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TraceReader, RoundTripsWriteTraceCsvExactly) {
  const EpisodeResult written = random_episode(40);
  const std::string path = temp_file("roundtrip.csv");
  write_trace_csv(path, written, 6, servo::FeatureSet{});
  const std::vector<TraceRow> read = read_trace_csv(path);
  expect_same_rows(written.trace, read);
  std::filesystem::remove(path);
}

TEST(TraceReader, ReadsTheEccentricityVectorsColumnsByTheirNames) {
  // A trace of the eccentricity vector's set (servo.orientation) names its slots ecc_cos and
  // ecc_sin; they read back into the same slots.
  const EpisodeResult written = random_episode(10);
  const servo::FeatureSet set{servo::ShapeInvariants::bounded, servo::Orientation::eccentricity_vector};
  const std::string path = temp_file("vector.csv");
  write_trace_csv(path, written, 6, set);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_NE(header.find(",s_ecc_cos,"), std::string::npos);
  EXPECT_NE(header.find(",e_ecc_sin,"), std::string::npos);
  EXPECT_EQ(header.find("alpha"), std::string::npos);
  expect_same_rows(written.trace, read_trace_csv(path));
  std::filesystem::remove(path);
}

TEST(TraceReader, ColumnsAreFoundByNameAndUnknownOnesSkipped) {
  const std::string text =
      "q2,pose_rz,extra,pose_ry,pose_rx,pose_tz,pose_ty,pose_tx,time,phase,iteration,q1,e_xg\n"
      "0.2,6,hello,5,4,3,2,1,0.04,servo,1,0.1,-0.5\n"
      "\r\n";
  const std::vector<TraceRow> rows = parse_trace_csv(text, "x.csv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].iteration, 1);
  EXPECT_EQ(rows[0].phase, "servo");
  EXPECT_EQ(rows[0].time, 0.04);
  EXPECT_EQ(rows[0].pose, (servo::Vector6d() << 1, 2, 3, 4, 5, 6).finished());
  ASSERT_EQ(rows[0].joints.size(), 2);
  EXPECT_EQ(rows[0].joints[0], 0.1);
  EXPECT_EQ(rows[0].joints[1], 0.2);
  EXPECT_EQ(rows[0].error[servo::kXg], -0.5);
  EXPECT_EQ(rows[0].error[servo::kYg], 0);  // absent: zero
}

TEST(TraceReader, ErrorsNameFileLineColumnAndValue) {
  const std::string header = "iteration,phase,time,pose_tx,pose_ty,pose_tz,pose_rx,pose_ry,pose_rz,q1\n";
  const std::string good = "0,servo,0,1,2,3,4,5,6,0.5\n";
  EXPECT_EQ(error_of(header + good + "1,servo,abc,1,2,3,4,5,6,0.5\n"),
            "dir/trace.csv:3: column 3 'time' = 'abc': expected a number");
  EXPECT_EQ(error_of(header + "x1,servo,0,1,2,3,4,5,6,0.5\n"),
            "dir/trace.csv:2: column 1 'iteration' = 'x1': expected an integer");
  EXPECT_EQ(error_of(header + "0,servo,0,1,2,3,4,5,6,\n"),
            "dir/trace.csv:2: column 10 'q1' = '': expected a number");
  EXPECT_EQ(error_of(header + "0,servo,0,1,2,3,4,5,6\n"),
            "dir/trace.csv:2: row = 9 fields: expected 10 fields, as in the header");
  EXPECT_EQ(error_of(header + "0,,0,1,2,3,4,5,6,1\n"),
            "dir/trace.csv:2: column 2 'phase' = '': expected a phase name (move_away, approach or servo)");
  EXPECT_EQ(error_of("iteration,phase,time,pose_tx,pose_ty,pose_tz,pose_rx,pose_ry,q1\n"),
            "dir/trace.csv:1: header: expected a column 'pose_rz'");
  EXPECT_EQ(error_of("iteration,phase,time,pose_tx,pose_ty,pose_tz,pose_rx,pose_ry,pose_rz\n"),
            "dir/trace.csv:1: header: expected joint columns q1, q2, ...");
  EXPECT_EQ(error_of("iteration,phase,time,time\n"), "dir/trace.csv:1: column 4 'time': expected each column name once");
  EXPECT_EQ(error_of(""), "dir/trace.csv:1: header: expected the trace.csv header (iteration,phase,time,...)");
  // nan and inf are numbers; 1e999 is out of range.
  EXPECT_EQ(error_of(header + "0,servo,nan,-inf,2,3,4,5,6,0.5\n"), "(no error)");
  EXPECT_EQ(error_of(header + "0,servo,1e999,1,2,3,4,5,6,0.5\n"),
            "dir/trace.csv:2: column 3 'time' = '1e999': expected a number");
}

TEST(TraceReader, AMissingFileNamesIt) {
  try {
    read_trace_csv("/nonexistent/trace.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/trace.csv");
  }
}

TEST(TraceReader, AnEmptyTraceHasNoRows) {
  const std::string path = temp_file("empty.csv");
  write_trace_csv(path, EpisodeResult{}, 6, servo::FeatureSet{});
  EXPECT_TRUE(read_trace_csv(path).empty());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace usvs::bench
