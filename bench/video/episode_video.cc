#include "bench/video/episode_video.h"

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "bench/loop/episode_log.h"
#include "bench/loop/probe_planes.h"
#include "bench/video/trace_reader.h"
#include "servo/se3.h"
#include "servo/polar_contour.h"
#include "sim/imaging/bmode.h"
#include "sim/imaging/imager.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

constexpr sim::Rgba kImagePlaneColor{0.35f, 0.85f, 1.0f, 0.35f};
constexpr sim::Rgba kPathColor{1.0f, 0.85f, 0.1f, 1.0f};
constexpr sim::Rgba kCurrentContour3d{0.16f, 0.9f, 0.24f, 1.0f};
constexpr sim::Rgba kDesiredContour3d{0.92f, 0.16f, 0.16f, 1.0f};
// At most this many segments for the path and for each contour in the 3-D view.
constexpr int kMaxPathSegments = 1500;
constexpr int kMaxContourSegments = 150;

std::vector<Eigen::Vector3d> to_world(const Eigen::Isometry3d& X_WS, const servo::Contour& contour) {
  const std::size_t n = contour.points.size();
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaxContourSegments - 1) / kMaxContourSegments);
  std::vector<Eigen::Vector3d> out;
  for (std::size_t k = 0; k < n; k += stride) {
    out.push_back(X_WS * Eigen::Vector3d(contour.points[k].x(), contour.points[k].y(), 0));
  }
  return out;
}

std::string format(const char* pattern, double a, double b = 0) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, pattern, a, b);
  return buffer;
}

void create_parent_directory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw InputError(path, "output", "", "a path whose directory can be created (" + ec.message() + ")");
}

}  // namespace

void parse_video_size(const std::string& text, VideoOptions& options, const std::string& source) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  const int n = std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra);
  if (n != 3 || (x != 'x' && x != 'X')) {
    throw InputError(source, "--video-size", text, "WIDTHxHEIGHT, e.g. 1280x720");
  }
  options.width = w;
  options.height = h;
  check_video_options(options, source);
}

void check_video_options(const VideoOptions& o, const std::string& source) {
  if (o.width < 160 || o.height < 120 || o.width > 3840 || o.height > 2160 || o.width % 2 || o.height % 2) {
    throw InputError(source, "--video-size", std::to_string(o.width) + "x" + std::to_string(o.height),
                     "even sizes (H.264 yuv420p) from 160x120 to 3840x2160");
  }
  if (!(o.fps > 0 && o.fps <= 240)) {
    throw InputError(source, "--fps", format("%g", o.fps), "a frame rate in (0, 240]");
  }
  if (!(o.speed > 0 && o.speed <= 1000)) {
    throw InputError(source, "--speed", format("%g", o.speed), "a playback speed in (0, 1000] (1: real time)");
  }
  if (!(o.from_s >= 0)) throw InputError(source, "--from", format("%g", o.from_s), "a time >= 0 s");
  if (!(o.to_s > o.from_s)) {
    throw InputError(source, "--to", format("%g", o.to_s), format("a time after --from (%g s)", o.from_s));
  }
}

RowWindow video_row_window(const std::vector<TraceRow>& trace, const VideoOptions& options) {
  RowWindow w;
  const int n = static_cast<int>(trace.size());
  while (w.first < n && trace[w.first].time < options.from_s - 1e-9) ++w.first;
  int end = w.first;
  while (end < n && trace[end].time <= options.to_s + 1e-9) ++end;
  w.count = end - w.first;
  return w;
}

int video_frame_count(int rows, double servo_rate_hz, double fps) {
  return std::max(1, static_cast<int>(std::lround(rows * fps / servo_rate_hz)));
}

int video_row_of_frame(int frame, int rows, double servo_rate_hz, double fps) {
  const int row = static_cast<int>(std::floor(frame * servo_rate_hz / fps + 1e-9));
  return std::clamp(row, 0, std::max(0, rows - 1));
}

struct EpisodeVideo::Impl {
  const SceneModel& model;
  const std::vector<TraceRow>& trace;
  VideoOptions options;
  RowWindow window;  // the rows shown, per options.from_s and to_s
  std::string title;
  FrameLayout layout;
  std::unique_ptr<sim::SceneRenderer> renderer;
  std::unique_ptr<FeatureErrorChart> chart;
  sim::CameraView camera;
  servo::Section desired;
  std::vector<Eigen::Isometry3d> object_world;  // X_WO of every row (the scene's, or the motion's)
  std::vector<Eigen::Isometry3d> probe_world;  // X_WS of every row
  std::vector<int> path_rows;                  // the rows whose probe positions make the drawn path
  std::vector<Eigen::Vector3d> target_outline;
  std::vector<std::vector<Eigen::Vector3d>> desired_contours_world;
  std::optional<sim::BmodeSimulator> bmode;  // sensing.source bmode: the panel's images
  // probe.planes: the further planes (X_SP), their target sections and B-mode simulators (each
  // seeded as its sensor was, plane_sensor_seed).
  std::vector<Eigen::Isometry3d> planes;
  std::vector<servo::Section> plane_desired;
  std::vector<std::unique_ptr<sim::BmodeSimulator>> plane_bmode;

  Impl(const SceneModel& m, const std::vector<TraceRow>& t, const VideoOptions& o, std::string name)
      : model(m), trace(t), options(o), title(std::move(name)) {
    if (trace.empty()) throw std::invalid_argument("the episode has no trace rows: nothing to render");
    window = video_row_window(trace, options);
    if (window.count == 0) {
      throw InputError("command line", "--from", format("%g", options.from_s),
                       format("a window holding trace rows (the trace runs from %g to %g s)", trace.front().time,
                              trace.back().time));
    }
    const SceneConfig& config = model.config;
    const sim::ProbeGeometry& probe = config.probe;
    planes = config.extra_planes;
    layout = frame_layout(options.width, options.height, probe, 1 + static_cast<int>(planes.size()));
    renderer = std::make_unique<sim::SceneRenderer>(model.arm, layout.view.width, layout.view.height, options.quality);
    chart = std::make_unique<FeatureErrorChart>(trace, config.law.features, layout, config.feature_set);
    desired = model.slicer.slice(config.target).contours;
    if (config.sensing_source == SensingSource::bmode) bmode.emplace(config.bmode.image, probe, options.episode_seed);
    for (std::size_t p = 0; p < planes.size(); ++p) {
      plane_desired.push_back(model.slicer.slice(config.target * planes[p]).contours);
      if (bmode)
        plane_bmode.push_back(std::make_unique<sim::BmodeSimulator>(
            config.bmode.image, probe, plane_sensor_seed(options.episode_seed, static_cast<int>(p) + 2)));
    }

    // A moving object (object.motion) is where the trace says at each row; the probe, its path
    // and the target's outline move with it.
    const bool moving = model.config.motion.moving();
    object_world.reserve(trace.size());
    probe_world.reserve(trace.size());
    for (const TraceRow& r : trace) {
      object_world.push_back(moving ? servo::pose_from_vector(r.object_pose) : model.X_WO);
      probe_world.push_back(object_world.back() * servo::pose_from_vector(r.pose));
    }
    const Eigen::Isometry3d X_WT = model.X_WO * config.target;
    auto fov_corners = [&](const Eigen::Isometry3d& X) {
      const double w = 0.5 * probe.width, d = probe.depth;
      return std::vector<Eigen::Vector3d>{X * Eigen::Vector3d(-w, 0, 0), X * Eigen::Vector3d(w, 0, 0),
                                          X * Eigen::Vector3d(w, d, 0), X * Eigen::Vector3d(-w, d, 0)};
    };
    target_outline = fov_corners(X_WT);
    for (const servo::Contour& c : desired) desired_contours_world.push_back(to_world(X_WT, c));

    // The camera frames the object, the probe's path and its field of view at the start, the end
    // and the target, and the probe housing above the image plane (-y of the probe frame).
    std::vector<Eigen::Vector3d> points;
    const Eigen::Vector3d lo = model.mesh.lower(), hi = model.mesh.upper();
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d p(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(), corner & 4 ? hi.z() : lo.z());
      points.push_back(model.X_WO * p);
    }
    for (const Eigen::Isometry3d& X : {probe_world.front(), probe_world.back(), X_WT}) {
      for (const Eigen::Vector3d& p : fov_corners(X)) points.push_back(p);
      points.push_back(X * Eigen::Vector3d(0, -0.15, 0));
    }
    for (const Eigen::Isometry3d& X : probe_world) points.push_back(X.translation());
    const double aspect = static_cast<double>(layout.view.width) / layout.view.height;
    camera = sim::frame_points(points, renderer->vertical_fov_deg(), aspect, options.camera_azimuth_deg,
                               options.camera_elevation_deg, 1.08, 0.1);

    // The path: rows at least `spacing` apart along it, at most kMaxPathSegments of them.
    double length = 0;
    for (std::size_t i = 1; i < probe_world.size(); ++i) {
      const double step = (probe_world[i].translation() - probe_world[i - 1].translation()).norm();
      if (std::isfinite(step)) length += step;
    }
    const double spacing = std::max(2e-4, length / kMaxPathSegments);
    path_rows.push_back(0);
    for (int i = 1; i < static_cast<int>(probe_world.size()); ++i) {
      if ((probe_world[i].translation() - probe_world[path_rows.back()].translation()).norm() >= spacing) {
        path_rows.push_back(i);
      }
    }
  }

  int frame_count() const {
    return video_frame_count(window.count, model.config.servo_rate_hz * options.speed, options.fps);
  }

  int row_of_frame(int frame) const {
    return window.first + video_row_of_frame(frame, window.count, model.config.servo_rate_hz * options.speed, options.fps);
  }

  sim::SceneOverlay overlay(int row, const servo::Section& current, const std::vector<servo::Section>& plane_current) const {
    const sim::ProbeGeometry& probe = model.config.probe;
    const Eigen::Isometry3d& X_WS = probe_world[row];
    sim::SceneOverlay o;
    o.quads.push_back({X_WS, -0.5 * probe.width, 0.5 * probe.width, 0, probe.depth, kImagePlaneColor});
    for (std::size_t p = 0; p < planes.size(); ++p) {
      const Eigen::Isometry3d X_WP = X_WS * planes[p];
      o.quads.push_back({X_WP, -0.5 * probe.width, 0.5 * probe.width, 0, probe.depth, kImagePlaneColor});
      for (const servo::Contour& c : plane_current[p]) o.polylines.push_back({to_world(X_WP, c), true, kCurrentContour3d});
    }
    sim::SceneOverlay::Polyline path{{}, false, kPathColor};
    for (int r : path_rows) {
      if (r > row) break;
      if (probe_world[r].translation().allFinite()) path.points.push_back(probe_world[r].translation());
    }
    path.points.push_back(X_WS.translation());
    o.polylines.push_back(std::move(path));
    // The target is fixed in the object: drawn where the object is at this row.
    const Eigen::Isometry3d moved = object_world[row] * model.X_WO.inverse();
    const auto moved_points = [&](const std::vector<Eigen::Vector3d>& points) {
      std::vector<Eigen::Vector3d> out;
      out.reserve(points.size());
      for (const auto& p : points) out.push_back(moved * p);
      return out;
    };
    o.polylines.push_back({moved_points(target_outline), true, kDesiredContour3d});
    for (const auto& c : desired_contours_world) o.polylines.push_back({moved_points(c), true, kDesiredContour3d});
    for (const servo::Contour& c : current) o.polylines.push_back({to_world(X_WS, c), true, kCurrentContour3d});
    return o;
  }

  std::vector<std::string> caption(int row) const {
    const TraceRow& r = trace[row];
    std::vector<std::string> lines;
    if (!title.empty()) lines.push_back(title);
    lines.push_back(format("t = %.2f s", r.time) + "   iteration " + std::to_string(r.iteration) + " (" +
                    (r.phase == "move_away" ? "moving away" : r.phase == "approach" ? "planned move" : r.phase) + ")");
    lines.push_back(format("pose error %.3f mm  %.3f deg", r.position_error_mm, r.rotation_error_deg));
    return lines;
  }

  // The 3-D half of a frame (the GL thread's work) and the section it shows.
  struct RenderedView {
    int row = 0;
    servo::Section current;
    std::vector<servo::Section> plane_current;  // probe.planes: each further plane's section
    sim::RgbImage view;
    double seconds = 0;  // slicing + rendering
  };

  RenderedView render_view(int row) {
    RenderedView out;
    out.row = std::clamp(row, 0, static_cast<int>(trace.size()) - 1);
    const auto start = Clock::now();
    // A row of a failed episode may hold a non-finite state: its panels stay empty.
    const bool valid = trace[out.row].pose.allFinite() && trace[out.row].joints.allFinite();
    out.plane_current.resize(planes.size());
    if (valid) {
      const Eigen::Isometry3d X_OS = servo::pose_from_vector(trace[out.row].pose);
      out.current = model.slicer.slice(X_OS).contours;
      for (std::size_t p = 0; p < planes.size(); ++p) out.plane_current[p] = model.slicer.slice(X_OS * planes[p]).contours;
    }
    if (valid) {
      if (model.config.motion.moving()) renderer->set_object_pose(object_world[out.row]);
      out.view = renderer->render(trace[out.row].joints, camera, overlay(out.row, out.current, out.plane_current));
    } else {
      out.view = sim::RgbImage(layout.view.width, layout.view.height, kImageBackgroundColor);
      draw_text(out.view, out.view.width / 3, out.view.height / 2, "no finite arm state in this row", kTextColor,
                layout.text_scale);
    }
    out.seconds = seconds_since(start);
    return out;
  }

  // The 2-D half: the view, caption, ultrasound panel and chart composed into the frame.
  sim::RgbImage finish_frame(const RenderedView& rendered, VideoReport* report) {
    const auto start = Clock::now();
    const servo::BinaryImage image = sim::rasterize(rendered.current, model.config.probe);
    sim::RgbImage frame(layout.width, layout.height, kPanelColor);
    blit(frame, rendered.view, layout.view.x, layout.view.y);
    draw_caption(frame, layout, caption(rendered.row));
    const TraceRow& row = trace[rendered.row];
    // One plane: the panel as it is; several: a column each, named.
    const bool several = !planes.empty();
    const FrameLayout own = several ? plane_layout(layout, 0) : layout;
    // A column's title, shortened to what its width holds.
    const bool bmode_shown = bmode && row.snake_frame >= 0 && row.pose.allFinite();
    const auto title_of = [&](int plane) {
      const int room = layout.plane_panels[plane].width - 8 * layout.text_scale;
      for (const std::string& t : {std::string(bmode_shown ? "B-mode, plane " : "plane ") + std::to_string(plane + 1),
                                   "plane " + std::to_string(plane + 1)})
        if (sim::text_width(t, layout.text_scale) <= room) return t;
      return std::to_string(plane + 1);
    };
    const std::string own_title = several ? title_of(0) : "";
    if (bmode_shown) {
      // The image the snake saw at this row, and its contour.
      const Eigen::Isometry3d X_OS = servo::pose_from_vector(row.pose);
      const sim::BmodeFrame shown =
          bmode->render(sim::bmode_cuts(model.slicer, model.world->structure_slicers(), X_OS, bmode->cut_offsets()), X_OS,
                        row.snake_frame);
      servo::Contour snake;
      const servo::PolarRays rays(static_cast<int>(std::max<std::size_t>(3, row.snake_radii.size())));
      for (std::size_t k = 0; k < row.snake_radii.size(); ++k)
        if (std::isfinite(row.snake_radii[k]))
          snake.points.push_back(row.snake_centre + row.snake_radii[k] * rays.direction(static_cast<int>(k)));
      snake.normals.assign(snake.points.size(), Eigen::Vector3d::Zero());
      // No radii: no snake ran on the image (servo.law intensity reads its grey levels).
      const servo::Section current = row.snake_radii.empty() ? servo::Section{} : servo::Section{snake};
      draw_ultrasound_panel(frame, own, model.config.probe, image, current, desired, &shown.image, own_title);
    } else {
      draw_ultrasound_panel(frame, own, model.config.probe, image, rendered.current, desired, nullptr, own_title);
    }
    // The further planes: B-mode, each plane's own image of that frame (no snake contour is traced
    // for them: the target's contour alone); otherwise its true section, as the probe's own.
    for (std::size_t p = 0; p < planes.size(); ++p) {
      const FrameLayout column = plane_layout(layout, static_cast<int>(p) + 1);
      const servo::Section& section = rendered.plane_current[p];
      const servo::BinaryImage plane_image = sim::rasterize(section, model.config.probe);
      const std::string name = title_of(static_cast<int>(p) + 1);
      if (bmode_shown) {
        const Eigen::Isometry3d X_OP = servo::pose_from_vector(row.pose) * planes[p];
        const sim::BmodeFrame shown = plane_bmode[p]->render(
            sim::bmode_cuts(model.slicer, model.world->structure_slicers(), X_OP, plane_bmode[p]->cut_offsets()), X_OP,
            row.snake_frame);
        draw_ultrasound_panel(frame, column, model.config.probe, plane_image, {}, plane_desired[p], &shown.image, name);
      } else {
        draw_ultrasound_panel(frame, column, model.config.probe, plane_image, section, plane_desired[p], nullptr, name);
      }
    }
    chart->draw(frame, rendered.row);
    if (report) {
      report->render_s += rendered.seconds;
      ++report->drawn;
      report->compose_s += seconds_since(start);
    }
    return frame;
  }

  sim::RgbImage compose(int row, VideoReport* report) { return finish_frame(render_view(row), report); }
};

EpisodeVideo::EpisodeVideo(const SceneModel& model, const std::vector<TraceRow>& trace,
                           const VideoOptions& options, std::string title)
    : impl_(std::make_unique<Impl>(model, trace, options, std::move(title))) {}
EpisodeVideo::~EpisodeVideo() = default;

int EpisodeVideo::frame_count() const { return impl_->frame_count(); }
int EpisodeVideo::row_of_frame(int frame) const { return impl_->row_of_frame(frame); }
const FrameLayout& EpisodeVideo::layout() const { return impl_->layout; }
const FeatureErrorChart& EpisodeVideo::chart() const { return *impl_->chart; }
const sim::CameraView& EpisodeVideo::camera() const { return impl_->camera; }
const servo::Section& EpisodeVideo::desired_section() const { return impl_->desired; }

servo::Section EpisodeVideo::section_at(int row) const {
  const int r = std::clamp(row, 0, static_cast<int>(impl_->trace.size()) - 1);
  return impl_->model.slicer.slice(servo::pose_from_vector(impl_->trace[r].pose)).contours;
}

sim::RgbImage EpisodeVideo::compose_row(int row, VideoReport* report) { return impl_->compose(row, report); }

// Two stages on two threads: this one composes and encodes frame k while the render thread draws
// the 3-D view of the next row (MuJoCo and OSMesa stay on that one thread, which owns the GL
// context from its first frame on). A queue of kRenderAhead views bounds the memory.
void EpisodeVideo::write_frames(sim::VideoEncoder& encoder, VideoReport& report) {
  constexpr std::size_t kRenderAhead = 3;
  const int frames = frame_count();
  // The rows to draw, in order; a row shown by several frames is drawn once.
  std::vector<int> rows;
  for (int k = 0; k < frames; ++k)
    if (rows.empty() || rows.back() != row_of_frame(k)) rows.push_back(row_of_frame(k));

  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Impl::RenderedView> ready;
  bool stop = false;
  std::exception_ptr render_error;
  std::thread renderer([&] {
    try {
      for (const int row : rows) {
        Impl::RenderedView view = impl_->render_view(row);
        std::unique_lock lock(mutex);
        changed.wait(lock, [&] { return stop || ready.size() < kRenderAhead; });
        if (stop) return;
        ready.push_back(std::move(view));
        changed.notify_all();
      }
    } catch (...) {
      std::lock_guard lock(mutex);
      render_error = std::current_exception();
      changed.notify_all();
    }
  });
  const auto next_view = [&]() {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return !ready.empty() || render_error; });
    if (ready.empty()) std::rethrow_exception(render_error);
    Impl::RenderedView view = std::move(ready.front());
    ready.pop_front();
    changed.notify_all();
    return view;
  };
  try {
    sim::RgbImage frame;
    int last_row = -1;
    for (int k = 0; k < frames; ++k) {
      const int row = row_of_frame(k);
      if (row != last_row) frame = impl_->finish_frame(next_view(), &report);
      last_row = row;
      encoder.write(frame);
    }
  } catch (...) {
    {
      std::lock_guard lock(mutex);
      stop = true;
      changed.notify_all();
    }
    renderer.join();
    throw;
  }
  renderer.join();
}

VideoReport write_episode_video(const SceneModel& model, const std::vector<TraceRow>& trace,
                                const std::string& path, const VideoOptions& options, const std::string& title) {
  check_video_options(options);
  const auto start = Clock::now();
  // ffmpeg first: its absence is found before anything is rendered.
  if (sim::find_executable(options.encoder.ffmpeg).empty()) {
    throw sim::EncoderError("video encoding needs ffmpeg: '" + options.encoder.ffmpeg +
                            "' is not an executable on PATH (install it: apt-get install ffmpeg)");
  }
  if (!sim::rendering_available()) {
    throw sim::RenderUnavailable("video rendering needs OSMesa, and usvs was built without it (install "
                                 "libosmesa6-dev, then re-run cmake and rebuild)");
  }
  EpisodeVideo video(model, trace, options, title);
  create_parent_directory(path);
  sim::VideoEncoder encoder(path, options.width, options.height, options.fps, options.encoder);
  VideoReport report;
  report.path = path;
  report.rows = static_cast<int>(trace.size());
  video.write_frames(encoder, report);
  encoder.finish();
  report.frames = encoder.frames_written();
  report.wall_s = seconds_since(start);
  return report;
}

void write_episode_still(const SceneModel& model, const std::vector<TraceRow>& trace, int row,
                         const std::string& png_path, const VideoOptions& options, const std::string& title) {
  check_video_options(options);
  EpisodeVideo video(model, trace, options, title);
  const int n = static_cast<int>(trace.size());
  const int r = row < 0 ? n + row : row;
  if (r < 0 || r >= n) {
    throw InputError("command line", "--frame", std::to_string(row),
                     "a trace row in [" + std::to_string(-n) + ", " + std::to_string(n - 1) + "]");
  }
  create_parent_directory(png_path);
  sim::write_png(png_path, video.compose_row(r));
}

VideoReport write_episode_and_video(const std::string& directory, const EpisodeResult& result,
                                    const SceneModel& model, const std::string& video_path,
                                    const VideoOptions& options) {
  write_episode(directory, result, model.config);
  VideoOptions with_seed = options;
  with_seed.episode_seed = result.seed;
  return write_episode_video(model, result.trace, video_path, with_seed, episode_title(model.config, result));
}

SavedEpisode load_saved_episode(const std::string& directory) {
  SavedEpisode saved;
  const std::string summary_path = directory + "/summary.json";
  std::ifstream in(summary_path);
  if (!in) throw InputError(summary_path, "summary", "", "a summary.json written by usvs run");
  try {
    saved.summary = nlohmann::json::parse(in, nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(summary_path, "summary", "", std::string("valid JSON (") + e.what() + ")");
  }
  if (!saved.summary.is_object() || !saved.summary.contains("config") || !saved.summary["config"].is_object()) {
    throw InputError(summary_path, "config", "", "the resolved scene object that usvs run writes");
  }
  saved.config = scene_from_json(saved.summary["config"], summary_path, "/");
  saved.trace = read_trace_csv(directory + "/trace.csv");
  if (std::filesystem::exists(directory + "/contour.csv")) read_contour_csv(directory + "/contour.csv", saved.trace);
  if (saved.trace.empty()) {
    throw InputError(directory + "/trace.csv", "trace", "no rows", "at least one iteration to render");
  }
  return saved;
}

std::string episode_title(const nlohmann::json& summary) {
  std::string title = summary.value("scene", std::string());
  // The outcome, which tells a recovered pose from a converged image at the wrong pose; the
  // status for a failure (and for a summary written without outcomes).
  std::string word;
  if (summary.contains("outcome") && summary["outcome"].is_string() && summary["outcome"] != "failed")
    word = summary["outcome"].get<std::string>();
  else if (summary.contains("status") && summary["status"].is_string())
    word = summary["status"].get<std::string>();
  if (!word.empty()) {
    title += (title.empty() ? "" : ": ") + word;
    if (summary.contains("iterations") && summary["iterations"].is_number_integer()) {
      title += " after " + std::to_string(summary["iterations"].get<int>()) + " iterations";
    }
  }
  return title;
}

std::string episode_title(const SceneConfig& config, const EpisodeResult& result) {
  return config.name + ": " + outcome_label(result) + " after " + std::to_string(result.iterations) + " iterations";
}

VideoReport render_saved_episode(const std::string& directory, const std::string& video_path,
                                 const VideoOptions& options, const std::string& still_path, int still_row) {
  check_video_options(options);
  const SavedEpisode saved = load_saved_episode(directory);
  const SceneModel model(saved.config);
  const std::string title = episode_title(saved.summary);
  VideoOptions with_seed = options;
  if (saved.summary.contains("seed") && saved.summary["seed"].is_number_unsigned())
    with_seed.episode_seed = saved.summary["seed"].get<std::uint64_t>();
  VideoReport report;
  if (!still_path.empty()) write_episode_still(model, saved.trace, still_row, still_path, with_seed, title);
  if (!video_path.empty()) report = write_episode_video(model, saved.trace, video_path, with_seed, title);
  return report;
}

}  // namespace usvs::bench
