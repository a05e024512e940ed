#include "bench/loop/episode_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

const char* const kTwistNames[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
const char* const kPoseNames[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};

void put(std::string& line, double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, ",%.17g", v);
  line += buffer;
}

}  // namespace

void write_trace_csv(const std::string& path, const EpisodeResult& result, int joint_count, const servo::FeatureSet& set) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "trace", "", "a writable file");
  std::string header = "iteration,phase,time";
  for (const char* prefix : {"s_", "sd_", "e_"})
    for (const char* f : servo::feature_names(set)) header += std::string(",") + prefix + f;
  for (const char* prefix : {"vc_", "va_"})
    for (const char* v : kTwistNames) header += std::string(",") + prefix + v;
  for (const char* p : kPoseNames) header += std::string(",pose_") + p;
  for (int j = 0; j < joint_count; ++j) header += ",q" + std::to_string(j + 1);
  header += ",position_error_mm,rotation_error_deg,min_singular_value,condition_number,normal_error_median_deg,normal_error_p95_deg";
  // A moving object's pose in the world per image (its ground truth): after every other column.
  if (result.object_moving)
    for (const char* p : kPoseNames) header += std::string(",object_") + p;
  // B-mode sensing only: the polar snake's state per image.
  const bool snake = std::any_of(result.trace.begin(), result.trace.end(), [](const TraceRow& r) { return r.snake_iterations > 0; });
  if (snake) header += ",snake_status,snake_energy,snake_iterations,snake_lost_rays";
  // A multi-plane probe (probe.planes): each further plane's feature errors, named by its plane
  // (p2_e_xg: plane 2's xg - xg*; the probe's own plane is the e_ columns).
  size_t planes = 0;
  for (const TraceRow& r : result.trace) planes = std::max(planes, r.plane_errors.size());
  for (size_t p = 0; p < planes; ++p)
    for (const char* f : servo::feature_names(set)) header += ",p" + std::to_string(p + 2) + "_e_" + f;
  header += "\n";
  out << header;
  for (const TraceRow& r : result.trace) {
    std::string line = std::to_string(r.iteration) + "," + r.phase;
    put(line, r.time);
    for (const auto* v : {&r.s, &r.s_desired, &r.error})
      for (int k = 0; k < servo::kFeatureCount; ++k) put(line, (*v)[k]);
    for (const auto* v : {&r.v_command, &r.v_achieved, &r.pose})
      for (int k = 0; k < 6; ++k) put(line, (*v)[k]);
    for (int j = 0; j < joint_count; ++j) put(line, j < r.joints.size() ? r.joints[j] : 0.0);
    put(line, r.position_error_mm);
    put(line, r.rotation_error_deg);
    put(line, r.min_singular_value);
    put(line, r.condition_number);
    put(line, r.normal_error_median_deg);
    put(line, r.normal_error_p95_deg);
    if (result.object_moving)
      for (int k = 0; k < 6; ++k) put(line, r.object_pose[k]);
    if (snake) {
      line += "," + r.snake_status;
      put(line, r.snake_energy);
      line += "," + std::to_string(r.snake_iterations) + "," + std::to_string(r.snake_lost_rays);
    }
    for (size_t p = 0; p < planes; ++p)
      for (int k = 0; k < servo::kFeatureCount; ++k) put(line, p < r.plane_errors.size() ? r.plane_errors[p][k] : 0.0);
    line += '\n';
    out << line;
  }
  if (!out) throw InputError(path, "trace", "", "a writable file (write failed)");
}

nlohmann::json summary_json(const EpisodeResult& r, const SceneConfig& config) {
  nlohmann::json j;
  j["scene"] = config.name;
  j["seed"] = r.seed;
  j["outcome"] = outcome_name(r.outcome);
  j["status"] = status_name(r.status);
  j["reason"] = r.reason;
  for (const ScoreField& f : score_fields()) {
    if (f.tracking && !r.object_moving) continue;
    switch (f.kind) {
      case ScoreKind::boolean: j[f.name] = f.get(r) != 0; break;
      case ScoreKind::integer: j[f.name] = static_cast<long long>(f.get(r)); break;
      case ScoreKind::number: j[f.name] = f.get(r); break;
    }
  }
  if (config.registration.active())
    j["model_registration"] = {{"placement", std::vector<double>(r.model_placement.data(), r.model_placement.data() + 6)},
                               {"scale", r.model_scale}};
  if (config.law_features == LawFeatures::intensity && config.intensity.wide_parallel_offset > 0)
    j["intensity_refined_iteration"] = r.intensity_refined_iteration;
  if (config.settled_step > 0) j["step_settled"] = r.step_settled;
  if (config.model_search.active)
    j["model_search"] = {{"runs", r.model_search_runs},
                         {"converged", r.model_search_converged},
                         {"approach_images", r.approach_images},
                         {"approach_reached", r.approach_reached}};
  j["time_breakdown_s"] = {{"physics_and_control", r.time_physics_s},
                           {"sensing", r.time_sensing_s},
                           {"servo_law", r.time_servo_s}};
  // null when the episode failed before s* was learnt (at the target pose).
  nlohmann::json sd = nlohmann::json::object();
  for (int k = 0; k < servo::kFeatureCount; ++k)
    if (config.law.features[k]) sd[servo::feature_names(config.feature_set)[k]] = r.s_desired[k];
  j["s_desired"] = r.target_captured ? sd : nlohmann::json();
  j["config"] = config.to_json();
  if (r.target_drawn) {
    // The resolved scene holds the drawn target, so the saved episode renders and reloads as run;
    // the rule it came from is kept beside it.
    j["target_rule"] = j["config"]["target"];
    j["config"].erase("target");
    const servo::Vector6d t = servo::pose_to_vector(r.target);
    j["config"]["target_pose"] = std::vector<double>(t.data(), t.data() + 6);
  }
  if (!r.compensation_period_source.empty()) {
    j["compensation_period_s"] = r.compensation_period_s;
    j["compensation_period_source"] = r.compensation_period_source;
  }
  return j;
}

std::string outcome_line(const EpisodeResult& r) {
  char head[512];
  std::snprintf(head, sizeof head, "%s after %d iterations (%s); pose error %.4f mm, %.4f deg; ", status_name(r.status),
                r.iterations, r.reason.c_str(), r.position_error_mm, r.rotation_error_deg);
  char tail[256];
  switch (r.outcome) {
    case Outcome::recovered: std::snprintf(tail, sizeof tail, "pose recovered"); break;
    case Outcome::ambiguous:
      // The target's sensitivity tells a contour error's share from a second pose with the same image.
      std::snprintf(tail, sizeof tail,
                    "pose NOT recovered (ambiguous: the true image converged too, at another pose; a 0.1 mm contour "
                    "error moves this target's equilibrium by %.2f mm, %.2f deg RMS)",
                    r.contour_error_position_mm, r.contour_error_rotation_deg);
      break;
    case Outcome::imprecise:
      std::snprintf(tail, sizeof tail,
                    "pose NOT recovered (imprecise: off by what the image resolves; the true image differs from the "
                    "target's by %.3g, to first order by %.3g; a 0.1 mm contour error moves this target's equilibrium "
                    "by %.2f mm, %.2f deg RMS)",
                    r.true_image_error, r.linear_image_error, r.contour_error_position_mm, r.contour_error_rotation_deg);
      break;
    case Outcome::unobservable:
      std::snprintf(tail, sizeof tail,
                    "image converged, pose unobservable (L(s*) of rank %d of 6); observable error %.4f mm, %.4f deg",
                    r.interaction_rank_at_target, r.observable_position_error_mm, r.observable_rotation_error_deg);
      break;
    case Outcome::failed: std::snprintf(tail, sizeof tail, "failed"); break;
    case Outcome::tracked:
      std::snprintf(tail, sizeof tail,
                    "tracking RMS %.3f mm, %.3f deg (p95 %.3f mm, %.3f deg); a still probe: RMS %.3f mm, %.3f deg",
                    r.tracking.rms_mm, r.tracking.rms_deg, r.tracking.p95_mm, r.tracking.p95_deg,
                    r.tracking.still_rms_mm, r.tracking.still_rms_deg);
      break;
  }
  return std::string(head) + tail;
}

void write_contour_csv(const std::string& path, const EpisodeResult& result) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "contour", "", "a writable file");
  out << "row,frame,centre_x_um,centre_y_um,radii_10um\n";
  for (std::size_t i = 0; i < result.trace.size(); ++i) {
    const TraceRow& r = result.trace[i];
    if (r.snake_frame < 0 || r.snake_radii.empty()) continue;  // no image, or no snake on it
    out << i << ',' << r.snake_frame << ',' << std::lround(1e6 * r.snake_centre.x()) << ','
        << std::lround(1e6 * r.snake_centre.y()) << ',';
    for (std::size_t k = 0; k < r.snake_radii.size(); ++k) {
      if (k) out << ' ';
      if (std::isfinite(r.snake_radii[k])) out << std::lround(1e5 * r.snake_radii[k]);
      else out << '-';
    }
    out << '\n';
  }
}

void write_episode(const std::string& directory, const EpisodeResult& result, const SceneConfig& config) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw InputError(directory, "--out", "", "a directory that can be created (" + ec.message() + ")");
  const int joints = result.trace.empty() ? 6 : static_cast<int>(result.trace.front().joints.size());
  write_trace_csv(directory + "/trace.csv", result, joints, config.feature_set);
  const bool contours = std::any_of(result.trace.begin(), result.trace.end(), [](const TraceRow& r) { return r.snake_frame >= 0 && !r.snake_radii.empty(); });
  if (contours) write_contour_csv(directory + "/contour.csv", result);
  else std::filesystem::remove(directory + "/contour.csv", ec);
  const std::string path = directory + "/summary.json";
  std::ofstream out(path);
  if (!out) throw InputError(path, "summary", "", "a writable file");
  out << summary_json(result, config).dump(2) << "\n";
}

}  // namespace usvs::bench
