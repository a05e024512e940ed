#include "bench/loop/episode_result.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <set>
#include <string>
#include <vector>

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
  EXPECT_STREQ(outcome_name(Outcome::imprecise), "imprecise");
  std::set<std::string> outcomes;
  for (int k = 0; k <= static_cast<int>(Outcome::imprecise); ++k)
    EXPECT_TRUE(outcomes.insert(outcome_name(static_cast<Outcome>(k))).second) << k;
}

// Each score names its own member: set every field to a value of its own, then each reads back
// its value (two fields on one member, or a getter reading another's, fail here), and the names
// are distinct words.
TEST(EpisodeResult, EveryScoreFieldReadsAndWritesItsOwnMember) {
  const std::vector<ScoreField>& fields = score_fields();
  ASSERT_GE(fields.size(), 30u);
  EpisodeScores scores;
  for (size_t k = 0; k < fields.size(); ++k)
    fields[k].set(scores, fields[k].kind == ScoreKind::boolean ? 1.0 : static_cast<double>(k + 2));
  std::set<std::string> names;
  for (size_t k = 0; k < fields.size(); ++k) {
    const ScoreField& f = fields[k];
    EXPECT_EQ(f.get(scores), f.kind == ScoreKind::boolean ? 1.0 : static_cast<double>(k + 2)) << f.name;
    EXPECT_TRUE(names.insert(f.name).second) << f.name;
    EXPECT_GT(std::string(f.doc).size(), 2u) << f.name;
  }
  // The booleans are distinct members too: each set alone, only it reads true.
  for (const ScoreField& f : fields) {
    if (f.kind != ScoreKind::boolean) continue;
    EpisodeScores one;
    f.set(one, 1);
    for (const ScoreField& g : fields)
      if (g.kind == ScoreKind::boolean) EXPECT_EQ(g.get(one), &g == &f ? 1.0 : 0.0) << f.name << " " << g.name;
  }
  EXPECT_EQ(names.count("position_error_mm"), 1u);
  EXPECT_EQ(names.count("tracking_rms_mm"), 1u);
}

// A converged, observable episode 2 mm / 2 deg off its target: the true image there is the
// target's (0.002), though to first order it should differ by 0.05: another pose, same image.
EpisodeResult converged_at_another_pose() {
  EpisodeResult r;
  r.status = EpisodeStatus::converged;
  r.converged = true;
  r.pose_observable = true;
  r.position_error_mm = 2;
  r.rotation_error_deg = 2;
  r.true_image_error = 0.002;
  r.linear_image_error = 0.05;
  return r;
}

constexpr OutcomeThresholds kThresholds{.feature_tolerance = 1e-3, .same_image_within = 3};

TEST(EpisodeResult, AnotherPoseWithTheSameTrueImageIsAmbiguous) {
  EXPECT_EQ(classify_outcome(converged_at_another_pose(), kThresholds), Outcome::ambiguous);
}

TEST(EpisodeResult, ATrueImageOffTheTargetsIsImprecise) {
  EpisodeResult r = converged_at_another_pose();
  r.true_image_error = 3.1e-3;  // just over 3 x 1e-3: the sensed image converged, the true one did not
  EXPECT_EQ(classify_outcome(r, kThresholds), Outcome::imprecise);
  r.true_image_error = 2.9e-3;
  EXPECT_EQ(classify_outcome(r, kThresholds), Outcome::ambiguous);
  EXPECT_EQ(classify_outcome(r, {.feature_tolerance = 1e-3, .same_image_within = 2}), Outcome::imprecise);
}

TEST(EpisodeResult, APoseErrorTheTargetsImageBarelySeesIsImprecise) {
  EpisodeResult r = converged_at_another_pose();
  r.linear_image_error = 2.9e-3;  // L(s*) xi within 3 x 1e-3: the image cannot tell the two poses apart
  EXPECT_EQ(classify_outcome(r, kThresholds), Outcome::imprecise);
  r.linear_image_error = 3.1e-3;
  EXPECT_EQ(classify_outcome(r, kThresholds), Outcome::ambiguous);
}

TEST(EpisodeResult, UndefinedTrueImageDoesNotMakeAMissImprecise) {
  EpisodeResult r = converged_at_another_pose();
  r.true_image_error = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(classify_outcome(r, kThresholds), Outcome::ambiguous);
}

TEST(EpisodeResult, OutcomeOrderTrackedFailedUnobservableRecoveredBeforeTheMisses) {
  EpisodeResult r = converged_at_another_pose();
  r.position_error_mm = r.rotation_error_deg = 0.5;
  EXPECT_EQ(classify_outcome(r, {}), Outcome::recovered);
  r.pose_observable = false;
  EXPECT_EQ(classify_outcome(r, {}), Outcome::unobservable);
  r.converged = false;
  r.status = EpisodeStatus::max_iterations;
  EXPECT_EQ(classify_outcome(r, {}), Outcome::failed);
  r.status = EpisodeStatus::tracked;
  EXPECT_EQ(classify_outcome(r, {}), Outcome::tracked);
}

// An episode ended by its law's settled step (stop.settled_step_mm) did not converge in the image:
// its pose alone judges it, a rank-deficient L(s*) does not make it unobservable.
TEST(EpisodeResult, ASettledStepIsJudgedByItsPoseEvenWhenThePoseIsUnobservable) {
  EpisodeResult r = converged_at_another_pose();
  r.pose_observable = false;
  ASSERT_EQ(classify_outcome(r, kThresholds), Outcome::unobservable);
  r.step_settled = true;
  EXPECT_EQ(classify_outcome(r, kThresholds), classify_outcome(converged_at_another_pose(), kThresholds));
  EXPECT_NE(classify_outcome(r, kThresholds), Outcome::unobservable);
  r.position_error_mm = r.rotation_error_deg = 0.5 * std::min(kThresholds.position_mm, kThresholds.rotation_deg);
  EXPECT_EQ(classify_outcome(r, kThresholds), Outcome::recovered);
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
