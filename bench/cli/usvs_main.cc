// usvs: the command line. Thin by design: it parses arguments and calls the library functions
// that the tests and benchmarks call too. Every input error is one line on stderr naming the
// file, the field, the value and what was expected, and a non-zero exit.
#include <CLI/CLI.hpp>

#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <thread>

#include "bench/batch/batch.h"
#include "bench/batch/batch_command.h"
#include "bench/batch/suite.h"
#include "bench/scene/bundled_data.h"
#include "bench/scene/json_fields.h"
#include "bench/loop/episode.h"
#include "bench/loop/episode_log.h"
#include "bench/video/episode_video.h"
#include "bench/scene/pose_text.h"
#include "bench/scene/scene.h"
#include "bench/scene/scene_fields.h"
#include "bench/scene/target_rule.h"
#include "bench/cli/mesh_report.h"
#include "bench/cli/slice_report.h"
#include "bench/cli/target_search.h"
#include "sim/imaging/imager.h"
#include "sim/core/input_error.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"
#include "sim/mesh/organ_shape.h"
#include "sim/mesh/shape_families.h"
#include "sim/imaging/bmode.h"
#include "sim/render/png_file.h"

namespace {

using namespace usvs;

// A mesh far larger or smaller than the probe's field of view is most often one in other units
// than the scale given: the warning says what scale the numbers suggest ("" when none is odd).
std::string units_warning(const std::string& name, double size, double view, double scale) {
  char text[512];
  if (size > 20 * view)
    std::snprintf(text, sizeof text,
                  "%s: the mesh is %.3g m across at --mesh-scale %g, the probe's field of view %.3g m: a mesh in "
                  "millimetres? try --mesh-scale %g", name.c_str(), size, scale, view, scale * 1e-3);
  else if (size < view / 200)
    std::snprintf(text, sizeof text,
                  "%s: the mesh is %.3g m across at --mesh-scale %g, the probe's field of view %.3g m: a mesh in "
                  "metres read as millimetres? try --mesh-scale %g", name.c_str(), size, scale, view, scale * 1e3);
  else
    return "";
  return text;
}

int slice_command(const std::string& mesh_path, double scale, const std::string& pose_text,
                  const std::string& png_path, const sim::ProbeGeometry& probe, const std::string& bmode_path,
                  std::uint64_t bmode_seed, const sim::BmodeParameters& bmode_parameters) {
  const Eigen::Isometry3d X_OS = bench::parse_pose(pose_text, "command line", "--pose");
  // Each stage timed, so that a user with a CT-sized mesh sees where the start-up goes.
  using Clock = std::chrono::steady_clock;
  const auto seconds_since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  auto start = Clock::now();
  sim::TriangleMesh loaded = sim::load_mesh(mesh_path, {.scale = scale});
  const double read_s = seconds_since(start);
  start = Clock::now();
  const sim::SlicingMesh mesh(std::move(loaded), mesh_path);
  const double validate_s = seconds_since(start);
  start = Clock::now();
  const sim::MeshSlicer slicer(mesh);
  const double index_s = seconds_since(start);
  nlohmann::json report = bench::slice_report(slicer, X_OS, mesh_path);
  report["mesh"] = {{"faces", mesh.face_count()},
                    {"vertices", mesh.vertices().size()},
                    {"read_weld_s", read_s},
                    {"validate_adjacency_s", validate_s},
                    {"index_s", index_s},
                    {"mesh_bytes", mesh.memory_bytes()},
                    {"index_bytes", slicer.tree().memory_bytes()}};
  const std::string units = units_warning(mesh_path, (mesh.upper() - mesh.lower()).norm(),
                                          std::hypot(probe.width, probe.depth), scale);
  if (!units.empty()) std::fprintf(stderr, "usvs: warning: %s\n", units.c_str());
  // The section against the probe's field of view: none of it in view is no image at all.
  const sim::PlaneSection cut = slicer.slice(X_OS);
  long points = 0, in_view = 0;
  for (const servo::Contour& c : cut.contours)
    for (const Eigen::Vector2d& p : c.points) ++points, in_view += probe.contains(p);
  if (points > 0 && in_view == 0)
    throw InputError("command line", "--pose", pose_text,
                     "a pose whose section is in the probe's field of view (" + InputError::number(probe.width) + " x " +
                         InputError::number(probe.depth) + " m, image y from 0 at the probe): the plane cuts the "
                         "object, but outside the image");
  if (in_view < points)
    std::fprintf(stderr, "usvs: warning: %ld of %ld contour points of the section are outside the probe's field of "
                 "view (%g x %g m): the image shows part of it\n", points - in_view, points, probe.width, probe.depth);
  if (!png_path.empty()) sim::write_png(png_path, sim::rasterize(cut.contours, probe));
  if (!bmode_path.empty()) {
    // The default B-mode model (the paper's phantom: gelatin in water) on the same probe grid,
    // with the command line's array and compounding.
    const sim::BmodeSimulator bmode(bmode_parameters, probe, bmode_seed);
    const sim::BmodeFrame frame = bmode.render(sim::elevation_cuts(slicer, X_OS, bmode.cut_offsets()), X_OS, 0);
    const auto& px = frame.image.pixels;
    sim::write_png(bmode_path, frame.image.cols(), frame.image.rows(), 1, std::vector<std::uint8_t>(px.data(), px.data() + px.size()));
  }
  std::cout << report.dump(2) << std::endl;
  return 0;
}

// usvs slice --scene: the scene's object cut at its target (drawn for episode seed `seed` under a
// target rule) or at --pose, imaged by the scene's probe: the binary image and the B-mode image of
// its own settings (medium, structures, array).
int slice_scene_command(const std::string& scene, const std::vector<std::string>& overrides, std::uint64_t seed,
                        const std::string& pose_text, const std::string& png_path, const std::string& bmode_path,
                        std::uint64_t bmode_seed) {
  const bench::SceneModel model(bench::load_scene(scene, overrides));
  const bench::SceneConfig& config = model.config;
  Eigen::Isometry3d X_OS = config.target;
  std::string where = "target_pose";
  if (!pose_text.empty()) {
    X_OS = bench::parse_pose(pose_text, "command line", "--pose");
    where = "--pose";
  } else if (config.target_rule) {
    sim::ArmState arm(model.arm);
    arm.set_joint_positions(model.arm.home_positions());
    const std::optional<Eigen::Isometry3d> drawn =
        bench::draw_target(model.slicer, model.mesh.lower(), model.mesh.upper(), config.probe,
                           model.X_WO.inverse() * arm.probe_pose_world(), *config.target_rule, bench::target_seed(seed));
    if (!drawn)
      throw InputError("command line", "--seed", std::to_string(seed),
                       "a seed whose target draw finds a plane (the scene's target rule found none in " +
                           std::to_string(config.target_rule->attempts) + " attempts)");
    X_OS = *drawn;
    where = "drawn by the target rule for episode seed " + std::to_string(seed);
  }
  nlohmann::json report = bench::slice_report(model.slicer, X_OS, config.object_name(), config.feature_set);
  report["scene"] = config.name;
  report["pose"] = bench::format_pose(X_OS);
  report["pose_from"] = where;
  const sim::PlaneSection cut = model.slicer.slice(X_OS);
  if (!png_path.empty()) sim::write_png(png_path, sim::rasterize(cut.contours, config.probe));
  if (!bmode_path.empty()) {
    const sim::BmodeSimulator bmode(config.bmode.image, config.probe, bmode_seed);
    const sim::BmodeFrame frame =
        bmode.render(sim::bmode_cuts(model.slicer, model.world->structure_slicers(), X_OS, bmode.cut_offsets()), X_OS, 0);
    const auto& px = frame.image.pixels;
    sim::write_png(bmode_path, frame.image.cols(), frame.image.rows(), 1, std::vector<std::uint8_t>(px.data(), px.data() + px.size()));
    nlohmann::json shown = nlohmann::json::array();
    for (const bench::TissueStructure& s : config.bmode.structures) shown.push_back(s.name);
    report["bmode"] = {{"file", bmode_path}, {"structures", shown}};
  }
  std::cout << report.dump(2) << std::endl;
  return 0;
}

void save_and_describe(const sim::TriangleMesh& mesh, const std::string& name, const std::string& path) {
  sim::save_mesh(mesh, path);
  const sim::SlicingMesh check(mesh, name);
  std::printf("%s: %zu faces, %zu vertices, volume %.6g m^3, bounds [%.4f %.4f %.4f]..[%.4f %.4f %.4f] m\n",
              path.c_str(), mesh.faces.size(), mesh.vertices.size(), check.volume(), check.lower().x(),
              check.lower().y(), check.lower().z(), check.upper().x(), check.upper().y(), check.upper().z());
}

// What `usvs mesh organ` asks for: a range of seeds of the procedural family.
struct OrganArguments {
  std::uint64_t seed = 0;
  int count = 1;
  sim::OrganShapeParameters shape;
  std::string family = "organ";  // sim/mesh/shape_families.h
  bool faces_given = false;  // --faces on the command line: kidney too is made at that size
};

int mesh_command(const std::vector<std::string>& names, const std::string& out_dir, const std::string& format,
                 const OrganArguments& organ) {
  std::filesystem::create_directories(out_dir);
  for (const std::string& name : names.empty() ? sim::bundled_shape_names() : names) {
    if (name == "organ") {
      constexpr int kMaxOrganFaces = 2621440;  // the organ family's finest icosphere, twice over
      const sim::ShapeFamily family = sim::shape_family_from_name(organ.family);
      const int min_faces = family == sim::ShapeFamily::organ ? 20 : 200;
      if (organ.shape.target_faces > kMaxOrganFaces || organ.shape.target_faces < min_faces)
        throw InputError("command line", "--faces", std::to_string(organ.shape.target_faces),
                         std::to_string(min_faces) + " to 2621440 for organ --family " + organ.family +
                             " (kidney takes up to 10000000)");
      // Procedural shapes: FAMILY-SEED.FORMAT for seeds seed .. seed + count - 1.
      for (int k = 0; k < organ.count; ++k) {
        const std::uint64_t seed = organ.seed + static_cast<std::uint64_t>(k);
        const std::string file = organ.family + "-" + std::to_string(seed);
        save_and_describe(sim::make_family_shape(family, seed, organ.shape), file, out_dir + "/" + file + "." + format);
      }
      continue;
    }
    // A kidney at any face count, e.g. a CT-sized test mesh: `usvs mesh kidney --faces 2000000`.
    const bool sized_kidney = name == "kidney" && organ.faces_given;
    save_and_describe(sized_kidney ? sim::make_kidney_with_faces(organ.shape.target_faces) : sim::make_bundled_shape(name),
                      name, out_dir + "/" + name + "." + format);
  }
  return 0;
}

// The video options of run, render and replay, checked before anything runs.
struct VideoArguments {
  std::string size;
  double fps = 25, speed = 1, from_s = 0, to_s = std::numeric_limits<double>::infinity();
};
bench::VideoOptions video_options(const VideoArguments& a) {
  bench::VideoOptions options;
  if (!a.size.empty()) bench::parse_video_size(a.size, options);
  options.fps = a.fps;
  options.speed = a.speed;
  options.from_s = a.from_s;
  options.to_s = a.to_s;
  bench::check_video_options(options);
  return options;
}

void print_video(const bench::VideoReport& r, const bench::VideoOptions& o) {
  std::printf("wrote %s: %d frames, %dx%d at %g fps, in %.1f s (%.1f frames/s; 3-D view alone %.1f frames/s)\n",
              r.path.c_str(), r.frames, o.width, o.height, o.fps, r.wall_s, r.frames_per_second(),
              r.render_s > 0 ? r.drawn / r.render_s : 0.0);
}

// Re-renders a saved episode without simulating it again.
int render_command(const std::string& dir, std::string video, const std::string& png, int frame,
                   const bench::VideoOptions& options) {
  if (video.empty() && png.empty()) video = dir + "/episode.mp4";
  const bench::VideoReport report = bench::render_saved_episode(dir, video, options, png, frame);
  if (!png.empty())
    std::printf("wrote %s (trace row %d%s)\n", png.c_str(), frame, frame == -1 ? ": the last, the default" : "");
  if (!video.empty()) print_video(report, options);
  return 0;
}

// The scene as its episode ran: with a drawn target, that target in place of the rule, so that
// the video shows the target the episode servoed to. It shares the model's world.
bench::SceneModel as_run(const bench::SceneModel& model, const bench::EpisodeResult& result) {
  bench::SceneConfig config = model.config;
  if (result.target_drawn) {
    config.target = result.target;
    config.target_rule.reset();
  }
  return bench::SceneModel(config, model.world);
}

// Writes an episode's trace and summary, says its outcome, then renders its video when asked (from
// the result in memory, after the results are on disk). Exit 0 when it converged, else 3.
int report_episode(const bench::SceneModel& model, const bench::EpisodeResult& result, const std::string& dir,
                   const std::string& video, const bench::VideoOptions& video_opts) {
  const bench::SceneConfig& config = model.config;
  bench::write_episode(dir, result, config);
  std::printf("%s: %s; %.0fx real time\n", config.name.c_str(), bench::outcome_line(result).c_str(),
              result.realtime_factor);
  std::printf("wrote %s/trace.csv and %s/summary.json\n", dir.c_str(), dir.c_str());
  if (!video.empty()) {
    bench::VideoOptions with_seed = video_opts;
    with_seed.episode_seed = result.seed;
    print_video(bench::write_episode_video(as_run(model, result), result.trace, video, with_seed,
                                           bench::episode_title(config, result)),
                video_opts);
  }
  return result.status == bench::EpisodeStatus::converged ? 0 : 3;
}

// A previous run's files in `dir` (what usvs run, its video and scripts/plot_trace.py write) are
// removed, and said to be, so that no stale episode.png outlives the trace it was drawn from.
void replace_previous_run(const std::string& dir) {
  bool replaced = false;
  for (const char* name : {"trace.csv", "summary.json", "episode.mp4", "episode.png", "episode.pdf"}) {
    std::error_code ec;
    replaced |= std::filesystem::remove(std::filesystem::path(dir) / name, ec);
  }
  if (replaced) std::fprintf(stderr, "usvs: replacing the previous run in %s\n", dir.c_str());
}

// A scene's fixed target that misses a mesh given with --mesh is said at once, with the fix.
void check_target_cuts(const bench::SceneModel& model, const std::string& mesh) {
  if (model.config.target_rule) return;
  const sim::PlaneSection section = model.slicer.slice(model.config.target);
  if (section.contours.empty() || !sim::section_in_view(section.contours, model.config.probe))
    throw InputError("command line", "--mesh", mesh,
                     "a mesh that the scene's target_pose cuts in view (it does not: for another mesh draw a target "
                     "with --set target_pose=auto, or choose one with usvs target-search)");
}

// --set values that cannot change this scene's episode are said, not silently ignored.
void warn_inactive(const bench::SceneConfig& config, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    if (o.size() > key.size() && o.substr(key.size() + 1) == "null") continue;  // a removal acts
    const std::string why = bench::inactive_setting(config, key);
    if (!why.empty()) std::fprintf(stderr, "usvs: warning: --set %s has no effect here: %s\n", key.c_str(), why.c_str());
  }
  // A noise model from the scene file (soft-tissue --set sensing.source=bmode) is dropped too.
  if (config.sensing_source == bench::SensingSource::bmode && config.noise.any())
    std::fprintf(stderr, "usvs: warning: %s: the scene's contour noise model (sensing.noise_sigma, jitter_sigma, "
                 "dropout) has no effect: sensing.source is \"bmode\", whose snake's contours replace it\n",
                 config.source.c_str());
}

// A mesh far larger than the probe's field of view is most often one in millimetres read as
// metres: say so before the episode reports a lost target.
void warn_units(const bench::SceneModel& model) {
  const std::string units = units_warning(model.config.object_name(), (model.mesh.upper() - model.mesh.lower()).norm(),
                                          std::hypot(model.config.probe.width, model.config.probe.depth),
                                          model.config.mesh_scale);
  if (!units.empty()) std::fprintf(stderr, "usvs: warning: %s\n", units.c_str());
}

// --mesh FILE and --mesh-scale S as the overrides they stand for (usvs run and target-search).
void add_mesh_overrides(const std::string& mesh, double mesh_scale, std::vector<std::string>& overrides) {
  if (!mesh.empty() && !std::filesystem::is_regular_file(mesh))
    throw InputError("command line", "--mesh", mesh, "an existing mesh file (STL, OBJ, PLY, OFF)");
  if (!mesh.empty()) {
    overrides.push_back("object.mesh=\"" + std::filesystem::absolute(mesh).string() + "\"");
    overrides.push_back("object.organ=null");  // a scene on a procedural organ takes the file instead
  }
  if (mesh_scale != 1.0) overrides.push_back("object.mesh_scale=" + InputError::number(mesh_scale));
}

int run_command(const std::string& scene, const std::string& out_dir, std::uint64_t seed,
                const std::string& mesh, double mesh_scale, std::vector<std::string> overrides,
                const std::string& video = "", const bench::VideoOptions& video_opts = {}) {
  add_mesh_overrides(mesh, mesh_scale, overrides);
  const bench::SceneConfig config = bench::load_scene(scene.empty() ? bench::default_scene_name() : scene, overrides);
  warn_inactive(config, overrides);
  const bench::SceneModel model(config);
  warn_units(model);
  if (!mesh.empty()) check_target_cuts(model, mesh);
  const bench::EpisodeResult result = bench::run_episode(model, {.seed = seed});
  // The default folder is named after the scene file (two files with one "name" do not collide).
  const std::string dir = out_dir.empty() ? "out/" + std::filesystem::path(config.source).stem().string() : out_dir;
  replace_previous_run(dir);
  return report_episode(model, result, dir, video, video_opts);
}

// usvs replay DIR --job N: one trial of a batch run again, with its trace (and video).
int replay_command(const std::string& bench_dir, long job, std::string out_dir, const std::string& video,
                   const bench::VideoOptions& video_opts) {
  bench::ReplayedTrial replay = bench::replay_trial(bench_dir, job);
  if (out_dir.empty()) out_dir = bench_dir + "/replay-job-" + std::to_string(job);
  replace_previous_run(out_dir);
  std::printf("job %ld: trial %d, seed %llu, scene %s, method %s, start %s\n", job, replay.row.trial,
              static_cast<unsigned long long>(replay.row.seed), replay.row.scene.c_str(), replay.row.method.c_str(),
              replay.row.level_label.c_str());
  if (replay.recorded) {
    const bench::TrialRow& a = replay.recorded_row;
    const bench::TrialRow& b = replay.row;
    const bool same = a.outcome == b.outcome && a.status == b.status && a.iterations == b.iterations &&
                      a.position_error_mm == b.position_error_mm && a.rotation_error_deg == b.rotation_error_deg;
    std::printf("%s\n", same ? "the replay matches the row in results.csv"
                             : "usvs: warning: the replay differs from the row in results.csv (another build?)");
  }
  return report_episode(*replay.model, replay.result, out_dir, video, video_opts);
}

}  // namespace

void print_candidate(const char* label, const bench::TargetCandidate& c) {
  const servo::Vector6d p = servo::pose_to_vector(c.X_OS);
  std::printf("%-8s pose noise per image %.3f mm %.3f deg, smallest scaled singular value %.3f, sqrt(a) %.1f mm",
              label, c.position_noise_mm, c.rotation_noise_deg, c.min_singular_value, c.sqrt_area_mm);
  if (c.episodes > 0) std::printf(", recovered %d of %d episodes", c.recovered, c.episodes);
  std::printf("\n         \"target_pose\": [%.7f,%.7f,%.7f,%.6f,%.6f,%.6f]\n", p[0], p[1], p[2], p[3], p[4], p[5]);
}

nlohmann::json candidate_json(const bench::TargetCandidate& c) {
  const servo::Vector6d p = servo::pose_to_vector(c.X_OS);
  nlohmann::json j = {{"pose", std::vector<double>(p.data(), p.data() + 6)},
                      {"score", c.score},
                      {"position_noise_mm", c.position_noise_mm},
                      {"rotation_noise_deg", c.rotation_noise_deg},
                      {"min_singular_value", c.min_singular_value},
                      {"sqrt_area_mm", c.sqrt_area_mm},
                      {"robust", c.robust},
                      {"episodes", c.episodes},
                      {"recovered", c.recovered}};
  j["recovery"] = c.episodes > 0 ? nlohmann::json(static_cast<double>(c.recovered) / c.episodes) : nlohmann::json();
  return j;
}

int target_search_command(const std::string& scene, std::vector<std::string> overrides, const std::string& mesh,
                          double mesh_scale, const bench::TargetSearchOptions& options, int top, bool json) {
  add_mesh_overrides(mesh, mesh_scale, overrides);
  const bench::SceneConfig config = bench::load_scene(scene.empty() ? bench::default_scene_name() : scene, overrides);
  warn_inactive(config, overrides);
  const bench::SceneModel model(config);
  warn_units(model);
  // The ranking is the pose noise of the noise model's contours (whatever sensing.source says:
  // a B-mode scene's episodes read the snake's instead). Without one every plane scores 0.
  const bool noise = model.config.noise.any();
  if (!noise)
    std::fprintf(stderr, "usvs: note: %s has no contour noise model: every plane's pose noise is 0, so the usable "
                 "planes are ranked by their measured recovery, then their conditioning; to rank them by noise set "
                 "one, e.g. --set sensing.contour=polar --set sensing.noise_sigma=0.0003 (soft-tissue's white noise)\n",
                 model.config.source.c_str());
  if (!json)
    std::printf("thresholds: sqrt(a) >= %.1f mm (--min-sqrt-area-mm), smallest scaled singular value >= %.3g "
                "(--min-singular-value), robust to %d perturbations of %.1f mm / %.1f deg (--perturbations), points "
                "within %.2f of the mesh's half-extents around its centre (--centre-fraction); %d episodes at each of "
                "the best %d (--verify, --verify-top)\n",
                1e3 * options.min_sqrt_area, options.min_singular_value, options.perturbations,
                1e3 * options.perturbation_translation, options.perturbation_rotation * 180 / std::numbers::pi,
                options.centre_fraction, options.verify_episodes, options.verify_top);
  // The scene's own target: whether it passes the same tests, and how it does.
  nlohmann::json current_json;
  if (model.config.target_rule) {
    if (!json) std::printf("current  target_pose is \"auto\": each episode draws its own\n");
  } else {
    bench::TargetCandidate current;
    const bool usable = bench::evaluate_target(model, model.config.target, options.noise_images, options.seed, current);
    current.robust = usable && bench::robust_target(model, model.config.target, options, options.seed);
    if (usable && options.verify_episodes > 0) bench::verify_target(model, current, options);
    if (usable) current_json = candidate_json(current);
    else current_json = {{"usable", false}};
    if (!json) {
      if (usable) print_candidate(current.robust ? "current" : "current*", current);
      if (!usable) std::printf("current  target_pose: the section there is not usable\n");
      else if (!current.robust)
        std::printf("         (* not robust: it leaves the usable sections along the move-away or under the perturbations)\n");
    }
  }
  bench::SearchCounts counts;
  const std::vector<bench::TargetCandidate> found = bench::search_targets(model, options, &counts);
  if (json) {
    nlohmann::json out = {{"scene", model.config.name}, {"candidates_drawn", options.candidates},
                          {"usable", found.size()}, {"noise_model", noise}, {"current", current_json},
                          {"refused", {{"unusable", counts.unusable}, {"too_small", counts.too_small},
                                       {"not_robust", counts.not_robust}}}};
    out["candidates"] = nlohmann::json::array();
    for (int k = 0; k < top && k < static_cast<int>(found.size()); ++k) out["candidates"].push_back(candidate_json(found[k]));
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf("%zu of %d candidate planes usable and robust (refused: %d unusable, %d with sqrt(a) under the "
                "threshold, %d not robust); best first:\n",
                found.size(), options.candidates, counts.unusable, counts.too_small, counts.not_robust);
    for (int k = 0; k < top && k < static_cast<int>(found.size()); ++k)
      print_candidate(("#" + std::to_string(k + 1)).c_str(), found[k]);
  }
  if (found.empty())
    std::fprintf(stderr,
                 "usvs: no usable plane among %d candidates (one in-view section of sqrt(a) >= %.1f mm, defined features, "
                 "robust to the scene's move-away): try --candidates %d, --min-sqrt-area-mm %.1f, a larger probe "
                 "(--set probe.width=..., probe.depth=...), or \"target_pose\": \"auto\" (a target drawn by the "
                 "neutral rule, for any mesh)\n",
                 options.candidates, 1e3 * options.min_sqrt_area, 10 * options.candidates, 0.5e3 * options.min_sqrt_area);
  return found.empty() ? 3 : 0;
}

// usvs list: the bundled scenes, suites and meshes, one line each.
int list_command() {
  auto description = [](const std::string& path) {
    try {
      const nlohmann::json j = bench::read_json_file(path);
      return j.is_object() ? j.value("description", std::string()) : std::string();
    } catch (const InputError&) {
      return std::string("(unreadable)");
    }
  };
  bench::bundled_data_directory();  // a bad USVS_DATA fails before anything is printed
  std::printf("scenes (usvs run NAME; default %s):\n", bench::default_scene_name().c_str());
  for (const std::string& name : bench::bundled_scene_names())
    std::printf("  %-32s %s\n", name.c_str(), description(bench::bundled_scene_file(name)).c_str());
  std::printf("suites (usvs bench NAME):\n");
  for (const std::string& name : bench::bundled_suite_names())
    std::printf("  %-32s %s\n", name.c_str(), description(bench::bundled_suite_file(name)).c_str());
  std::printf("meshes (usvs mesh NAME, or --mesh FILE):\n");
  for (const std::string& name : sim::bundled_shape_names())
    std::printf("  %-32s %s\n", name.c_str(), bench::bundled_mesh_file(name + ".stl").c_str());
  return 0;
}

int main(int argc, char** argv) {
  CLI::App app{"usvs: 2-D ultrasound probe visual servoing with image moments (Mebarki, Krupa, Chaumette 2010)"};
  app.require_subcommand(1);
  // The version and the data folder in use (bench/scene/bundled_data.h: USVS_DATA, installed, source).
  app.set_version_flag("--version", std::function<std::string()>([] {
    std::string data;
    try {
      data = bench::bundled_data_directory();
    } catch (const InputError& e) {
      data = std::string("unusable: ") + e.what();
    }
    return std::string("usvs ") + USVS_VERSION + "\ndata: " + data;
  }));
  app.add_subcommand("list", "List the bundled scenes, suites and meshes");
  app.add_subcommand("fields", "Print the reference of every scene field (Markdown; scenes/FIELDS.md is its copy)");

  std::string mesh_path, pose_text, png_path;
  double scale = 1.0;
  sim::ProbeGeometry probe;
  auto* slice = app.add_subcommand("slice", "Cut a mesh with the image plane of a probe pose; print moments, features and L_s as JSON");
  std::string slice_scene;
  std::vector<std::string> slice_overrides;
  std::uint64_t slice_seed = 0;
  auto* slice_mesh = slice->add_option("--mesh", mesh_path, "Mesh file (STL, OBJ, PLY, OFF); or --scene");
  slice->add_option("--mesh-scale", scale, "Factor from file units to metres");
  slice->add_option("--pose", pose_text, "Probe pose in the object frame: 'tx ty tz rx ry rz' (m, rad); with --scene, instead of its target");
  auto* slice_scene_option = slice->add_option("--scene", slice_scene,
                                               "A scene (name or file) instead of --mesh: its object at its target, its probe, "
                                               "its B-mode settings (medium, structures) for --bmode")
                                 ->excludes(slice_mesh);
  slice->add_option("--set", slice_overrides, "With --scene: override a scene field (key=value)")->needs(slice_scene_option);
  slice->add_option("--seed", slice_seed, "With --scene and a target rule: the episode seed whose target is cut (default 0)")
      ->needs(slice_scene_option);
  slice->add_option("--png", png_path, "Write the binary cross-section image (field of view) to this PNG");
  slice->add_option("--probe-width", probe.width, "Field-of-view width for --png [m]");
  slice->add_option("--probe-depth", probe.depth, "Field-of-view depth for --png [m]");
  slice->add_option("--pixel-size", probe.pixel_size, "Pixel size for --png [m]");
  std::string bmode_path;
  std::uint64_t bmode_seed = 0;
  CLI::Option* bmode_option =
      slice->add_option("--bmode", bmode_path, "Write a simulated B-mode image to this PNG (with --mesh the default model of "
                        "sim/imaging/bmode_parameters.h; with --scene the scene's)");
  slice->add_option("--bmode-seed", bmode_seed, "Seed of the B-mode scatterer field");
  std::string bmode_array = "linear";
  slice->add_option("--bmode-array", bmode_array,
                    "Transducer array of the --bmode image: linear, or convex (the sim/imaging/bmode.h defaults: 60 deg, 50 mm radius)")
      ->check(CLI::IsMember(sim::probe_array_names()))
      ->needs(bmode_option);
  sim::BmodeParameters bmode_parameters;
  slice->add_option("--bmode-compound", bmode_parameters.compound_angles,
                    "Steered frames compounded in the --bmode image (odd, 1-15; linear array; spread +-compound_max_deg, default 10)")
      ->check(CLI::Validator(
          [](std::string& text) {
            const int n = std::atoi(text.c_str());
            return n >= 1 && n <= 15 && n % 2 == 1 ? std::string() : "expected an odd integer in [1, 15], got " + text;
          },
          "ODD 1-15"))
      ->needs(bmode_option);
  // With --scene the mesh's scale, the probe and the B-mode model are the scene's.
  for (const char* name : {"--mesh-scale", "--probe-width", "--probe-depth", "--pixel-size", "--bmode-array", "--bmode-compound"})
    slice->get_option(name)->excludes(slice_scene_option);

  std::vector<std::string> shapes;
  std::string mesh_out = "meshes", mesh_format = "stl";
  OrganArguments organ;
  auto* mesh = app.add_subcommand("mesh", "Generate the bundled meshes (ellipsoid, cylinder, sphere, kidney) or procedural organs (organ)");
  mesh->add_option("names", shapes, "Shapes to generate (default: the bundled four; 'organ': random organ shapes)");
  mesh->add_option("--seed", organ.seed, "organ: the first seed (default 0)");
  mesh->add_option("--family", organ.family,
                   "organ: the shape family (organ: smooth organ blobs; bone: long bones; vessel: branching tubes; "
                   "lobed: lobed organs; limbed: a trunk with limbs)")
      ->check(CLI::IsMember(sim::shape_family_names()))
      ->capture_default_str();
  mesh->add_option("--count", organ.count, "organ: how many seeds from --seed (default 1)")->check(CLI::Range(1, 100000));
  auto* faces_option = mesh->add_option("--faces", organ.shape.target_faces,
                                        "organ and kidney: approximate face count (organ default 20000; kidney up to 10 million)")
      ->check(CLI::Range(20, 10000000));
  mesh->add_option("--size-mm", organ.shape.size_mm, "organ: longest bounding-box side, mm (default 60)")
      ->check(CLI::Range(1.0, 2000.0));
  mesh->add_option("--irregularity", organ.shape.irregularity, "organ: 0 an ellipsoid, 1 organ-like (default), up to 2")
      ->check(CLI::Range(0.0, 2.0));
  mesh->add_option("--out", mesh_out, "Output directory")->capture_default_str();
  mesh->add_option("--format", mesh_format, "stl, obj or ply")->check(CLI::IsMember({"stl", "obj", "ply"}))->capture_default_str();
  std::string info_path, repair_in, repair_out;
  double info_scale = 1.0;
  bool info_json = false;
  sim::MeshRepairOptions repair_options;
  auto* mesh_info = mesh->add_subcommand("info", "Print a mesh file's faces, bounds, centre, volume, closedness and the unit its size suggests");
  mesh_info->add_option("file", info_path, "Mesh file (STL, OBJ, PLY, OFF)")->required();
  mesh_info->add_option("--mesh-scale", info_scale, "Factor from the file's units to metres")->capture_default_str();
  mesh_info->add_flag("--json", info_json, "Print one JSON object instead of lines");
  auto* mesh_repair = mesh->add_subcommand("repair", "Close small holes, stitch borders and orient a mesh outward (CGAL); write a copy");
  mesh_repair->add_option("in", repair_in, "Mesh file to repair")->required();
  mesh_repair->add_option("out", repair_out, "Repaired copy (.stl, .obj or .ply; the file's units kept)")->required();
  mesh_repair->add_option("--max-hole-edges", repair_options.max_hole_edges,
                          "Holes with more border edges stay open (a cut-off end rather than a gap)")
      ->check(CLI::Range(3, 1000000))
      ->capture_default_str();

  std::string scene, out_dir, run_mesh;
  std::uint64_t seed = 0;
  double run_scale = 1.0;
  std::vector<std::string> overrides;
  auto* run = app.add_subcommand("run", "Run one servoing episode of a scene; write DIR/trace.csv and DIR/summary.json");
  run->add_option("scene", scene, "Scene name (scenes/NAME.json) or file; default: " + bench::default_scene_name());
  run->add_option("--out", out_dir, "Output directory (default out/STEM, STEM the scene file's name)");
  run->add_option("--seed", seed, "Seed of every random draw of the episode");
  run->add_option("--mesh", run_mesh, "Replace the scene's object mesh");
  run->add_option("--mesh-scale", run_scale, "Factor from the mesh file's units to metres");
  run->add_option("--set", overrides, "Override a scene field: key=value (e.g. servo.gain=0.5; key=null removes it)");
  std::vector<std::string> unset_keys;
  run->add_option("--unset", unset_keys, "Remove a scene field or block (as --set KEY=null), e.g. --unset target");
  std::string run_video, render_dir, render_video, render_png;
  int render_frame = -1;
  run->add_option("--video", run_video, "Then render the episode to this H.264 video (needs OSMesa and ffmpeg)");
  auto* render = app.add_subcommand("render", "Render a saved episode (DIR/trace.csv, DIR/summary.json) to video, without simulating");
  render->add_option("dir", render_dir, "Directory written by usvs run")->required();
  render->add_option("--video", render_video, "H.264 video to write (default DIR/episode.mp4 unless --png)");
  render->add_option("--png", render_png, "Write one frame as PNG");
  render->add_option("--frame", render_frame, "Trace row of the --png frame (negative: from the end; default -1, the last)");

  bench::BenchArguments bench_args;
  auto* bench_cmd = app.add_subcommand("bench", "Run a suite of random trials (bench/suites/NAME.json); write DIR/results.csv and DIR/summary.json");
  bench_cmd->add_option("suite", bench_args.suite, "Suite name (bench/suites/NAME.json) or file")->required();
  bench_cmd->add_option("--trials", bench_args.trials, "Trials per configuration (replaces the suite's)")
      ->check(CLI::Range(1, 10000000));
  bench_cmd->add_option("--jobs,-j", bench_args.jobs, "Worker threads (default: all cores)")->check(CLI::Range(1, 4096));
  bench_cmd->add_option("--shard", bench_args.shard, "Run shard K of N (K/N, contiguous blocks of the job list)");
  bench_cmd->add_option("--out", bench_args.out, "Output directory (default out/bench/SUITE)");
  bench_cmd->add_flag("--resume", bench_args.resume,
                      "Continue DIR/results.csv, skipping finished trials (a larger --trials extends the run)");
  bench_cmd->add_flag("--force", bench_args.force, "Discard a previous run in DIR and start over");
  bench_cmd->add_option("--limit", bench_args.limit, "Stop after this many trials (then --resume)");
  std::string replay_dir, replay_out, replay_video;
  long replay_job = -1;
  auto* replay = app.add_subcommand("replay", "Re-run one trial of a usvs bench output (its configuration and seed) with its trace");
  replay->add_option("dir", replay_dir, "Directory written by usvs bench (its suite.json)")->required();
  replay->add_option("--job", replay_job, "The trial's job number (results.csv column job)")->required();
  replay->add_option("--out", replay_out, "Output directory (default DIR/replay-job-N)");
  replay->add_option("--video", replay_video, "Then render the episode to this H.264 video");
  VideoArguments video_args;
  for (auto* command : {run, render, replay}) {
    command->add_option("--video-size", video_args.size, "Video frame size WIDTHxHEIGHT (default 1280x720)");
    command->add_option("--fps", video_args.fps, "Video frames per second (default 25: one frame per 25 Hz servo iteration)");
    command->add_option("--speed", video_args.speed,
                        "Playback speed: simulated seconds per video second (default 1, real time; 10: ten times shorter)");
    command->add_option("--from", video_args.from_s, "Show the trace from this simulated time, s (default 0)");
    command->add_option("--to", video_args.to_s, "Show the trace up to this simulated time, s (default: the end)");
  }
  std::vector<std::string> merge_inputs;
  std::string merge_out;
  auto* merge_cmd = app.add_subcommand("merge", "Merge shard outputs of usvs bench into one (as a single run)");
  merge_cmd->add_option("dirs", merge_inputs, "Shard output directories")->required();
  merge_cmd->add_option("--out", merge_out, "Merged output directory")->required();

  std::string search_scene;
  std::vector<std::string> search_overrides;
  bench::TargetSearchOptions search_options;
  search_options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int search_top = 10;
  auto* search = app.add_subcommand("target-search", "Rank candidate target poses of a scene by the pose noise one noisy image gives (L^-1 of the feature noise)");
  search->add_option("scene", search_scene, "Scene name or file (its object, sensing noise and move-away)");
  search->add_option("--candidates", search_options.candidates, "Candidate planes to draw")->check(CLI::Range(1, 100000000));
  search->add_option("--seed", search_options.seed, "Seed of the candidate and noise draws");
  search->add_option("--images", search_options.noise_images, "Noisy images per candidate")->check(CLI::Range(2, 100000));
  search->add_option("--top", search_top, "Candidates to print")->check(CLI::Range(0, 1000000));
  search->add_option("--set", search_overrides, "Override a scene field: key=value (key=null removes it)");
  search->add_option("--unset", unset_keys, "Remove a scene field or block (as --set KEY=null)");
  std::string search_mesh;
  double search_scale = 1.0;
  bool search_json = false;
  double search_min_sqrt_area_mm = 1e3 * search_options.min_sqrt_area;
  search->add_option("--mesh", search_mesh, "Replace the scene's object mesh (as usvs run --mesh)");
  search->add_option("--mesh-scale", search_scale, "Factor from the mesh file's units to metres");
  search->add_flag("--json", search_json, "Print the ranking as one JSON object (candidates with pose, score, recovery)");
  search->add_option("--min-sqrt-area-mm", search_min_sqrt_area_mm, "Smallest section sqrt(area), mm")
      ->capture_default_str()->check(CLI::Range(0.0, 1e4));
  search->add_option("--min-singular-value", search_options.min_singular_value,
                     "Smallest scaled singular value of L at a candidate")->capture_default_str();
  search->add_option("--perturbations", search_options.perturbations, "Random perturbed poses that must stay usable")
      ->capture_default_str()->check(CLI::Range(0, 100000));
  search->add_option("--centre-fraction", search_options.centre_fraction,
                     "Candidate points within this fraction of the mesh's half-extents around its centre")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  search->add_option("--verify", search_options.verify_episodes, "Episodes run at each verified candidate (0: none)")
      ->capture_default_str()->check(CLI::Range(0, 10000));
  search->add_option("--verify-top", search_options.verify_top, "How many of the best candidates are verified")
      ->capture_default_str()->check(CLI::Range(0, 100000));
  search->add_option("--jobs,-j", search_options.threads, "Worker threads for the verification episodes")
      ->check(CLI::Range(1, 4096));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Every bad command line is an input error: one line and exit 2, like a bad scene.
    std::fprintf(stderr, "usvs: command line: %s (usvs --help, usvs COMMAND --help)\n", e.what());
    return 2;
  }
  try {
    if (app.got_subcommand("list")) return list_command();
    if (app.got_subcommand("fields")) return std::fputs(bench::scene_field_reference().c_str(), stdout) < 0;
    if (*slice) {
      if (!slice_scene.empty()) return slice_scene_command(slice_scene, slice_overrides, slice_seed, pose_text, png_path, bmode_path, bmode_seed);
      if (mesh_path.empty() || pose_text.empty()) {
        std::fprintf(stderr, "usvs: command line: slice: expected --mesh FILE and --pose 'tx ty tz rx ry rz', or --scene NAME\n");
        return 2;
      }
      bmode_parameters.array = sim::probe_array_from_name(bmode_array);
      if (bmode_parameters.array != sim::ProbeArray::linear && bmode_parameters.compound_angles != 1)
      {
        std::fprintf(stderr, "usvs: command line: --bmode-compound %d: expected 1 with --bmode-array %s (compounding steers a linear array)\n",
                     bmode_parameters.compound_angles, bmode_array.c_str());
        return 2;
      }
      return slice_command(mesh_path, scale, pose_text, png_path, probe, bmode_path, bmode_seed, bmode_parameters);
    }
    organ.faces_given = faces_option->count() > 0;
    if (*mesh_info) {
      const sim::MeshInfo info = sim::mesh_info(sim::load_mesh(info_path, {.scale = info_scale}));
      if (info_json) std::printf("%s\n", bench::mesh_info_json(info, info_path, info_scale).dump(2).c_str());
      else std::fputs(bench::mesh_info_text(info, info_path, info_scale).c_str(), stdout);
      return 0;
    }
    if (*mesh_repair) return bench::mesh_repair_command(repair_in, repair_out, repair_options);
    if (*mesh) return mesh_command(shapes, mesh_out, mesh_format, organ);
    for (const std::string& key : unset_keys) {
      bool known = false;
      // A field, a section holding fields, or a key inside a section the table declares whole
      // (sensing.bmode.*, object.motion.*).
      for (const auto& f : bench::scene_schema().fields())
        known |= f.key == key || f.key.rfind(key + ".", 0) == 0 || key.rfind(f.key + ".", 0) == 0;
      if (!known) throw InputError("command line", "--unset", key, "a scene field or block (`usvs fields` lists them)");
      (*run ? overrides : search_overrides).push_back(key + "=null");
    }
    if (*run) return run_command(scene, out_dir, seed, run_mesh, run_scale, overrides, run_video, video_options(video_args));
    if (*render) return render_command(render_dir, render_video, render_png, render_frame, video_options(video_args));
    if (*bench_cmd) return bench::bench_command(bench_args);
    if (*merge_cmd) return bench::merge_command(merge_inputs, merge_out);
    if (*replay) return replay_command(replay_dir, replay_job, replay_out, replay_video, video_options(video_args));
    if (*search) {
      search_options.min_sqrt_area = 1e-3 * search_min_sqrt_area_mm;
      return target_search_command(search_scene, search_overrides, search_mesh, search_scale, search_options,
                                   search_top, search_json);
    }
  } catch (const usvs::InputError& e) {
    std::fprintf(stderr, "usvs: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "usvs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
