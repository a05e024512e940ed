// Statistics of a batch: Wilson score intervals for success rates, percentiles, exact McNemar
// tests for paired method comparisons, and DIR/summary.json.
//
// Outcomes of a trial (exclusive, bench/loop/episode.h): recovered, unobservable (converged, L(s*)
// of rank < 6), imprecise (converged, full rank, pose off by the sensing's error or along motions
// the image barely sees), ambiguous (converged, full rank, pose off at another pose with the same
// image), failed (with its status and reason).
// A success is recovered or unobservable: the pose where the features can fix it, the image where
// they cannot (trial_succeeded), and each configuration says which (success_measure). The summary
// is a function of the suite and the rows alone, computed on the rows in job order, so any split
// of the work over threads, shards and resumed runs gives the same summary except under the keys
// about time ("timing", and the per-configuration keys whose names hold "wall" or "throughput").
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "bench/batch/batch_results.h"
#include "bench/batch/suite.h"

namespace usvs::bench {

struct Interval {
  double low = 0, high = 1;
};
constexpr double kZ95 = 1.959963984540054;  // the 97.5 % quantile of the standard normal
// Wilson score interval of k successes in n trials; [0, 1] for n = 0.
Interval wilson_interval(long successes, long trials, double z = kZ95);
// The p-quantile (p in [0, 1]) with linear interpolation between order statistics (numpy's
// default, Hyndman-Fan type 7); NaN for no values.
double percentile(std::vector<double> values, double p);
// Two-sided exact McNemar test: the binomial(b + c, 1/2) probability of a split at least as
// uneven as b : c of the discordant pairs. 1 when b + c = 0.
double mcnemar_exact_p(long b, long c);

// DIR/summary.json from the rows (any order: sorted canonically inside). `jobs_expected` is the
// number of jobs the run was to do (a shard's, or the suite's).
nlohmann::json summarize(const Suite& suite, std::vector<TrialRow> rows, long jobs_expected);

// The summary without what depends on time (for comparing runs).
nlohmann::json without_timing(const nlohmann::json& summary);

}  // namespace usvs::bench
