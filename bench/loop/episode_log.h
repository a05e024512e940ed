// Episode logs: DIR/trace.csv (one row per iteration) and DIR/summary.json. Numbers are written
// with 17 significant digits so the same seed gives byte-identical files.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"

namespace usvs::bench {

// The summary keys: converged, pose_recovered, outcome, pose_observable,
// interaction_rank_at_target, status, reason, iterations, final_feature_error, position_error_mm,
// rotation_error_deg, observable_position_error_mm, observable_rotation_error_deg,
// position_error_mm_last25, rotation_error_deg_last25, contour_error_position_mm,
// contour_error_rotation_deg (null when undefined), wall_time_s, sim_time_s, realtime_factor,
// min_singular_value_at_target, ... plus the resolved scene.
nlohmann::json summary_json(const EpisodeResult& result, const SceneConfig& config);

// One line for the console: "converged after 280 iterations (features converged); pose error
// 0.0013 mm, 0.0052 deg; pose recovered", the outcome said in words (for an unobservable pose,
// its rank and the observable error; for a failure, "failed").
std::string outcome_line(const EpisodeResult& result);

// Writes DIR/trace.csv and DIR/summary.json (creating DIR). Throws InputError naming the file
// when it cannot be written.
void write_episode(const std::string& directory, const EpisodeResult& result, const SceneConfig& config);
// The feature columns (s_, sd_, e_, p2_e_ ...) take the names of `set`'s slots (servo::feature_names).
void write_trace_csv(const std::string& path, const EpisodeResult& result, int joint_count,
                     const servo::FeatureSet& set);
// B-mode sensing only (rows with a snake_frame): DIR/contour.csv, a line per trace row,
// "row,frame,centre_x_um,centre_y_um,radii_10um": the snake's polar contour (TraceRow), the centre
// in micrometres and the radii, one per ray separated by spaces, in units of 10 micrometres (a
// thirtieth of the default pixel: it is for display), "-" where a ray has no edge. write_episode
// writes it when any row has one and removes a stale one otherwise.
void write_contour_csv(const std::string& path, const EpisodeResult& result);

}  // namespace usvs::bench
