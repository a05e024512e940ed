#include "bench/batch/batch_results.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/bench/batch/batch_fixture.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

using namespace batch_testing;

TEST(BatchResults, ShardsAreContiguousBalancedAndCoverEveryJobOnce) {
  for (long jobs : {0L, 1L, 7L, 24L, 1000L})
    for (int count : {1, 2, 3, 5, 16}) {
      long next = 0;
      for (int k = 0; k < count; ++k) {
        const Shard s{k, count};
        EXPECT_EQ(s.first_job(jobs), next);
        const long size = s.end_job(jobs) - s.first_job(jobs);
        EXPECT_LE(std::abs(size - jobs / count), 1);
        next = s.end_job(jobs);
      }
      EXPECT_EQ(next, jobs);
    }
  EXPECT_EQ(parse_shard("2/5"), (Shard{2, 5}));
  for (const char* bad : {"5/5", "-1/3", "1", "a/b", "1/0", "/3", "1/"}) {
    try {
      parse_shard(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--shard"), std::string::npos);
    }
  }
}

TrialRow sample_row(const Suite& suite, long job) {
  TrialRow r = job_row(suite, job);
  r.start << 0.1, -0.2, 1.0 / 3, 1e-300, -0.0, 2;
  r.start_translation_mm = 3.25;
  r.status = "diverged";
  r.reason = "feature error 0.5, \"big\", grew";
  r.iterations = 17;
  r.final_feature_error = 0.1 + 0.2;
  r.position_error_mm = 0.5, r.position_error_mm_last25 = 0.7;
  r.rotation_error_deg = 0.25, r.rotation_error_deg_last25 = 1.0 / 7;
  r.contour_error_position_mm = 0.375, r.contour_error_rotation_deg = 2.0 / 3;
  r.wall_time_s = 0.125;
  return r;
}

// results.csv's outcome columns are a contract (scripts read them by name, and a resumed run
// checks the header): these names in this order after the start columns, and a tracking suite's
// ten more at the end.
TEST(BatchResults, OutcomeColumnsAreTheContractsNamesInOrder) {
  Suite suite = tiny_suite();
  const std::string plain =
      "converged,pose_recovered,pose_observable,outcome,status,reason,iterations,final_feature_error,"
      "position_error_mm,rotation_error_deg,observable_position_error_mm,observable_rotation_error_deg,"
      "position_error_mm_last25,rotation_error_deg_last25,contour_error_position_mm,contour_error_rotation_deg,"
      "true_image_error,linear_image_error,sim_time_s,wall_time_s";
  const std::string tracking =
      ",tracking_samples,tracking_rms_mm,tracking_rms_deg,tracking_p95_mm,tracking_p95_deg,tracking_feature_rms,"
      "still_probe_rms_mm,still_probe_rms_deg,still_probe_p95_mm,still_probe_p95_deg";
  const auto outcome_columns = [](const std::string& header) {
    const std::string start = ",start_rotation_deg,";
    const size_t at = header.find(start);
    return at == std::string::npos ? std::string() : header.substr(at + start.size());
  };
  EXPECT_EQ(outcome_columns(results_header(suite)), plain);
  suite.tracking = true;
  EXPECT_EQ(outcome_columns(results_header(suite)), plain + tracking);
}

TEST(BatchResults, RowsRoundTripExactlyWithQuoting) {
  const Suite suite = tiny_suite();
  const TrialRow r = sample_row(suite, 13);
  const std::string line = format_row(r);
  EXPECT_NE(line.find("\"feature error 0.5, \"\"big\"\", grew\""), std::string::npos);
  const TrialRow back = parse_row(line, suite, "r.csv", 2);
  EXPECT_EQ(format_row(back), line);
  EXPECT_EQ(back.reason, r.reason);
  EXPECT_EQ(back.start, r.start);
  EXPECT_EQ(back.final_feature_error, 0.1 + 0.2);
  EXPECT_EQ(back.position_error_mm_last25, 0.7);  // each column read back into its own field
  EXPECT_EQ(back.rotation_error_deg_last25, 1.0 / 7);
  EXPECT_EQ(back.contour_error_position_mm, 0.375);
  EXPECT_EQ(back.contour_error_rotation_deg, 2.0 / 3);
  EXPECT_EQ(back.position_error_mm, 0.5);
  // A row that does not belong to the suite names the line.
  TrialRow wrong = r;
  wrong.method = "other";
  try {
    parse_row(format_row(wrong), suite, "r.csv", 9);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv: line 9"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_row(line.substr(0, line.size() / 2), suite, "r.csv", 3), InputError);
}

TEST(BatchResults, ReadsBackAndReportsAPartialLastLine) {
  const Suite suite = tiny_suite();
  const auto dir = scratch("partial");
  const std::string path = (dir / "results.csv").string();
  std::vector<TrialRow> rows = {sample_row(suite, 5), sample_row(suite, 2), sample_row(suite, 1)};
  write_results(path, suite, rows);
  const std::string half = format_row(sample_row(suite, 7)).substr(0, 30);
  std::ofstream(path, std::ios::app) << half;
  const ResultsFile f = read_results(path, suite);
  EXPECT_TRUE(f.exists);
  ASSERT_EQ(f.rows.size(), 3u);
  EXPECT_TRUE(f.partial_tail);
  EXPECT_EQ(f.complete_bytes + half.size(), std::filesystem::file_size(path));
  sort_rows(suite, rows);
  // Canonical order: configuration (job % configurations) first, then trial.
  const long c = suite.configuration_count();
  for (size_t k = 1; k < rows.size(); ++k)
    EXPECT_TRUE(rows[k - 1].job % c < rows[k].job % c ||
                (rows[k - 1].job % c == rows[k].job % c && rows[k - 1].job < rows[k].job));
  EXPECT_FALSE(read_results((dir / "none.csv").string(), suite).exists);
  // Another suite's header is an error.
  std::ofstream(dir / "other.csv") << "job,trial\n";
  EXPECT_THROW(read_results((dir / "other.csv").string(), suite), InputError);
}

TEST(BatchResults, ManifestRoundTrips) {
  const Suite suite = tiny_suite();
  const auto dir = scratch("manifest");
  std::ofstream(dir / "suite.json") << manifest_json(suite, Shard{1, 3}).dump(2);
  const Manifest m = read_manifest((dir / "suite.json").string());
  EXPECT_EQ(m.fingerprint, suite.fingerprint());
  EXPECT_EQ(m.shard, (Shard{1, 3}));
  EXPECT_EQ(m.suite.job_count(), suite.job_count());
  EXPECT_EQ(results_header(m.suite), results_header(suite));
}

}  // namespace
}  // namespace usvs::bench
