#include "bench/video/episode_video.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>

#include "bench/loop/episode_log.h"
#include "servo/polar_contour.h"
#include "servo/se3.h"
#include "sim/imaging/bmode.h"
#include "sim/core/input_error.h"

#include "bench/loop/probe_planes.h"
#include "tests/video_test_support.h"

namespace usvs::bench {
namespace {

namespace fs = std::filesystem;

// One short episode of the default scene, shared by the tests.
struct Episode {
  SceneModel model{load_scene("asymmetric", {"stop.max_iterations=20"})};
  EpisodeResult result = run_episode(model);
};
const Episode& episode() {
  static const Episode e;
  return e;
}

std::string temp_dir(const std::string& name) {
  const std::string dir = testing::TempDir() + "/episode_video_" + name;
  fs::remove_all(dir);
  return dir;
}

VideoOptions small(int width = 160, int height = 120) {
  VideoOptions o;
  o.width = width;
  o.height = height;
  o.quality = {.shadows = false, .reflections = false, .samples = 0};
  o.encoder.preset = "ultrafast";
  return o;
}

[[maybe_unused]] sim::Rgb pixel_at(const sim::RgbImage& frame, const Eigen::Vector2d& p) {
  return frame.at(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

// Distance from p to the closed polyline.
[[maybe_unused]] double distance_to(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (std::size_t k = 0; k < polygon.size(); ++k) {
    const Eigen::Vector2d a = polygon[k], b = polygon[(k + 1) % polygon.size()];
    const double t = std::clamp((p - a).dot(b - a) / std::max(1e-300, (b - a).squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return best;
}

TEST(EpisodeVideo, OptionsAreValidated) {
  VideoOptions o;
  parse_video_size("640x360", o);
  EXPECT_EQ(o.width, 640);
  EXPECT_EQ(o.height, 360);
  for (const char* bad : {"641x360", "640x", "640x360x2", "big", "100x100", "8000x4000"}) {
    try {
      parse_video_size(bad, o);
      FAIL() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--video-size") << bad;
      EXPECT_EQ(e.file(), "command line");
    }
  }
  o = VideoOptions{};
  o.fps = 0;
  EXPECT_THROW(check_video_options(o), InputError);
  o.fps = 30;
  EXPECT_NO_THROW(check_video_options(o));
}

TEST(EpisodeVideo, TitlesNameSceneAndOutcome) {
  // The outcome, not "converged": a converged image at the wrong pose is not a success.
  nlohmann::json summary = {{"scene", "asymmetric"}, {"status", "converged"}, {"outcome", "ambiguous"}, {"iterations", 12}};
  EXPECT_EQ(episode_title(summary), "asymmetric: ambiguous after 12 iterations");
  summary["outcome"] = "recovered";
  EXPECT_EQ(episode_title(summary), "asymmetric: recovered after 12 iterations");
  // A failure by its status.
  summary["outcome"] = "failed";
  summary["status"] = "target_lost";
  EXPECT_EQ(episode_title(summary), "asymmetric: target_lost after 12 iterations");
  // A summary without outcomes: the status.
  EXPECT_EQ(episode_title(nlohmann::json{{"scene", "x"}, {"status", "converged"}, {"iterations", 3}}),
            "x: converged after 3 iterations");
  EXPECT_EQ(episode_title(nlohmann::json{{"scene", "x"}}), "x");
  SceneConfig config;
  config.name = "kidney";
  EpisodeResult result;
  result.status = EpisodeStatus::converged;
  result.outcome = Outcome::imprecise;
  result.iterations = 40;
  EXPECT_EQ(episode_title(config, result), "kidney: imprecise after 40 iterations");
}

TEST(EpisodeVideo, SavedEpisodeErrorsNameTheFile) {
  const std::string dir = temp_dir("broken");
  fs::create_directories(dir);
  EXPECT_THROW(load_saved_episode(dir), InputError);
  { std::ofstream(dir + "/summary.json") << "{\"scene\": \"x\"}"; }
  try {
    load_saved_episode(dir);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), dir + "/summary.json");
    EXPECT_EQ(error.field(), "config");
  }
}

TEST(EpisodeVideo, FramesSampleTheTraceInSimulatedTime) {
  // At the 25 Hz servo rate: 25 fps is one frame per row, 50 fps each row twice, 12.5 every other.
  EXPECT_EQ(video_frame_count(21, 25, 25), 21);
  EXPECT_EQ(video_frame_count(21, 25, 50), 42);
  EXPECT_EQ(video_frame_count(21, 25, 12.5), 11);
  EXPECT_EQ(video_frame_count(1, 25, 1), 1);
  for (int k = 0; k < 21; ++k) EXPECT_EQ(video_row_of_frame(k, 21, 25, 25), k);
  EXPECT_EQ(video_row_of_frame(0, 21, 25, 50), 0);
  EXPECT_EQ(video_row_of_frame(1, 21, 25, 50), 0);
  EXPECT_EQ(video_row_of_frame(7, 21, 25, 50), 3);
  EXPECT_EQ(video_row_of_frame(41, 21, 25, 50), 20);
  EXPECT_EQ(video_row_of_frame(3, 21, 25, 12.5), 6);
  EXPECT_EQ(video_row_of_frame(10, 21, 25, 12.5), 20);
  EXPECT_EQ(video_row_of_frame(99, 21, 25, 12.5), 20);  // clamped
}

TEST(EpisodeVideo, SpeedAndWindowMakeShortVideos) {
  // 1000 rows at 25 Hz (40 s): ten times faster is 100 frames at 25 fps, every tenth row.
  EXPECT_EQ(video_frame_count(1000, 25 * 10.0, 25), 100);
  EXPECT_EQ(video_row_of_frame(7, 1000, 25 * 10.0, 25), 70);
  // The window keeps the rows with time in [from, to].
  std::vector<TraceRow> trace(100);
  for (int k = 0; k < 100; ++k) trace[k].time = 0.04 * k;
  VideoOptions o;
  o.from_s = 1.0, o.to_s = 2.0;
  const RowWindow w = video_row_window(trace, o);
  EXPECT_EQ(w.first, 25);
  EXPECT_EQ(w.count, 26);  // t = 1.00, 1.04, ..., 2.00
  o.from_s = 5;
  o.to_s = 6;
  EXPECT_EQ(video_row_window(trace, o).count, 0);
  // Bad values are input errors naming the option.
  VideoOptions bad;
  bad.speed = 0;
  EXPECT_THROW(check_video_options(bad), InputError);
  bad = VideoOptions{};
  bad.from_s = 2, bad.to_s = 1;
  try {
    check_video_options(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--to");
  }
}

#ifndef USVS_HAS_OSMESA
TEST(EpisodeVideo, WithoutOsmesaFailsClearlyAfterTheResultsAreWritten) {
  if (!test::have_ffmpeg()) GTEST_SKIP() << "no ffmpeg";
  const std::string dir = temp_dir("no_osmesa");
  EXPECT_THROW(write_episode_and_video(dir, episode().result, episode().model, dir + "/video.mp4", small()),
               sim::RenderUnavailable);
  EXPECT_TRUE(fs::exists(dir + "/trace.csv"));
  EXPECT_TRUE(fs::exists(dir + "/summary.json"));
}
#else

TEST(EpisodeVideo, WritesOneH264FramePerTraceRow) {
  if (!test::have_ffmpeg()) GTEST_SKIP() << "no ffmpeg";
  const auto& e = episode();
  ASSERT_GE(e.result.trace.size(), 20u);
  const std::string dir = temp_dir("h264");
  const VideoReport report = write_episode_video(e.model, e.result.trace, dir + "/episode.mp4", small(320, 180));
  const int rows = static_cast<int>(e.result.trace.size());
  EXPECT_EQ(report.frames, rows);
  EXPECT_EQ(report.rows, rows);
  EXPECT_GT(report.frames_per_second(), 0);
  EXPECT_EQ(test::probe_video(dir + "/episode.mp4"), "h264,320,180,yuv420p," + std::to_string(rows));
}

TEST(EpisodeVideo, FrameRateSetsTheFrameCountOfTheFile) {
  if (!test::have_ffmpeg()) GTEST_SKIP() << "no ffmpeg";
  const auto& e = episode();
  const int rows = static_cast<int>(e.result.trace.size());
  VideoOptions fast = small();
  fast.fps = 50;  // twice the 25 Hz servo rate: every row twice, real time
  const std::string dir = temp_dir("fps50");
  write_episode_video(e.model, e.result.trace, dir + "/fast.mp4", fast);
  EXPECT_EQ(test::probe_video(dir + "/fast.mp4"), "h264,160,120,yuv420p," + std::to_string(2 * rows));
}

TEST(EpisodeVideo, UltrasoundPanelShowsGreenCurrentAndRedDesiredContours) {
  const auto& e = episode();
  EpisodeVideo video(e.model, e.result.trace, small(640, 360));
  const FrameLayout& L = video.layout();
  const sim::ProbeGeometry& probe = e.model.config.probe;
  const int row = 0;  // at the start offset: the two sections differ most
  const sim::RgbImage frame = video.compose_row(row);
  ASSERT_EQ(frame.width, 640);
  ASSERT_EQ(frame.height, 360);
  // The sections computed here, independently of the video: at the trace's true pose and at the
  // target.
  const servo::Section current = e.model.slicer.slice(servo::pose_from_vector(e.result.trace[row].pose)).contours;
  const servo::Section desired = e.model.slicer.slice(e.model.config.target).contours;
  EXPECT_EQ(video.section_at(row).size(), current.size());
  EXPECT_EQ(video.desired_section().size(), desired.size());
  ASSERT_FALSE(current.empty());
  ASSERT_FALSE(desired.empty());

  int green = 0, checked = 0;
  for (const servo::Contour& c : current)
    for (const Eigen::Vector2d& p : c.points) {
      if (!probe.contains(p)) continue;
      ++checked;
      green += pixel_at(frame, image_plane_to_pixel(L, probe, p)) == kCurrentContourColor;
    }
  ASSERT_GT(checked, 20);
  EXPECT_EQ(green, checked);

  // Desired contour points more than 2.5 pixels from the current contour are red.
  std::vector<std::vector<Eigen::Vector2d>> current_pixels;
  for (const servo::Contour& c : current) {
    current_pixels.emplace_back();
    for (const Eigen::Vector2d& p : c.points) current_pixels.back().push_back(image_plane_to_pixel(L, probe, p));
  }
  int red = 0, apart = 0;
  for (const servo::Contour& c : desired)
    for (const Eigen::Vector2d& p : c.points) {
      const Eigen::Vector2d q = image_plane_to_pixel(L, probe, p);
      double d = 1e300;
      for (const auto& poly : current_pixels) d = std::min(d, distance_to(poly, q));
      if (!probe.contains(p) || d < 2.5) continue;
      ++apart;
      red += pixel_at(frame, q) == kDesiredContourColor;
    }
  ASSERT_GT(apart, 10) << "the start and target sections should differ by a few pixels";
  EXPECT_EQ(red, apart);

  // The 3-D view is a picture, not a flat fill: many distinct colours.
  std::set<int> colours;
  for (int y = L.view.y; y < L.view.bottom(); y += 4)
    for (int x = L.view.x; x < L.view.right(); x += 4) {
      const sim::Rgb c = frame.at(x, y);
      colours.insert((c.r << 16) | (c.g << 8) | c.b);
    }
  EXPECT_GT(colours.size(), 100u);
  // The chart's cursor is at this row.
  EXPECT_EQ(frame.at(video.chart().cursor_x(row), L.chart.y + L.chart.height / 2), (sim::Rgb{255, 255, 255}));
}

TEST(EpisodeVideo, MissingFfmpegFailsClearlyAfterTheResultsAreWritten) {
  const auto& e = episode();
  const std::string dir = temp_dir("no_ffmpeg");
  VideoOptions o = small();
  o.encoder.ffmpeg = "/nonexistent/ffmpeg";
  try {
    write_episode_and_video(dir, e.result, e.model, dir + "/video.mp4", o);
    FAIL() << "expected EncoderError";
  } catch (const sim::EncoderError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("ffmpeg"), std::string::npos) << message;
    EXPECT_NE(message.find("/nonexistent/ffmpeg"), std::string::npos) << message;
  }
  EXPECT_TRUE(fs::exists(dir + "/trace.csv"));
  EXPECT_TRUE(fs::exists(dir + "/summary.json"));
  EXPECT_FALSE(fs::exists(dir + "/video.mp4"));
}

TEST(EpisodeVideo, RendersASavedEpisodeAsTheEpisodeInMemory) {
  if (!test::have_ffmpeg()) GTEST_SKIP() << "no ffmpeg";
  const auto& e = episode();
  const std::string dir = temp_dir("saved");
  write_episode(dir, e.result, e.model.config);
  const VideoReport report = render_saved_episode(dir, dir + "/replay.mp4", small(), dir + "/still.png", 5);
  const int rows = static_cast<int>(e.result.trace.size());
  EXPECT_EQ(report.frames, rows);
  EXPECT_EQ(test::probe_video(dir + "/replay.mp4"), "h264,160,120,yuv420p," + std::to_string(rows));
  EXPECT_TRUE(fs::exists(dir + "/still.png"));

  // The trace and scene read back give the very frame the in-memory episode gives.
  const SavedEpisode saved = load_saved_episode(dir);
  ASSERT_EQ(saved.trace.size(), e.result.trace.size());
  const SceneModel model(saved.config);
  EpisodeVideo from_disk(model, saved.trace, small(), "title");
  EpisodeVideo in_memory(e.model, e.result.trace, small(), "title");
  EXPECT_EQ(from_disk.compose_row(7).pixels, in_memory.compose_row(7).pixels);
}

TEST(EpisodeVideo, ABmodeSceneShowsTheImageTheSnakeSawAndItsContour) {
  // A short soft-tissue-bmode episode: each row keeps its B-mode frame number and the snake's
  // polar contour; the panel re-renders that frame from the episode's seed and draws the contour.
  const SceneModel model(load_scene("soft-tissue-bmode", {"start.iterations=5", "stop.max_iterations=5"}));
  const EpisodeResult result = run_episode(model, {.seed = 3, .record_trace = true});
  ASSERT_GE(result.trace.size(), 8u) << result.reason;
  const TraceRow& row = result.trace[6];
  ASSERT_GE(row.snake_frame, 0);
  ASSERT_EQ(static_cast<int>(row.snake_radii.size()), model.config.polar_angles);
  EXPECT_EQ(result.trace[7].snake_frame, row.snake_frame + 1);  // one image per row, in order

  VideoOptions options = small(640, 360);
  options.episode_seed = 3;
  EpisodeVideo video(model, result.trace, options);
  const sim::RgbImage frame = video.compose_row(6);
  const FrameLayout& L = video.layout();
  const sim::ProbeGeometry& probe = model.config.probe;
  // The image the snake saw, rendered here on its own, sampled where the panel shows it.
  const sim::BmodeSimulator simulator(model.config.bmode.image, probe, 3);
  const Eigen::Isometry3d X_OS = servo::pose_from_vector(row.pose);
  const sim::BmodeFrame seen = simulator.render(sim::elevation_cuts(model.slicer, X_OS, simulator.cut_offsets()), X_OS,
                                                static_cast<std::uint64_t>(row.snake_frame));
  const sim::BmodeFrame other = simulator.render(sim::elevation_cuts(model.slicer, X_OS, simulator.cut_offsets()), X_OS,
                                                 static_cast<std::uint64_t>(row.snake_frame + 100));
  int same = 0, same_other = 0, grey = 0, checked = 0;
  const servo::PolarRays rays(model.config.polar_angles);
  std::vector<Eigen::Vector2d> contour;
  for (std::size_t k = 0; k < row.snake_radii.size(); ++k)
    if (std::isfinite(row.snake_radii[k])) contour.push_back(row.snake_centre + row.snake_radii[k] * rays.direction(k));
  for (int y = L.ultrasound_image.y + 2; y < L.ultrasound_image.bottom() - 30; y += 3)
    for (int x = L.ultrasound_image.x + 2; x < L.ultrasound_image.right() - 2; x += 3) {
      const Eigen::Vector2d p((x - L.ultrasound_image.x + 0.5) / L.ultrasound_image.width * probe.width - 0.5 * probe.width,
                              (y - L.ultrasound_image.y + 0.5) / L.ultrasound_image.height * probe.depth);
      const sim::Rgb c = frame.at(x, y);
      if (c.r != c.g || c.g != c.b) continue;  // a contour
      ++checked;
      grey += c.r > 20;
      same += std::abs(c.r - seen.image.sample(p.x(), p.y())) <= 1.0f;
      same_other += std::abs(c.r - other.image.sample(p.x(), p.y())) <= 1.0f;
    }
  ASSERT_GT(checked, 1000);
  EXPECT_GT(grey, checked / 50);            // the tissue is drawn, not a binary fill
  EXPECT_GT(same, 0.97 * checked);          // the very image the snake saw
  EXPECT_LT(same_other, same - checked / 50);  // another frame's noise does not match as well
  int green = 0;
  for (const Eigen::Vector2d& p : contour) green += pixel_at(frame, image_plane_to_pixel(L, probe, p)) == kCurrentContourColor;
  EXPECT_GT(green, 0.9 * contour.size());

  // DIR/contour.csv keeps the frames and contours (radii to 10 micrometres) for usvs render.
  const std::string dir = temp_dir("bmode");
  write_episode(dir, result, model.config);
  const SavedEpisode saved = load_saved_episode(dir);
  ASSERT_EQ(saved.trace.size(), result.trace.size());
  for (std::size_t i = 0; i < result.trace.size(); ++i) {
    EXPECT_EQ(saved.trace[i].snake_frame, result.trace[i].snake_frame);
    ASSERT_EQ(saved.trace[i].snake_radii.size(), result.trace[i].snake_radii.size());
    EXPECT_LT((saved.trace[i].snake_centre - result.trace[i].snake_centre).norm(), 1e-6);
    for (std::size_t k = 0; k < result.trace[i].snake_radii.size(); ++k) {
      const double a = result.trace[i].snake_radii[k], b = saved.trace[i].snake_radii[k];
      if (std::isfinite(a)) EXPECT_NEAR(a, b, 5.01e-6);
      else EXPECT_TRUE(std::isnan(b));
    }
  }
  // A geometry scene writes none, and removes a stale one.
  write_episode(dir, episode().result, episode().model.config);
  EXPECT_FALSE(fs::exists(dir + "/contour.csv"));
}

// A biplane probe's video shows both planes, side by side: each column its own plane's section
// (green) and target section (red), computed here apart from the video.
TEST(EpisodeVideo, AMultiPlaneProbeShowsEveryPlane) {
  const SceneModel model(load_scene("ellipsoid", {"probe.planes=biplane", "stop.max_iterations=10"}));
  const EpisodeResult result = run_episode(model, {.seed = 1, .record_trace = true});
  ASSERT_GE(result.trace.size(), 2u) << result.reason;
  EpisodeVideo video(model, result.trace, small(640, 360));
  const FrameLayout& L = video.layout();
  ASSERT_EQ(L.plane_images.size(), 2u);
  EXPECT_LE(L.plane_images[0].right(), L.plane_images[1].x);  // side by side, apart
  const sim::ProbeGeometry& probe = model.config.probe;
  const sim::RgbImage frame = video.compose_row(0);
  const Eigen::Isometry3d X_OS = servo::pose_from_vector(result.trace[0].pose);
  const Eigen::Isometry3d& X_SP = model.config.extra_planes[0];
  for (int plane = 0; plane < 2; ++plane) {
    const FrameLayout column = plane_layout(L, plane);
    const Eigen::Isometry3d X = plane == 0 ? X_OS : X_OS * X_SP;
    const Eigen::Isometry3d X_target = plane == 0 ? model.config.target : model.config.target * X_SP;
    const servo::Section current = model.slicer.slice(X).contours, desired = model.slicer.slice(X_target).contours;
    ASSERT_FALSE(current.empty()) << plane;
    int green = 0, red = 0, checked = 0, checked_desired = 0;
    for (const servo::Contour& c : current)
      for (const Eigen::Vector2d& p : c.points)
        if (probe.contains(p)) ++checked, green += pixel_at(frame, image_plane_to_pixel(column, probe, p)) == kCurrentContourColor;
    for (const servo::Contour& c : desired)
      for (const Eigen::Vector2d& p : c.points)
        if (probe.contains(p)) {
          const sim::Rgb colour = pixel_at(frame, image_plane_to_pixel(column, probe, p));
          ++checked_desired, red += colour == kDesiredContourColor || colour == kCurrentContourColor;
        }
    ASSERT_GT(checked, 20) << plane;
    EXPECT_GT(green, 0.95 * checked) << "plane " << plane + 1;
    EXPECT_GT(red, 0.95 * checked_desired) << "plane " << plane + 1;
  }
  // The two planes' sections differ: the columns are not copies.
  int differ = 0;
  const sim::PixelRect& a = L.plane_images[0];
  const sim::PixelRect& b = L.plane_images[1];
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) differ += !(frame.at(a.x + x, a.y + y) == frame.at(b.x + x, b.y + y));
  EXPECT_GT(differ, a.width * a.height / 50);
}

// A biplane B-mode scene: the second column is the second plane's own image of that frame, its
// speckle and noise drawn from the plane's sensor seed (plane_sensor_seed), not the probe plane's.
TEST(EpisodeVideo, ABiplaneBmodeSceneShowsEachPlanesOwnImage) {
  const SceneModel model(load_scene("anatomy-bmode", {"start.iterations=3", "stop.max_iterations=3"}));
  ASSERT_EQ(model.config.extra_planes.size(), 1u);
  const EpisodeResult result = run_episode(model, {.seed = 5, .record_trace = true});
  ASSERT_GE(result.trace.size(), 2u) << result.reason;
  const TraceRow& row = result.trace.back();
  ASSERT_GE(row.snake_frame, 0);
  VideoOptions options = small(640, 360);
  options.episode_seed = 5;
  EpisodeVideo video(model, result.trace, options);
  const sim::RgbImage frame = video.compose_row(static_cast<int>(result.trace.size()) - 1);
  const FrameLayout column = plane_layout(video.layout(), 1);
  const sim::ProbeGeometry& probe = model.config.probe;
  const Eigen::Isometry3d X_OP = servo::pose_from_vector(row.pose) * model.config.extra_planes[0];
  const auto render = [&](std::uint64_t seed) {
    const sim::BmodeSimulator simulator(model.config.bmode.image, probe, seed);
    return simulator.render(sim::bmode_cuts(model.slicer, model.world->structure_slicers(), X_OP, simulator.cut_offsets()),
                            X_OP, static_cast<std::uint64_t>(row.snake_frame));
  };
  const sim::BmodeFrame own = render(plane_sensor_seed(5, 2)), probes = render(5);
  int same = 0, same_probes = 0, checked = 0;
  const sim::PixelRect& r = column.ultrasound_image;
  for (int y = r.y + 2; y < r.bottom() - 30; y += 3)
    for (int x = r.x + 2; x < r.right() - 2; x += 3) {
      const sim::Rgb c = frame.at(x, y);
      if (c.r != c.g || c.g != c.b) continue;  // a contour
      const Eigen::Vector2d p((x - r.x + 0.5) / r.width * probe.width - 0.5 * probe.width, (y - r.y + 0.5) / r.height * probe.depth);
      ++checked;
      same += std::abs(c.r - own.image.sample(p.x(), p.y())) <= 1.0f;
      same_probes += std::abs(c.r - probes.image.sample(p.x(), p.y())) <= 1.0f;
    }
  ASSERT_GT(checked, 1000);
  EXPECT_GT(same, 0.97 * checked);
  EXPECT_LT(same_probes, same - checked / 50);
}

TEST(EpisodeVideo, ARowWithoutAFiniteStateIsDrawnEmpty) {
  const auto& e = episode();
  std::vector<TraceRow> trace = e.result.trace;
  trace[4].joints[2] = std::nan("");
  trace[4].pose[0] = std::nan("");
  EpisodeVideo video(e.model, trace, small(320, 180));
  const sim::RgbImage frame = video.compose_row(4);
  const FrameLayout& L = video.layout();
  EXPECT_EQ(frame.at(L.view.x + 2, L.view.bottom() - 2), kImageBackgroundColor);
  // The ultrasound image is empty: no section pixels.
  int section = 0;
  for (int y = L.ultrasound_image.y; y < L.ultrasound_image.bottom(); ++y)
    for (int x = L.ultrasound_image.x; x < L.ultrasound_image.right(); ++x)
      section += frame.at(x, y) == kSectionFillColor || frame.at(x, y) == kCurrentContourColor;
  EXPECT_EQ(section, 0);
  EXPECT_NO_THROW(video.compose_row(5));
}

TEST(EpisodeVideo, RenderingLeavesTheEpisodeUnchanged) {
  const auto& e = episode();
  EpisodeVideo video(e.model, e.result.trace, small());
  video.compose_row(3);
  const EpisodeResult again = run_episode(e.model);
  ASSERT_EQ(again.trace.size(), e.result.trace.size());
  EXPECT_EQ(again.status, e.result.status);
  for (std::size_t i = 0; i < again.trace.size(); ++i) {
    EXPECT_EQ(again.trace[i].pose, e.result.trace[i].pose) << i;
    EXPECT_EQ(again.trace[i].joints, e.result.trace[i].joints) << i;
    EXPECT_EQ(again.trace[i].v_command, e.result.trace[i].v_command) << i;
  }
}

#endif

}  // namespace
}  // namespace usvs::bench
