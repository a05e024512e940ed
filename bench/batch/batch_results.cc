#include "bench/batch/batch_results.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "bench/scene/config_schema.h"
#include "bench/scene/json_fields.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

const char* const kStartNames[6] = {"start_tx", "start_ty", "start_tz", "start_rx", "start_ry", "start_rz"};

void put_text(std::string& line, const std::string& text) {
  line += ',';
  if (text.find_first_of(",\"\n\r") == std::string::npos) {
    line += text;
    return;
  }
  line += '"';
  for (char c : text) {
    if (c == '"') line += '"';
    line += c;
  }
  line += '"';
}

void put_number(std::string& line, double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, ",%.17g", v);
  line += buffer;
}

// Splits one CSV line (RFC 4180 quoting). Returns false on an unterminated quote.
bool split_csv(const std::string& line, std::vector<std::string>& cells) {
  cells.clear();
  std::string cell;
  bool quoted = false;
  for (size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"') {
        if (k + 1 < line.size() && line[k + 1] == '"') cell += '"', ++k;
        else quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.push_back(std::move(cell));
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(std::move(cell));
  return !quoted;
}

struct CellReader {
  const std::vector<std::string>& cells;
  const std::string& file;
  long line_number;
  size_t next = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file, "line " + std::to_string(line_number),
                     "'" + (next - 1 < cells.size() ? cells[next - 1] : std::string()) + "'", what);
  }
  const std::string& text() { return cells[next++]; }
  double number() {
    const std::string& s = text();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0') fail("a number");
    return v;
  }
  long long integer() {
    const std::string& s = text();
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0') fail("an integer");
    return v;
  }
  std::uint64_t unsigned64() {
    const std::string& s = text();
    char* end = nullptr;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || s[0] == '-') fail("an unsigned integer");
    return v;
  }
  bool boolean() {
    const std::string& s = text();
    if (s == "1" || s == "true") return true;
    if (s == "0" || s == "false") return false;
    fail("true or false");
  }
};

}  // namespace

Shard parse_shard(const std::string& text, const std::string& field) {
  Shard s;
  const auto slash = text.find('/');
  char* end = nullptr;
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    // Named halves: strtol's end pointer must point into a string that is still alive.
    const std::string index_text = text.substr(0, slash), count_text = text.substr(slash + 1);
    s.index = static_cast<int>(std::strtol(index_text.c_str(), &end, 10));
    ok = *end == '\0';
    s.count = static_cast<int>(std::strtol(count_text.c_str(), &end, 10));
    ok = ok && *end == '\0' && s.count >= 1 && s.index >= 0 && s.index < s.count;
  }
  if (!ok) throw InputError("command line", field, "'" + text + "'", "K/N with 0 <= K < N, e.g. 0/4");
  return s;
}

std::string sweep_text(const nlohmann::json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

TrialRow job_row(const Suite& suite, long job) {
  TrialRow r;
  const JobKey key = suite.job_key(job);
  r.job = job;
  r.trial = key.trial;
  r.seed = suite.job_seed(key);
  r.scene = suite.scenes[key.scene];
  r.method = suite.methods[key.method].name;
  r.level = key.level;
  r.level_label = suite.levels[key.level].label(suite.distribution);
  r.tracking_suite = suite.tracking;
  for (const nlohmann::json& v : suite.sweep_values(key.sweep_cell)) r.sweep.push_back(sweep_text(v));
  return r;
}

namespace {

#define USVS_TEXT_COLUMN(member)                                                          \
  .get_text = [](const TrialRow& r) -> const std::string& { return r.member; },            \
  .set_text = [](TrialRow& r, const std::string& v) { r.member = v; }

std::vector<ResultColumn> make_result_columns() {
  const auto score_column = [](const ScoreField& f) {
    const ColumnKind kind = f.kind == ScoreKind::boolean   ? ColumnKind::boolean
                            : f.kind == ScoreKind::integer ? ColumnKind::integer
                                                           : ColumnKind::number;
    return ResultColumn{.name = f.name, .kind = kind, .tracking = f.tracking, .doc = f.doc, .get = f.get, .set = f.set};
  };
  std::vector<ResultColumn> columns;
  for (const ScoreField& f : score_fields())
    if (f.in_results && f.kind == ScoreKind::boolean) columns.push_back(score_column(f));
  columns.push_back({.name = "outcome", .kind = ColumnKind::text, .tracking = false,
                     .doc = "recovered, unobservable, imprecise, ambiguous, tracked, or the failure's status", USVS_TEXT_COLUMN(outcome)});
  columns.push_back({.name = "status", .kind = ColumnKind::text, .tracking = false,
                     .doc = "how the episode ended (bench/loop/episode_result.h)", USVS_TEXT_COLUMN(status)});
  columns.push_back({.name = "reason", .kind = ColumnKind::text, .tracking = false, .doc = "the status in words",
                     USVS_TEXT_COLUMN(reason)});
  for (const ScoreField& f : score_fields())
    if (f.in_results && f.kind != ScoreKind::boolean) columns.push_back(score_column(f));
  return columns;
}

}  // namespace

const std::vector<ResultColumn>& result_columns() {
  static const std::vector<ResultColumn> columns = make_result_columns();
  return columns;
}

std::string results_header(const Suite& suite) {
  std::string h = "job,trial,seed,scene,method,level,level_label";
  for (const SuiteSweep& s : suite.sweeps) put_text(h, s.key);
  for (const char* n : kStartNames) h += std::string(",") + n;
  h += ",start_translation_mm,start_rotation_deg";
  for (const ResultColumn& c : result_columns())
    if (!c.tracking || suite.tracking) h += std::string(",") + c.name;
  return h;
}

std::string format_row(const TrialRow& r) {
  std::string line = std::to_string(r.job) + "," + std::to_string(r.trial) + "," + std::to_string(r.seed);
  put_text(line, r.scene);
  put_text(line, r.method);
  line += "," + std::to_string(r.level);
  put_text(line, r.level_label);
  for (const std::string& v : r.sweep) put_text(line, v);
  for (int k = 0; k < 6; ++k) put_number(line, r.start[k]);
  put_number(line, r.start_translation_mm);
  put_number(line, r.start_rotation_deg);
  for (const ResultColumn& c : result_columns()) {
    if (c.tracking && !r.tracking_suite) continue;
    switch (c.kind) {
      case ColumnKind::number: put_number(line, c.get(r)); break;
      case ColumnKind::integer: line += "," + std::to_string(static_cast<long long>(c.get(r))); break;
      case ColumnKind::boolean: line += c.get(r) != 0 ? ",1" : ",0"; break;
      case ColumnKind::text: put_text(line, c.get_text(r)); break;
    }
  }
  return line;
}

TrialRow parse_row(const std::string& line, const Suite& suite, const std::string& file, long line_number) {
  std::vector<std::string> cells;
  size_t expected = 7 + suite.sweeps.size() + 6 + 2;
  for (const ResultColumn& column : result_columns()) expected += !column.tracking || suite.tracking;
  if (!split_csv(line, cells) || cells.size() != expected)
    throw InputError(file, "line " + std::to_string(line_number), "'" + line.substr(0, 80) + "'",
                     "a row of " + std::to_string(expected) + " comma-separated cells");
  CellReader c{cells, file, line_number};
  TrialRow r;
  r.job = static_cast<long>(c.integer());
  if (r.job < 0 || r.job >= suite.job_count()) c.fail("a job number in [0, " + std::to_string(suite.job_count()) + ")");
  const JobKey key = suite.job_key(r.job);
  r.trial = static_cast<int>(c.integer());
  if (r.trial != key.trial) c.fail("trial " + std::to_string(key.trial) + " of job " + std::to_string(r.job));
  r.seed = c.unsigned64();
  if (r.seed != suite.job_seed(key)) c.fail("the seed of job " + std::to_string(r.job));
  r.scene = c.text();
  if (r.scene != suite.scenes[key.scene]) c.fail("scene " + suite.scenes[key.scene] + " for job " + std::to_string(r.job));
  r.method = c.text();
  if (r.method != suite.methods[key.method].name)
    c.fail("method " + suite.methods[key.method].name + " for job " + std::to_string(r.job));
  r.level = static_cast<int>(c.integer());
  if (r.level != key.level) c.fail("level " + std::to_string(key.level) + " for job " + std::to_string(r.job));
  r.level_label = c.text();
  const std::string level_label = suite.levels[key.level].label(suite.distribution);
  if (r.level_label != level_label) c.fail("level label '" + level_label + "' for job " + std::to_string(r.job));
  const std::vector<nlohmann::json> values = suite.sweep_values(key.sweep_cell);
  for (size_t s = 0; s < suite.sweeps.size(); ++s) {
    r.sweep.push_back(c.text());
    if (r.sweep.back() != sweep_text(values[s])) c.fail(suite.sweeps[s].key + " = " + sweep_text(values[s]));
  }
  for (int k = 0; k < 6; ++k) r.start[k] = c.number();
  r.start_translation_mm = c.number();
  r.start_rotation_deg = c.number();
  r.tracking_suite = suite.tracking;
  for (const ResultColumn& column : result_columns()) {
    if (column.tracking && !r.tracking_suite) continue;
    switch (column.kind) {
      case ColumnKind::number: column.set(r, c.number()); break;
      case ColumnKind::integer: column.set(r, static_cast<double>(c.integer())); break;
      case ColumnKind::boolean: column.set(r, c.boolean()); break;
      case ColumnKind::text: column.set_text(r, c.text()); break;
    }
  }
  return r;
}

ResultsFile read_results(const std::string& path, const Suite& suite) {
  ResultsFile out;
  std::ifstream in(path, std::ios::binary);
  if (!in) return out;
  out.exists = true;
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const size_t last_newline = text.rfind('\n');
  if (last_newline == std::string::npos) {  // not even a whole header
    out.partial_tail = !text.empty();
    return out;
  }
  out.complete_bytes = last_newline + 1;
  out.partial_tail = out.complete_bytes < text.size();
  size_t begin = 0;
  long line_number = 0;
  while (begin < out.complete_bytes) {
    const size_t end = text.find('\n', begin);
    std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_number == 1) {
      if (line != results_header(suite))
        throw InputError(path, "header", "'" + line.substr(0, 120) + "'",
                         "the columns of suite " + suite.name + ": " + results_header(suite));
      continue;
    }
    if (line.empty()) continue;
    out.rows.push_back(parse_row(line, suite, path, line_number));
  }
  return out;
}

void sort_rows(const Suite&, std::vector<TrialRow>& rows) {
  std::sort(rows.begin(), rows.end(), [](const TrialRow& a, const TrialRow& b) { return a.job < b.job; });
}

void write_results(const std::string& path, const Suite& suite, const std::vector<TrialRow>& rows) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(temporary, "results", "", "a writable file");
    out << results_header(suite) << '\n';
    for (const TrialRow& r : rows) out << format_row(r) << '\n';
    out.flush();
    if (!out) throw InputError(temporary, "results", "", "a writable file (write failed)");
  }
  fs::rename(temporary, path);
}

nlohmann::json manifest_json(const Suite& suite, const Shard& shard) {
  return {{"format", 1},
          {"suite_name", suite.name},
          {"source", fs::absolute(suite.source).lexically_normal().string()},
          {"fingerprint", suite.fingerprint()},
          {"shard", {{"index", shard.index}, {"count", shard.count}}},
          {"jobs_total", suite.job_count()},
          {"suite", suite.raw}};
}

Manifest read_manifest(const std::string& path) {
  const nlohmann::json root = read_json_file(path);
  const JsonFields f(root, path);
  if (f.integer("format", 0, 1, 1) != 1) throw InputError(path, "format", "", "1");
  f.text("suite_name", "");
  const std::string source = f.text("source", "");
  const std::string fingerprint = f.text("fingerprint", "");
  const JsonFields shard = f.object("shard");
  Manifest m;
  m.shard.count = shard.integer("count", 1, 1, 1000000000);
  m.shard.index = shard.integer("index", 0, 0, m.shard.count - 1);
  shard.finish();
  const auto* raw = f.value("suite");
  if (!raw) throw InputError(path, "suite", "", "the suite as run");
  f.number("jobs_total", 0, 0, 1e18);
  f.finish();
  m.suite = suite_from_json(*raw, source, fs::path(source).parent_path().string());
  m.fingerprint = m.suite.fingerprint();
  if (!fingerprint.empty() && fingerprint != m.fingerprint)
    throw InputError(path, "fingerprint", fingerprint, "the fingerprint of its suite (" + m.fingerprint + ")");
  return m;
}

}  // namespace usvs::bench
