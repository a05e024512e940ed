// Helpers shared by the test files: a fixture with a fresh directory per test, the message of
// the InputError an input raises, and ffprobe's view of a video file.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>

#include "sim/input_error.h"
#include "sim/video_encoder.h"

namespace usvs::test {

// Each test writes into its own fresh directory (named by `prefix`, the process and the test),
// removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  explicit TempDirTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = std::filesystem::path(::testing::TempDir()) /
                 (prefix_ + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(directory_);
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  std::string path(const std::string& name) const { return (directory_ / name).string(); }

  std::string write(const std::string& name, const std::string& contents) const {
    std::ofstream(path(name), std::ios::binary) << contents;
    return path(name);
  }

  std::filesystem::path directory_;

 private:
  std::string prefix_;
};

// The message of the usvs::InputError that `f` throws, or "no error".
inline std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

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
