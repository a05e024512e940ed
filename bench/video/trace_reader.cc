#include "bench/video/trace_reader.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

const char* const kTwistNames[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
const char* const kPoseNames[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

struct Where {
  const std::string& source;
  int line;
  std::string file() const { return source + ":" + std::to_string(line); }
};

std::string column_label(int column, const std::string& name) {
  return "column " + std::to_string(column + 1) + " '" + name + "'";
}

double parse_number(const std::string& text, const Where& where, int column, const std::string& name) {
  double value = 0;
  const char* begin = text.data();
  const char* end = begin + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw InputError(where.file(), column_label(column, name), "'" + text + "'", "a number");
  }
  return value;
}

int parse_integer(const std::string& text, const Where& where, int column, const std::string& name) {
  int value = 0;
  const char* begin = text.data();
  const char* end = begin + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw InputError(where.file(), column_label(column, name), "'" + text + "'", "an integer");
  }
  return value;
}

// A numeric column and where its value goes.
struct NumericColumn {
  int column;
  std::string name;
  std::function<void(TraceRow&, double)> store;
};

}  // namespace

std::vector<TraceRow> parse_trace_csv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  auto next_line = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  if (!next_line() || line.empty()) {
    throw InputError(source + ":1", "header", "", "the trace.csv header (iteration,phase,time,...)");
  }
  const std::vector<std::string> header = split(line);
  std::map<std::string, int> index;
  for (int c = 0; c < static_cast<int>(header.size()); ++c) {
    if (!index.emplace(header[c], c).second) {
      throw InputError(source + ":1", column_label(c, header[c]), "", "each column name once");
    }
  }
  auto find = [&](const std::string& name, bool required) -> int {
    const auto it = index.find(name);
    if (it != index.end()) return it->second;
    if (required) throw InputError(source + ":1", "header", "", "a column '" + name + "'");
    return -1;
  };

  const int iteration_column = find("iteration", true);
  const int phase_column = find("phase", true);
  std::vector<NumericColumn> numeric;
  auto bind = [&](const std::string& name, bool required, std::function<void(TraceRow&, double)> store) {
    const int c = find(name, required);
    if (c >= 0) numeric.push_back({c, name, std::move(store)});
  };
  bind("time", true, [](TraceRow& r, double v) { r.time = v; });
  // The feature columns carry the names of the episode's feature set (servo::feature_names): the
  // set whose orientation slot's column is there (the angle form's when neither is).
  const std::array<const char*, servo::kFeatureCount>* slot_names = &servo::feature_names(servo::FeatureSet{});
  for (servo::Orientation form : {servo::Orientation::angle, servo::Orientation::eccentricity_vector}) {
    const auto& names = servo::feature_names(servo::FeatureSet{servo::ShapeInvariants::paper, form});
    if (index.count("s_" + std::string(names[servo::kAlpha])) || index.count("e_" + std::string(names[servo::kAlpha])))
      slot_names = &names;
  }
  const auto& trace_feature_names = *slot_names;
  for (int k = 0; k < servo::kFeatureCount; ++k) {
    const std::string f = trace_feature_names[k];
    bind("s_" + f, false, [k](TraceRow& r, double v) { r.s[k] = v; });
    bind("sd_" + f, false, [k](TraceRow& r, double v) { r.s_desired[k] = v; });
    bind("e_" + f, false, [k](TraceRow& r, double v) { r.error[k] = v; });
  }
  for (int k = 0; k < 6; ++k) {
    bind(std::string("vc_") + kTwistNames[k], false, [k](TraceRow& r, double v) { r.v_command[k] = v; });
    bind(std::string("va_") + kTwistNames[k], false, [k](TraceRow& r, double v) { r.v_achieved[k] = v; });
    bind(std::string("pose_") + kPoseNames[k], true, [k](TraceRow& r, double v) { r.pose[k] = v; });
    // A moving object's pose in the world (object.motion), for the video to move it.
    bind(std::string("object_") + kPoseNames[k], false, [k](TraceRow& r, double v) { r.object_pose[k] = v; });
  }
  int joints = 0;
  while (index.count("q" + std::to_string(joints + 1))) ++joints;
  if (joints == 0) throw InputError(source + ":1", "header", "", "joint columns q1, q2, ...");
  for (int j = 0; j < joints; ++j) {
    bind("q" + std::to_string(j + 1), true, [j](TraceRow& r, double v) { r.joints[j] = v; });
  }
  bind("position_error_mm", false, [](TraceRow& r, double v) { r.position_error_mm = v; });
  bind("rotation_error_deg", false, [](TraceRow& r, double v) { r.rotation_error_deg = v; });
  bind("min_singular_value", false, [](TraceRow& r, double v) { r.min_singular_value = v; });
  bind("condition_number", false, [](TraceRow& r, double v) { r.condition_number = v; });
  // A multi-plane probe's further planes: p2_e_xg, ... (episode_log.h).
  int planes = 0;
  while (index.count("p" + std::to_string(planes + 2) + "_e_" + trace_feature_names[0])) ++planes;
  for (int p = 0; p < planes; ++p)
    for (int k = 0; k < servo::kFeatureCount; ++k)
      bind("p" + std::to_string(p + 2) + "_e_" + trace_feature_names[k], true,
           [p, k](TraceRow& r, double v) { r.plane_errors[p][k] = v; });

  std::vector<TraceRow> rows;
  while (next_line()) {
    if (line.empty()) continue;
    const Where where{source, line_number};
    const std::vector<std::string> fields = split(line);
    if (fields.size() != header.size()) {
      throw InputError(where.file(), "row", std::to_string(fields.size()) + " fields",
                       std::to_string(header.size()) + " fields, as in the header");
    }
    TraceRow row;
    row.s.setZero();
    row.s_desired.setZero();
    row.error.setZero();
    row.joints = Eigen::VectorXd::Zero(joints);
    row.plane_errors.assign(planes, servo::FeatureVector::Zero());
    row.iteration = parse_integer(fields[iteration_column], where, iteration_column, "iteration");
    row.phase = fields[phase_column];
    if (row.phase.empty()) {
      throw InputError(where.file(), column_label(phase_column, "phase"), "''", "a phase name (move_away, approach or servo)");
    }
    for (const NumericColumn& c : numeric) c.store(row, parse_number(fields[c.column], where, c.column, c.name));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<TraceRow> read_trace_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "trace", "", "a readable trace.csv (written by usvs run)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_trace_csv(text.str(), path);
}

void read_contour_csv(const std::string& path, std::vector<TraceRow>& trace) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "contour", "", "a readable contour.csv written by usvs run");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 || line.empty()) continue;  // the header
    const std::vector<std::string> fields = split(line);
    const Where where{path, number};
    if (fields.size() != 5)
      throw InputError(where.file(), "line", "'" + line.substr(0, 60) + "'",
                       "five fields: row,frame,centre_x_um,centre_y_um,radii_10um");
    const double row = parse_number(fields[0], where, 0, "row"), frame = parse_number(fields[1], where, 1, "frame");
    if (!(row >= 0 && row < static_cast<double>(trace.size())) || row != std::floor(row) || !(frame >= 0))
      throw InputError(where.file(), "column 1 'row'", fields[0],
                       "a trace row index below " + std::to_string(trace.size()) + " and a frame >= 0");
    TraceRow& r = trace[static_cast<std::size_t>(row)];
    r.snake_frame = static_cast<long>(frame);
    r.snake_centre = 1e-6 * Eigen::Vector2d(parse_number(fields[2], where, 2, "centre_x_um"),
                                            parse_number(fields[3], where, 3, "centre_y_um"));
    r.snake_radii.clear();
    std::istringstream radii(fields[4]);
    std::string radius;
    while (radii >> radius)
      r.snake_radii.push_back(radius == "-" ? std::numeric_limits<double>::quiet_NaN()
                                            : 1e-5 * parse_number(radius, where, 4, "radii_10um"));
  }
}

}  // namespace usvs::bench
