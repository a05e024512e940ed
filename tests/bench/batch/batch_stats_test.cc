#include "bench/batch/batch_stats.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/bench/batch/batch_fixture.h"

namespace usvs::bench {
namespace {

using namespace batch_testing;

TEST(BatchStats, WilsonIntervalMatchesKnownValues) {
  const Interval a = wilson_interval(8, 10);
  EXPECT_NEAR(a.low, 0.4902, 1e-4);
  EXPECT_NEAR(a.high, 0.9433, 1e-4);
  const Interval none = wilson_interval(0, 10);
  EXPECT_NEAR(none.low, 0, 1e-12);
  EXPECT_NEAR(none.high, 0.2775, 1e-4);
  const Interval all = wilson_interval(10, 10);
  EXPECT_NEAR(all.low, 0.7225, 1e-4);
  EXPECT_DOUBLE_EQ(all.high, 1);
  const Interval half = wilson_interval(50, 100);
  EXPECT_NEAR(half.low, 0.4038, 1e-4);
  EXPECT_NEAR(half.high, 0.5962, 1e-4);
  const Interval empty = wilson_interval(0, 0);
  EXPECT_EQ(empty.low, 0);
  EXPECT_EQ(empty.high, 1);
}

TEST(BatchStats, PercentilesInterpolateLinearly) {
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 0.95), 3.85);  // numpy.percentile([1,2,3,4], 95)
  EXPECT_DOUBLE_EQ(percentile({7}, 0.95), 7);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 0), 1);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 1), 4);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
}

TEST(BatchStats, McNemarExact) {
  EXPECT_DOUBLE_EQ(mcnemar_exact_p(0, 0), 1);
  EXPECT_NEAR(mcnemar_exact_p(0, 6), 2.0 / 64, 1e-12);
  EXPECT_NEAR(mcnemar_exact_p(5, 1), 2.0 * 7 / 64, 1e-12);
  EXPECT_DOUBLE_EQ(mcnemar_exact_p(3, 3), 1);
}

TEST(BatchStats, SummaryCountsOutcomesApartAndPairsMethods) {
  const Suite suite = tiny_suite();
  // Configuration 0 (current, level 0, gain 1) and 4 (desired, level 0, gain 1) for trials 0..2.
  std::vector<TrialRow> rows;
  auto add = [&](long job, bool converged, bool recovered, const std::string& status, const std::string& reason,
                 int iterations, double position) {
    TrialRow r;
    const JobKey k = suite.job_key(job);
    r.job = job, r.trial = k.trial, r.method = suite.methods[k.method].name, r.level = k.level;
    r.converged = converged, r.pose_recovered = recovered, r.status = status, r.reason = reason;
    r.pose_observable = true;
    r.outcome = recovered ? "recovered" : converged ? "ambiguous" : status;
    r.iterations = iterations, r.position_error_mm = position, r.wall_time_s = 0.5;
    rows.push_back(r);
  };
  const long C = suite.configuration_count();
  ASSERT_EQ(suite.job_key(4).method, 1);
  ASSERT_EQ(suite.job_key(4).cell, 0);
  add(0, true, true, "converged", "features converged", 100, 0.01);
  add(C, true, false, "converged", "features converged", 200, 2.0);      // ambiguous
  add(2 * C, false, false, "diverged", "grew", 50, 9.0);                 // failed
  add(4, true, true, "converged", "features converged", 120, 0.02);
  add(C + 4, true, true, "converged", "features converged", 130, 0.03);
  add(2 * C + 4, false, false, "out_of_view", "left", 10, 30.0);
  const nlohmann::json s = summarize(suite, rows, suite.job_count());
  EXPECT_FALSE(s["complete"].get<bool>());
  EXPECT_EQ(s["jobs_done"], 6);
  const nlohmann::json& c0 = s["configurations"][0];
  EXPECT_EQ(c0["method"], "current");
  EXPECT_EQ(c0["trials"], 3);
  EXPECT_EQ(c0["recovered"], 1);
  EXPECT_EQ(c0["ambiguous"], 1);
  EXPECT_EQ(c0["failed"], 1);
  EXPECT_EQ(c0["failures_by_status"]["diverged"], 1);
  EXPECT_EQ(c0["failures_by_reason"][0]["reason"], "grew");
  EXPECT_DOUBLE_EQ(c0["iterations"]["median"].get<double>(), 150);  // converged trials only
  EXPECT_DOUBLE_EQ(c0["position_error_mm"]["median"].get<double>(), 2.0);
  EXPECT_NEAR(c0["success_wilson95"][0].get<double>(), wilson_interval(1, 3).low, 1e-15);
  EXPECT_EQ(s["configurations"][1]["trials"], 0);
  EXPECT_TRUE(s["configurations"][1]["success_rate"].is_null());
  // Paired: trial 0 both, trial 1 only desired, trial 2 neither.
  const nlohmann::json& p = s["paired"][0];
  EXPECT_EQ(p["method_a"], "current");
  EXPECT_EQ(p["both"], 1);
  EXPECT_EQ(p["only_b"], 1);
  EXPECT_EQ(p["neither"], 1);
  EXPECT_EQ(s["totals"]["trials"], 6);
  EXPECT_EQ(s["by_method"][1]["recovered"], 2);
  // Row order does not matter; time is set apart.
  std::reverse(rows.begin(), rows.end());
  for (TrialRow& r : rows) r.wall_time_s = 3;
  const nlohmann::json t = summarize(suite, rows, suite.job_count());
  EXPECT_NE(s, t);
  EXPECT_EQ(without_timing(s), without_timing(t));
}

// A scene whose L(s*) has rank < 6 succeeds on the image: its converged trials count once, as
// unobservable, and the configuration says its success rate measures image convergence.
TEST(BatchStats, UnobservableTrialsCountOnceAsImageConvergence) {
  const Suite suite = tiny_suite();
  std::vector<TrialRow> rows;
  auto add = [&](long job, const std::string& outcome, bool observable) {
    TrialRow r;
    const JobKey k = suite.job_key(job);
    r.job = job, r.trial = k.trial, r.method = suite.methods[k.method].name, r.level = k.level;
    r.converged = outcome == "recovered" || outcome == "unobservable" || outcome == "ambiguous" || outcome == "imprecise";
    r.pose_recovered = outcome == "recovered";
    r.status = r.converged ? "converged" : outcome;
    r.outcome = outcome, r.pose_observable = observable;
    r.observable_position_error_mm = r.converged ? 0.1 : 5;
    r.position_error_mm = 3;  // far off: the free direction
    rows.push_back(r);
  };
  const long C = suite.configuration_count();
  add(0, "unobservable", false);
  add(C, "unobservable", false);
  add(2 * C, "max_iterations", false);
  // Configuration 4: one observable and one unobservable trial (random targets could do that).
  add(4, "recovered", true);
  add(C + 4, "unobservable", false);
  add(2 * C + 4, "imprecise", true);
  const nlohmann::json s = summarize(suite, rows, suite.job_count());
  const nlohmann::json& c0 = s["configurations"][0];
  EXPECT_EQ(c0["unobservable"], 2);
  EXPECT_EQ(c0["recovered"], 0);
  EXPECT_EQ(c0["ambiguous"], 0);
  EXPECT_EQ(c0["failed"], 1);
  EXPECT_EQ(c0["success_measure"], "image_converged");
  EXPECT_DOUBLE_EQ(c0["success_rate"].get<double>(), 2.0 / 3.0);
  EXPECT_EQ(c0["failures_by_status"]["max_iterations"], 1);
  EXPECT_DOUBLE_EQ(c0["observable_position_error_mm"]["median"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(c0["position_error_mm"]["median"].get<double>(), 3);
  const nlohmann::json& c4 = s["configurations"][4];
  EXPECT_EQ(c4["success_measure"], "mixed");
  EXPECT_EQ(c4["imprecise"], 1);  // converged, but not a success
  EXPECT_DOUBLE_EQ(c4["success_rate"].get<double>(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(c4["imprecise_rate"].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(s["configurations"][1]["success_measure"], "pose_recovered");  // no trials: the default
  // No trial counted twice: the classes add up to the trials.
  const nlohmann::json& total = s["totals"];
  EXPECT_EQ(total["recovered"].get<long>() + total["unobservable"].get<long>() + total["imprecise"].get<long>() +
                total["ambiguous"].get<long>() + total["failed"].get<long>(),
            total["trials"].get<long>());
}

}  // namespace
}  // namespace usvs::bench
