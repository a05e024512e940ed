// Episode logs: DIR/trace.csv (one row per iteration) and DIR/summary.json. Numbers are written
// with 17 significant digits so the same seed gives byte-identical files.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "bench/loop/episode.h"
#include "bench/loop/scene.h"

namespace usvs::bench {

// The summary keys: converged, pose_recovered, status, reason, iterations, final_feature_error,
// position_error_mm, rotation_error_deg, wall_time_s, sim_time_s, realtime_factor,
// min_singular_value_at_target, ... plus the resolved scene.
nlohmann::json summary_json(const EpisodeResult& result, const SceneConfig& config);

// Writes DIR/trace.csv and DIR/summary.json (creating DIR). Throws InputError naming the file
// when it cannot be written.
void write_episode(const std::string& directory, const EpisodeResult& result, const SceneConfig& config);
void write_trace_csv(const std::string& path, const EpisodeResult& result, int joint_count);

}  // namespace usvs::bench
