#include "bench/loop/episode_result.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace usvs::bench {
namespace {

// The names are results.csv's and summary.json's words: distinct, and stable for the scripts
// that read them.
TEST(EpisodeResult, StatusAndOutcomeNamesAreDistinctWords) {
  std::set<std::string> names;
  for (int k = 0; k <= static_cast<int>(EpisodeStatus::tracked); ++k)
    EXPECT_TRUE(names.insert(status_name(static_cast<EpisodeStatus>(k))).second) << k;
  EXPECT_EQ(names.count("?"), 0u);
  EXPECT_STREQ(status_name(EpisodeStatus::section_split), "section_split");
  EXPECT_STREQ(outcome_name(Outcome::ambiguous), "ambiguous");
}

TEST(EpisodeResult, OutcomeLabelNamesTheFailureItself) {
  EpisodeResult r;
  r.outcome = Outcome::failed;
  r.status = EpisodeStatus::out_of_view;
  EXPECT_EQ(outcome_label(r), "out_of_view");
  r.outcome = Outcome::recovered;
  r.status = EpisodeStatus::converged;
  EXPECT_EQ(outcome_label(r), "recovered");
}

}  // namespace
}  // namespace usvs::bench
