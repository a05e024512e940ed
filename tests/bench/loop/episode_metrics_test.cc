#include "bench/loop/episode_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace usvs::bench {
namespace {

TEST(EpisodeMetrics, PercentileIsTheNearestRank) {
  std::vector<double> v = {5, 1, 4, 2, 3};
  EXPECT_EQ(percentile_in_place(v, 0.5), 3);
  EXPECT_EQ(percentile_in_place(v, 0.0), 1);
  EXPECT_EQ(percentile_in_place(v, 1.0), 5);
  EXPECT_EQ(percentile_in_place(v, 0.95), 5);  // rank round(0.95 * 4) = 4
  EXPECT_EQ(percentile_in_place(v, 0.6), 3);   // rank round(2.4) = 2
  std::vector<double> empty;
  EXPECT_EQ(percentile_in_place(empty, 0.5), 0);
}

TEST(EpisodeMetrics, RootMeanSquare) {
  EXPECT_DOUBLE_EQ(root_mean_square({3, 4}), std::sqrt(12.5));
  EXPECT_EQ(root_mean_square({}), 0);
}

TEST(EpisodeMetrics, RecentPoseErrorsKeepTheLastOnes) {
  RecentPoseErrors recent(3);
  EXPECT_EQ(recent.mean_or({7, 8}), std::make_pair(7.0, 8.0));  // no servo image: the final errors
  for (int k = 1; k <= 5; ++k) recent.add(k, 10 * k);
  const auto [mm, deg] = recent.mean_or({0, 0});
  EXPECT_DOUBLE_EQ(mm, 4);    // (3 + 4 + 5) / 3
  EXPECT_DOUBLE_EQ(deg, 40);
}

TEST(EpisodeMetrics, TrackingMetricsOfKnownSamples) {
  TrackingRecorder recorder;
  recorder.add(1, 2, 0.3, 10, 20, 0.25);
  recorder.add(3, 4, 0.4, 30, 40, std::nullopt);  // the still probe lost the object here
  const TrackingMetrics m = recorder.metrics();
  EXPECT_EQ(m.samples, 2);
  EXPECT_DOUBLE_EQ(m.rms_mm, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(m.rms_deg, std::sqrt(10.0));
  EXPECT_DOUBLE_EQ(m.feature_rms, std::sqrt((0.09 + 0.16) / 2));
  EXPECT_DOUBLE_EQ(m.still_rms_mm, std::sqrt(500.0));
  EXPECT_DOUBLE_EQ(m.still_feature_rms, 0.5);  // one sample with |e|^2 = 0.25
  EXPECT_EQ(m.still_lost_frames, 1);
  EXPECT_EQ(m.p95_mm, 3);
  EXPECT_EQ(m.still_p95_deg, 40);
}

}  // namespace
}  // namespace usvs::bench
