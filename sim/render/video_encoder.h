// H.264 video files through an `ffmpeg` child process: raw RGB frames are piped to its stdin
// (popen), ffmpeg encodes them with libx264 into yuv420p, the pixel format every player reads.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

#include "sim/render/frame_canvas.h"

namespace usvs::sim {

// The encoder cannot run: ffmpeg is not on PATH (or not executable), or it failed. One line.
class EncoderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct VideoEncoderOptions {
  std::string ffmpeg = "ffmpeg";  // an executable on PATH, or a path
  int crf = 20;                   // x264 constant rate factor (0 lossless .. 51)
  std::string preset = "veryfast";
};

// The absolute path of `program` (searched on PATH unless it contains a '/'), or "" when it is
// not an executable file.
std::string find_executable(const std::string& program);

class VideoEncoder {
 public:
  // Starts ffmpeg writing `path` (its directory must exist) at `fps` frames per second. Throws
  // EncoderError when ffmpeg cannot be found or started, std::invalid_argument for an odd or
  // non-positive size (yuv420p needs even sizes) or fps outside (0, 1000].
  VideoEncoder(const std::string& path, int width, int height, double fps,
               const VideoEncoderOptions& options = {});
  // Closes the pipe if finish() was not called (the file may then be incomplete).
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  // Appends one frame of exactly width x height. Throws EncoderError when ffmpeg stopped reading.
  void write(const RgbImage& frame);
  // Waits for ffmpeg to finish the file; throws EncoderError when it failed.
  void finish();

  int frames_written() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int width_, height_;
  int frames_ = 0;
  FILE* pipe_ = nullptr;
};

}  // namespace usvs::sim
