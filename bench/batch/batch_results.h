// The files of a batch run: DIR/results.csv (one row per finished trial, appended and flushed as
// trials finish) and DIR/suite.json (the manifest: the suite as run, its fingerprint and shard),
// read back for --resume, `usvs merge` and the summary.
//
// results.csv columns: job, trial, seed (an unsigned 64-bit integer: read it as uint64, e.g.
// pandas dtype={"seed": "uint64"}; a float or int64 column loses seeds above 2^53 or 2^63), scene,
// method, level, level_label, one column per sweep key (named by the key), start_tx start_ty
// start_tz start_rx start_ry start_rz (the nominal start offset in the target probe frame, t in m
// and theta*u in rad: the teleport offset, or for a velocity start exp(v * iterations / rate_hz)),
// start_translation_mm, start_rotation_deg, then the outcome columns of result_columns() below,
// each with its meaning. Numbers have 17 significant digits (they read back exactly); text is
// quoted as in RFC 4180 when it holds a comma, a quote or a line break.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/batch/suite.h"
#include "bench/loop/episode_result.h"
#include "servo/se3.h"

namespace usvs::bench {

// Shard `index` of `count`: the contiguous block of jobs [index * J / count, (index + 1) * J / count)
// of the trial-major job list (J jobs in all), so every shard gets J / count jobs (+-1) with an
// even mix of trials, methods, start levels and sweep cells.
struct Shard {
  int index = 0, count = 1;
  long first_job(long job_count) const { return static_cast<long>((static_cast<__int128>(job_count) * index) / count); }
  long end_job(long job_count) const { return static_cast<long>((static_cast<__int128>(job_count) * (index + 1)) / count); }
  bool operator==(const Shard&) const = default;
};
// "K/N" with 0 <= K < N. Throws InputError naming `field`.
Shard parse_shard(const std::string& text, const std::string& field = "--shard");

// One row of results.csv: the trial's identity and start, its outcome in words and the episode's
// scores (EpisodeScores: results.csv has the columns of those marked in_results).
struct TrialRow : EpisodeScores {
  long job = 0;
  int trial = 0;
  std::uint64_t seed = 0;
  std::string scene, method;
  int level = 0;
  std::string level_label;         // the start level in words, e.g. "3 mm, 5 deg"
  std::vector<std::string> sweep;  // one text per sweep key: a string value bare, others as JSON
  servo::Vector6d start = servo::Vector6d::Zero();
  double start_translation_mm = 0, start_rotation_deg = 0;
  std::string outcome = "failed";  // outcome_label of the episode; "error" when it threw
  std::string status, reason;
  bool tracking_suite = false;     // the row has the moving-target columns (ScoreField::tracking)
};

// The outcome columns of results.csv after the identity and start columns: the scores' booleans
// marked in_results (converged, pose_recovered, pose_observable), the outcome, status and reason in
// words, then the other scores marked in_results, in score_fields()'s order. The header,
// format_row, parse_row and Python's rows (usvs.bench) are made from this list.
enum class ColumnKind { number, integer, boolean, text };
struct ResultColumn {
  const char* name;
  ColumnKind kind;
  bool tracking;  // a tracking suite's column only
  const char* doc;
  // number, integer, boolean: the score (exact as a double); text: the row's words.
  double (*get)(const EpisodeScores&) = nullptr;
  void (*set)(EpisodeScores&, double) = nullptr;
  const std::string& (*get_text)(const TrialRow&) = nullptr;
  void (*set_text)(TrialRow&, const std::string&) = nullptr;
};
const std::vector<ResultColumn>& result_columns();

// A success: the pose recovered, or the image converged where the pose is unobservable
// (bench/batch/batch_stats.h).
inline bool trial_succeeded(const TrialRow& r) {
  return r.outcome == "recovered" || r.outcome == "unobservable" || r.outcome == "tracked";
}

// A sweep value as written in its results.csv column.
std::string sweep_text(const nlohmann::json& value);

// The row of job `job` with its identity filled in from the suite (job, trial, seed, scene,
// method, level, sweep values) and every outcome column at its default.
TrialRow job_row(const Suite& suite, long job);

std::string results_header(const Suite& suite);  // without the newline
std::string format_row(const TrialRow& row);     // without the newline
// Parses one line (no newline) of a results.csv of `suite`; throws InputError naming
// `file` and the line number when it has the wrong shape or does not belong to the suite.
TrialRow parse_row(const std::string& line, const Suite& suite, const std::string& file, long line_number);

struct ResultsFile {
  std::vector<TrialRow> rows;      // in file order
  std::uintmax_t complete_bytes = 0;  // the header and every whole row, up to the last newline
  bool partial_tail = false;       // bytes after the last newline (an interrupted write)
  bool exists = false;
};
// Reads DIR/results.csv; a partially written last line (no newline) is reported, not parsed.
// Throws InputError for a header of another suite or a malformed complete line.
ResultsFile read_results(const std::string& path, const Suite& suite);
// Canonical order: by job (trial-major: every configuration of trial 0, then of trial 1, ...).
void sort_rows(const Suite& suite, std::vector<TrialRow>& rows);
// Writes header + rows to `path` atomically (a temporary file renamed over it).
void write_results(const std::string& path, const Suite& suite, const std::vector<TrialRow>& rows);

// DIR/suite.json: {format, suite (as run, with trials resolved), source, fingerprint, shard
// {index, count}, jobs_total}.
nlohmann::json manifest_json(const Suite& suite, const Shard& shard);
struct Manifest {
  Suite suite;
  Shard shard;
  std::string fingerprint;
};
// Reads and re-validates DIR/suite.json. Throws InputError naming it.
Manifest read_manifest(const std::string& path);

}  // namespace usvs::bench
