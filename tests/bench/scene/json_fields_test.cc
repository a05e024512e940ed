#include "bench/scene/json_fields.h"

#include <gtest/gtest.h>

#include <fstream>

#include "sim/core/input_error.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {

using test::input_error_of;

TEST(JsonFields, ReadsWithDefaultsAndRejectsUnreadKeys) {
  const nlohmann::json j = nlohmann::json::parse(R"({"a": 2.5, "b": {"c": "x"}, "n": 3, "typo": 1})");
  const JsonFields f(j, "f.json");
  EXPECT_DOUBLE_EQ(f.number("a", 0, 0, 10), 2.5);
  EXPECT_DOUBLE_EQ(f.number("missing", 7, 0, 10), 7);
  EXPECT_EQ(f.integer("n", 0, 0, 5), 3);
  const JsonFields b = f.object("b");
  EXPECT_EQ(b.choice("c", "y", {"x", "y"}), "x");
  b.finish();
  EXPECT_EQ(input_error_of([&] { f.finish(); }), "f.json: typo = (unknown key): expected one of the known keys: a, b, missing, n");
}

TEST(JsonFields, MessagesNameFileFieldValueAndExpectation) {
  const nlohmann::json j = nlohmann::json::parse(R"({"g": -1, "k": 2.5, "s": "z", "v": [1, 2], "o": {"p": true}})");
  const JsonFields f(j, "scene.json");
  EXPECT_EQ(input_error_of([&] { f.number("g", 0, 0, 10, true); }), "scene.json: g = -1: expected a number in (0, 10]");
  EXPECT_EQ(input_error_of([&] { f.integer("k", 0, 0, 5); }), "scene.json: k = 2.5: expected an integer in [0, 5]");
  EXPECT_EQ(input_error_of([&] { f.choice("s", "x", {"x", "y"}); }), "scene.json: s = \"z\": expected one of x, y");
  EXPECT_EQ(input_error_of([&] { f.numbers("v", {}, 3); }), "scene.json: v = [1,2]: expected an array of 3 finite numbers");
  EXPECT_EQ(input_error_of([&] { f.object("o").number("p", 0, 0, 1); }), "scene.json: o.p = true: expected a number in [0, 1]");
}

TEST(JsonFields, FileErrorsAndOverrides) {
  EXPECT_NE(input_error_of([] { read_json_file("/nonexistent/x.json"); }).find("/nonexistent/x.json: file"), std::string::npos);
  const std::string path = ::testing::TempDir() + "/bad.json";
  std::ofstream(path) << "{ // a comment is fine\n \"a\": 1,, }";
  // The second comma of line 2: line 2, column 9.
  EXPECT_NE(input_error_of([&] { read_json_file(path); }).find("syntax error at line 2, column 9"), std::string::npos)
      << input_error_of([&] { read_json_file(path); });
  nlohmann::json root = nlohmann::json::parse(R"({"servo": {"gain": 0.7}})");
  apply_override(root, "servo.gain=0.2", "cli");
  apply_override(root, "servo.features=xg,yg", "cli");
  apply_override(root, "start.offset=[1,2,3,4,5,6]", "cli");
  EXPECT_DOUBLE_EQ(root["servo"]["gain"].get<double>(), 0.2);
  EXPECT_EQ(root["servo"]["features"].get<std::string>(), "xg,yg");
  EXPECT_EQ(root["start"]["offset"].size(), 6u);
  EXPECT_NE(input_error_of([&] { apply_override(root, "servo.gain", "cli"); }).find("key=value"), std::string::npos);
}

}  // namespace
}  // namespace usvs::bench
