#include "bench/batch/suite.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <set>

#include "tests/bench/batch/batch_fixture.h"
#include "sim/core/input_error.h"
#include "tests/test_support.h"

namespace usvs::bench {
namespace {

using test::input_error_of;

// A suite from JSON text, its scene "asymmetric" unless the text names one.
Suite parse(const std::string& text) {
  nlohmann::json root = nlohmann::json::parse(text);
  if (root.is_object() && !root.contains("scene") && !root.contains("scenes")) root["scene"] = "asymmetric";
  return suite_from_json(root, "s.json", ".");
}

TEST(Suite, BundledSuitesParse) {
  const std::vector<std::string> names = bundled_suite_names();
  for (const char* name : {"paper", "domain", "noise"})
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;

  const Suite paper = load_suite("paper");
  EXPECT_EQ(paper.scenes, (std::vector<std::string>{"ellipsoid", "cylinder", "asymmetric", "asymmetric-model-free",
                                                     "sphere", "soft-tissue"}));
  EXPECT_EQ(paper.distribution, StartDistribution::around_scene);

  const Suite domain = load_suite("domain");
  EXPECT_EQ(domain.scenes, std::vector<std::string>{"asymmetric"});
  EXPECT_EQ(domain.levels.size(), 7u);
  EXPECT_EQ(domain.methods.size(), 3u);
  EXPECT_EQ(domain.methods[0].name, "current-L");  // an array keeps its order
  EXPECT_DOUBLE_EQ(domain.levels[6].translation_mm, 16);
  EXPECT_DOUBLE_EQ(domain.levels[6].rotation_deg, 20);

  // noise only parses its own structure: its scene and keys are checked when it runs.
  const Suite noise = load_suite("noise", 3);
  EXPECT_EQ(noise.trials, 3);
  EXPECT_EQ(noise.distribution, StartDistribution::velocity);
  ASSERT_EQ(noise.sweeps.size(), 2u);
  EXPECT_EQ(noise.sweeps[0].key, "sensing.noise_sigma");
  EXPECT_EQ(noise.sweeps[1].key, "odometry.translation_bias");
  EXPECT_EQ(noise.cell_count(), 5 * 4);
  EXPECT_EQ(noise.levels[0].iterations, 137);
  const std::vector<std::string> o = noise.configuration_overrides(noise.job_key(noise.configuration_count() - 1));
  EXPECT_EQ(o.back(), "odometry.translation_bias=[0.002,0,0]");
}

TEST(Suite, ValidationErrorsNameTheField) {
  EXPECT_NE(input_error_of([] { parse(R"({"trails": 3})"); }).find("s.json: trails = (unknown key)"), std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"trials": 0})"); }).find("trials = 0: expected an integer in [1,"), std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"start": {"distribution": "cube"}})"); }).find("start.distribution = \"cube\""),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"start": {"levels": [{"translation_mm": 1}, {"translation_mm": -1}]}})"); })
                .find("start.levels[1].translation_mm = -1"),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"start": {"levels": [{"speed_mm_s": 1}]}})"); })
                .find("start.levels[0].speed_mm_s = (unknown key)"),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"start": {"distribution": "box", "translation_mm": 3}})"); })
                .find("start.translation_mm = 3: expected an array of 3"),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"methods": {"a": ["servo.gain"]}})"); }).find("methods.a[0] = \"servo.gain\""),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"methods": [{"name": "a", "overides": []}]})"); })
                .find("methods[0].overides = (unknown key)"),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"sweeps": [{"key": "servo.gain", "values": []}]})"); })
                .find("sweeps[0].values = []: expected a non-empty array"),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"sweeps": [{"key": "servo.gain", "values": [1]}, {"key": "servo.gain", "values": [2]}]})"); })
                .find("sweeps[1].key"),
            std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"scene": "a", "scenes": ["b"]})"); }).find("scenes"), std::string::npos);
  EXPECT_NE(input_error_of([] { parse(R"({"overrides": [3]})"); }).find("overrides[0] = 3"), std::string::npos);
  EXPECT_NE(input_error_of([] { load_suite("no-such-suite"); }).find("one of: "), std::string::npos);
  EXPECT_EQ(input_error_of([] { parse(R"({"methods": {"a": []}, "sweeps": [{"key": "servo.gain", "values": [1]}]})"); }),
            "no error");
}

TEST(Suite, ASuiteMustSayWhatItRunsAndHowFarItStarts) {
  // No scene: refused rather than silently running the default scene.
  EXPECT_EQ(input_error_of([] { suite_from_json(nlohmann::json::parse(R"({"trials": 3})"), "s.json", "."); }),
            "s.json: scene = (missing): expected a scene name or file (or \"scenes\": [...])");
  // A drawn start without its size would start every trial at the target (100 % success).
  EXPECT_EQ(input_error_of([] { parse(R"({"start": {"distribution": "sphere"}})"); }),
            "s.json: start.translation_mm = (missing): expected translation_mm and/or rotation_deg for distribution "
            "sphere (without them every trial starts at the target)");
  EXPECT_NE(input_error_of([] { parse(R"({"start": {"distribution": "velocity", "levels": [{"iterations": 5}]}})"); })
                .find("start.levels[0].speed_mm_s = (missing)"),
            std::string::npos);
  // Sizes given in the level or as the start's defaults are enough.
  EXPECT_EQ(input_error_of([] { parse(R"({"start": {"distribution": "ball", "rotation_deg": 2}})"); }), "no error");
  EXPECT_EQ(input_error_of([] { parse(R"({"start": {"distribution": "sphere", "translation_mm": 1,
                                                    "levels": [{"rotation_deg": 1}, {"rotation_deg": 2}]}})"); }),
            "no error");
  EXPECT_EQ(input_error_of([] { parse(R"({"start": {"distribution": "around_scene"}})"); }), "no error");
}

TEST(Suite, TrialSeedsFollowTheDocumentedFormula) {
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafull);  // the reference generator's first output from 0
  EXPECT_EQ(trial_seed(1, 0), splitmix64(splitmix64(1) ^ 0));
  EXPECT_EQ(trial_seed(1, 5), splitmix64(splitmix64(1) ^ 5));
  EXPECT_NE(trial_seed(0, 1), trial_seed(1, 0));  // suites with neighbouring seeds do not share trials
  const StartDraw u = start_draw(trial_seed(1, 0));
  for (double x : u) EXPECT_TRUE(x >= 0 && x < 1);
  EXPECT_EQ(u, start_draw(trial_seed(1, 0)));
}

// A shared sweep's cells run the same trials; an own_trials sweep's values each their own, shared
// by every method and level, and a value's trials do not depend on the other values in its sweep.
TEST(Suite, OwnTrialsSweepsGiveEachValueItsOwnSeeds) {
  const std::string shared_text = R"({"seed": 5, "trials": 3, "methods": {"m1": [], "m2": []},
      "start": {"distribution": "sphere", "levels": [{"translation_mm": 1}, {"translation_mm": 2}]},
      "sweeps": [{"key": "object.organ.seed", "values": [0, 1, 2]}, {"key": "servo.gain", "values": [0.5, 0.7]}]})";
  const Suite shared = parse(shared_text);
  nlohmann::json own_root = nlohmann::json::parse(shared_text);
  own_root["sweeps"][0]["own_trials"] = true;
  own_root["scene"] = "asymmetric";
  const Suite own = suite_from_json(own_root, "s.json", ".");
  ASSERT_TRUE(own.sweeps[0].own_trials);
  ASSERT_FALSE(own.sweeps[1].own_trials);
  std::map<std::pair<int, nlohmann::json>, std::uint64_t> seed_of;  // (trial, organ) -> seed
  for (long job = 0; job < own.job_count(); ++job) {
    const JobKey k = own.job_key(job);
    EXPECT_EQ(shared.job_seed(k), trial_seed(5, k.trial));
    const nlohmann::json organ = own.sweep_values(k.sweep_cell)[0];
    const auto [it, inserted] = seed_of.emplace(std::make_pair(k.trial, organ), own.job_seed(k));
    // Every method, level and gain of (trial, organ) shares one seed...
    if (!inserted) {
      EXPECT_EQ(it->second, own.job_seed(k));
    }
  }
  // ...and the 3 trials x 3 organs are 9 different seeds.
  std::set<std::uint64_t> distinct;
  for (const auto& [key, seed] : seed_of) distinct.insert(seed);
  EXPECT_EQ(distinct.size(), 9u);
  // Organ 2 keeps its trials when organ 7 joins the sweep.
  own_root["sweeps"][0]["values"] = {2, 7};
  const Suite grown = suite_from_json(own_root, "s.json", ".");
  JobKey first_cell_of_organ_2;  // trial 1, method 0, level 0, organ 2, gain 0.5
  first_cell_of_organ_2.trial = 1;
  EXPECT_EQ(grown.job_seed(first_cell_of_organ_2), seed_of.at({1, nlohmann::json(2)}));
  EXPECT_NE(input_error_of([&] {
              nlohmann::json bad = own_root;
              bad["sweeps"][0]["own_trials"] = "yes";
              suite_from_json(bad, "s.json", ".");
            }).find("own_trials"),
            std::string::npos);
}

TEST(Suite, JobsAreTrialMajorAndRoundTrip) {
  const Suite s = parse(R"({"scenes": ["a", "b"], "trials": 4, "methods": {"m1": [], "m2": [], "m3": []},
                            "start": {"levels": [{"translation_mm": 1}, {"translation_mm": 2}]},
                            "sweeps": [{"key": "servo.gain", "values": [0.1, 0.2, 0.3]}, {"key": "x.y", "values": ["p", "q"]}]})");
  EXPECT_EQ(s.sweep_cell_count(), 6);
  EXPECT_EQ(s.cell_count(), 12);
  EXPECT_EQ(s.configuration_count(), 2 * 3 * 12);
  EXPECT_EQ(s.job_count(), 4 * 72);
  for (long job = 0; job < s.job_count(); ++job) {
    const JobKey k = s.job_key(job);
    EXPECT_EQ(s.job_index(k), job);
    EXPECT_EQ(k.trial, job / 72);
  }
  // The last sweep varies fastest.
  EXPECT_EQ(s.sweep_values(1), (std::vector<nlohmann::json>{0.1, "q"}));
  EXPECT_EQ(s.sweep_values(2), (std::vector<nlohmann::json>{0.2, "p"}));
  const JobKey k = s.job_key(s.job_count() - 1);
  EXPECT_EQ(s.configuration_overrides(k), (std::vector<std::string>{"servo.gain=0.3", "x.y=\"q\""}));
  // The fingerprint follows the content.
  EXPECT_EQ(s.fingerprint(), parse(s.raw.dump()).fingerprint());
  EXPECT_NE(s.fingerprint(), load_suite("domain").fingerprint());
}

double norm3(const nlohmann::json& v, int first) {
  return std::sqrt(std::pow(v[first].get<double>(), 2) + std::pow(v[first + 1].get<double>(), 2) +
                   std::pow(v[first + 2].get<double>(), 2));
}

TEST(Suite, StartDistributions) {
  const double deg = std::numbers::pi / 180;
  StartLevel l;
  l.translation_mm = 3, l.rotation_deg = 5;
  l.box_translation_mm = Eigen::Vector3d(1, 2, 3), l.box_rotation_deg = Eigen::Vector3d(4, 5, 6);
  l.speed_mm_s = 0.5, l.angular_speed_deg_s = 2, l.iterations = 50;
  l.scale = 2;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const StartDraw u = start_draw(trial_seed(3, i));
    const nlohmann::json sphere = start_fields(StartDistribution::sphere, l, u);
    EXPECT_EQ(sphere["mode"], "offset");
    EXPECT_NEAR(norm3(sphere["offset"], 0), 0.003, 1e-15);
    EXPECT_NEAR(norm3(sphere["offset"], 3), 5 * deg, 1e-15);
    for (int k = 0; k < 3; ++k) mean[k] += sphere["offset"][k].get<double>() / 0.003 / n;
    const nlohmann::json ball = start_fields(StartDistribution::ball, l, u);
    EXPECT_LE(norm3(ball["offset"], 0), 0.003 + 1e-15);
    EXPECT_LE(norm3(ball["offset"], 3), 5 * deg + 1e-15);
    const nlohmann::json box = start_fields(StartDistribution::box, l, u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(box["offset"][k].get<double>()), 1e-3 * l.box_translation_mm[k]);
      EXPECT_LE(std::abs(box["offset"][3 + k].get<double>()), deg * l.box_rotation_deg[k]);
    }
    const nlohmann::json v = start_fields(StartDistribution::velocity, l, u);
    EXPECT_EQ(v["mode"], "velocity");
    EXPECT_EQ(v["iterations"], 50);
    EXPECT_NEAR(norm3(v["velocity"], 0), 0.0005, 1e-15);
    EXPECT_NEAR(norm3(v["velocity"], 3), 2 * deg, 1e-15);
    SceneStart scene;
    scene.velocity = true;
    scene.offset << 0.001, 0, 0, 0, 0.02, 0;
    const nlohmann::json around = start_fields(StartDistribution::around_scene, l, u, scene);
    EXPECT_EQ(around["mode"], "velocity");
    EXPECT_NEAR(norm3(around["velocity"], 0), 0.002, 1e-15);
    EXPECT_NEAR(norm3(around["velocity"], 3), 0.04, 1e-15);
  }
  EXPECT_LT(mean.norm(), 0.05);  // directions uniform on the sphere: no bias
  EXPECT_TRUE(start_fields(StartDistribution::scene, l, start_draw(1)).empty());
}

}  // namespace
}  // namespace usvs::bench
