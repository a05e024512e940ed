// Videos of servoing episodes, rendered after the fact from the trace (never inside the servo
// loop, so an episode's results are the same with and without video). Each frame shows one trace
// row: MuJoCo's 3-D view of the arm, probe, object and tank with the image plane as a translucent
// quad over the probe's field of view, the probe's path so far, the current section (green) and
// the target plane (red); the ultrasound panel (bench/video/video_frames.h), a column per image
// plane of a multi-plane probe (probe.planes: each plane's section or B-mode image and its target
// contour; the 3-D view draws every plane); the strip chart of every plane's normalized feature
// errors with a cursor. Frames go to ffmpeg (H.264, yuv420p).
//
// Time: trace rows are sampled in simulated time at the video's frame rate, so the video plays in
// real time; at 25 fps and the 25 Hz servo rate that is one frame per row.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <limits>
#include <string>
#include <vector>

#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
#include "bench/video/video_frames.h"
#include "sim/render/renderer.h"
#include "sim/render/video_encoder.h"

namespace usvs::bench {

struct VideoOptions {
  int width = 1280, height = 720;   // even (yuv420p), at least 160x120
  double fps = 25;
  sim::RenderQuality quality;
  sim::VideoEncoderOptions encoder;
  double camera_azimuth_deg = 150;  // the free camera's direction (MuJoCo mjvCamera convention)
  double camera_elevation_deg = -22;
  // Playback: `speed` simulated seconds per video second (1: real time; 10 makes a 53 s episode
  // a 5.3 s video, rows skipped evenly); only the trace rows with time in [from_s, to_s].
  double speed = 1;
  double from_s = 0, to_s = std::numeric_limits<double>::infinity();
  // The episode's seed. A B-mode scene's panel (sensing.source bmode) re-renders each shown row's
  // image from it and the row's snake_frame (the speckle is fixed in the tissue, the noise drawn
  // per frame: the image the snake saw, up to the rounding of the traced pose) under the smoothed
  // snake contour the servo measured (green).
  std::uint64_t episode_seed = 0;
};

// The trace rows [first, first + count) whose time lies in [from_s, to_s]; count 0 when none.
struct RowWindow {
  int first = 0, count = 0;
};
RowWindow video_row_window(const std::vector<TraceRow>& trace, const VideoOptions& options);

// Parses "WIDTHxHEIGHT" (--video-size) into options; throws InputError naming `source` and the
// option, e.g. "command line: --video-size = 1281x720: expected WIDTHxHEIGHT, even, ...".
void parse_video_size(const std::string& text, VideoOptions& options, const std::string& source = "command line");
// Throws InputError for a size or fps out of range (fps in (0, 240]), a speed outside (0, 1000]
// or a window with from_s < 0 or to_s <= from_s.
void check_video_options(const VideoOptions& options, const std::string& source = "command line");

// Frames of a video of `rows` trace rows recorded at `servo_rate_hz`, played in real time at
// `fps`: round(rows fps / rate), at least 1; frame k shows row floor(k rate / fps). At a playback
// speed, pass servo_rate_hz * speed (more rows per video second).
int video_frame_count(int rows, double servo_rate_hz, double fps);
int video_row_of_frame(int frame, int rows, double servo_rate_hz, double fps);

struct VideoReport {
  std::string path;
  int frames = 0, rows = 0;
  int drawn = 0;           // frames composed (a row shown by several frames is drawn once)
  double wall_s = 0;       // everything: rendering, drawing, encoding
  double render_s = 0;     // MuJoCo's 3-D view only
  double compose_s = 0;    // slicing, rasterizing and drawing the panels
  double frames_per_second() const { return wall_s > 0 ? frames / wall_s : 0; }
};

// The frames of one episode. `model` and `trace` must outlive it. Throws sim::RenderUnavailable
// without OSMesa and std::invalid_argument for an empty trace.
class EpisodeVideo {
 public:
  EpisodeVideo(const SceneModel& model, const std::vector<TraceRow>& trace, const VideoOptions& options = {},
               std::string title = "");
  ~EpisodeVideo();
  EpisodeVideo(const EpisodeVideo&) = delete;
  EpisodeVideo& operator=(const EpisodeVideo&) = delete;

  int frame_count() const;
  int row_of_frame(int frame) const;
  const FrameLayout& layout() const;
  const FeatureErrorChart& chart() const;
  const sim::CameraView& camera() const;
  // The probe's section at trace row `row` (its true pose) and at the target pose.
  servo::Section section_at(int row) const;
  const servo::Section& desired_section() const;
  // The whole frame showing trace row `row`. Adds the time it took to `report` when given.
  sim::RgbImage compose_row(int row, VideoReport* report = nullptr);
  // Every frame into `encoder`, the 3-D views rendered on a second thread ahead of the frames
  // being composed and encoded on this one (the times go to `report`).
  void write_frames(sim::VideoEncoder& encoder, VideoReport& report);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Renders the trace into `path` (its directory is created). Fails before rendering anything with
// sim::EncoderError when ffmpeg is not found and sim::RenderUnavailable without OSMesa.
VideoReport write_episode_video(const SceneModel& model, const std::vector<TraceRow>& trace,
                                const std::string& path, const VideoOptions& options = {},
                                const std::string& title = "");
// One frame (trace row `row`; negative counts from the end) as a PNG.
void write_episode_still(const SceneModel& model, const std::vector<TraceRow>& trace, int row,
                         const std::string& png_path, const VideoOptions& options = {},
                         const std::string& title = "");

// What `usvs run --video` does once the episode has run: writes DIR/trace.csv and DIR/summary.json
// (bench/loop/episode_log.h), then renders the video from the result in memory. The results are on
// disk before the video starts, so they stay written when the video fails (its exception
// propagates: sim::EncoderError without ffmpeg, sim::RenderUnavailable without OSMesa).
VideoReport write_episode_and_video(const std::string& directory, const EpisodeResult& result,
                                    const SceneModel& model, const std::string& video_path,
                                    const VideoOptions& options = {});

// An episode written by `usvs run`: DIR/summary.json (its "config" is the resolved scene, paths
// absolute) and DIR/trace.csv. Throws InputError naming the file.
struct SavedEpisode {
  SceneConfig config;
  nlohmann::json summary;
  std::vector<TraceRow> trace;
};
SavedEpisode load_saved_episode(const std::string& directory);

// "NAME: STATUS after N iterations" from a summary (or the scene name alone).
std::string episode_title(const nlohmann::json& summary);
std::string episode_title(const SceneConfig& config, const EpisodeResult& result);

// `usvs render DIR`: rebuilds the scene from DIR/summary.json and renders DIR/trace.csv without
// simulating again: the video into `video_path` and/or one frame (trace row `still_row`, negative
// from the end) into `still_path` (either may be empty).
VideoReport render_saved_episode(const std::string& directory, const std::string& video_path,
                                 const VideoOptions& options = {}, const std::string& still_path = "",
                                 int still_row = -1);

}  // namespace usvs::bench
