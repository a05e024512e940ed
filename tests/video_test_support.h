// Helpers of the video tests: ffprobe's view of a video file and whether ffmpeg is installed.
#pragma once

#include <array>
#include <cstdio>
#include <memory>
#include <string>

#include "sim/render/video_encoder.h"

namespace usvs::test {

// ffprobe's answer for the first video stream of `path`: "codec,width,height,pix_fmt,frames".
inline std::string probe_video(const std::string& path) {
  const std::string command = "ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                              "stream=codec_name,width,height,pix_fmt,nb_read_frames -of csv=p=0 '" +
                              path + "' 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), &pclose);
  std::string out;
  std::array<char, 256> buffer;
  while (pipe && fgets(buffer.data(), buffer.size(), pipe.get())) out += buffer.data();
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

// Whether ffmpeg and ffprobe are on PATH (the video tests skip without them).
inline bool have_ffmpeg() {
  return !sim::find_executable("ffmpeg").empty() && !sim::find_executable("ffprobe").empty();
}

}  // namespace usvs::test
