// Reads DIR/trace.csv (bench/loop/episode_log.h) back into TraceRows, e.g. to render a saved episode.
// The header decides: columns are found by name, in any order; columns it does not know are
// skipped. Required: iteration, phase, time, pose_tx..pose_rz and the joints q1..qN (N >= 1,
// numbered from 1 without gaps); the others (s_*, sd_*, e_*, vc_*, va_*, position_error_mm,
// rotation_error_deg, min_singular_value, condition_number) are zero when absent. Numbers are read
// exactly as written (17 significant digits round-trip; nan and inf included).
// Errors are usvs::InputError naming file:line, the column (number and name) and the value:
//   out/asymmetric/trace.csv:12: column 31 'pose_tx' = 'abc': expected a number
#pragma once

#include <string>
#include <vector>

#include "bench/loop/episode.h"

namespace usvs::bench {

std::vector<TraceRow> read_trace_csv(const std::string& path);

// The same from text already in memory; `source` names it in errors.
std::vector<TraceRow> parse_trace_csv(const std::string& text, const std::string& source);

// Reads DIR/contour.csv (bench/loop/episode_log.h write_contour_csv) into the rows' snake_frame and
// snake_contour. Errors name file:line and what was expected (a row index within the trace).
void read_contour_csv(const std::string& path, std::vector<TraceRow>& trace);

}  // namespace usvs::bench
