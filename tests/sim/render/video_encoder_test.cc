#include "sim/render/video_encoder.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "tests/video_test_support.h"

namespace usvs::sim {
namespace {

TEST(VideoEncoder, FindsExecutablesOnPath) {
  EXPECT_FALSE(find_executable("sh").empty());
  EXPECT_EQ(find_executable("/bin/sh"), "/bin/sh");
  EXPECT_EQ(find_executable("usvs-no-such-program"), "");
  EXPECT_EQ(find_executable("/nonexistent/ffmpeg"), "");
  EXPECT_EQ(find_executable(""), "");
}

TEST(VideoEncoder, MissingFfmpegFailsWithAClearMessage) {
  try {
    VideoEncoder encoder(testing::TempDir() + "/never.mp4", 64, 48, 25, {.ffmpeg = "/nonexistent/ffmpeg"});
    FAIL() << "expected EncoderError";
  } catch (const EncoderError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("ffmpeg"), std::string::npos) << message;
    EXPECT_NE(message.find("/nonexistent/ffmpeg"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_FALSE(std::filesystem::exists(testing::TempDir() + "/never.mp4"));
}

TEST(VideoEncoder, RejectsOddSizesAndBadRates) {
  EXPECT_THROW(VideoEncoder("x.mp4", 65, 48, 25), std::invalid_argument);
  EXPECT_THROW(VideoEncoder("x.mp4", 64, 0, 25), std::invalid_argument);
  EXPECT_THROW(VideoEncoder("x.mp4", 64, 48, 0), std::invalid_argument);
}

TEST(VideoEncoder, AnEncoderThatDiesIsAnErrorNotASignal) {
  // /bin/false exits at once: writing to it must throw, not kill the process with SIGPIPE.
  EXPECT_THROW(
      {
        VideoEncoder encoder(testing::TempDir() + "/dead.mp4", 64, 48, 25, {.ffmpeg = "/bin/false"});
        const RgbImage frame(64, 48);
        for (int k = 0; k < 400; ++k) encoder.write(frame);
        encoder.finish();
      },
      EncoderError);
}

TEST(VideoEncoder, WritesH264InYuv420p) {
  if (!test::have_ffmpeg()) GTEST_SKIP() << "no ffmpeg";
  const std::string path = testing::TempDir() + "/video_encoder_test.mp4";
  {
    VideoEncoder encoder(path, 64, 48, 25);
    for (int k = 0; k < 12; ++k) {
      RgbImage frame(64, 48, {static_cast<std::uint8_t>(20 * k), 80, 160});
      fill_rect(frame, {k * 4, 10, 8, 8}, {255, 255, 255});
      encoder.write(frame);
    }
    EXPECT_EQ(encoder.frames_written(), 12);
    EXPECT_THROW(encoder.write(RgbImage(32, 48)), std::invalid_argument);
    encoder.finish();
  }
  EXPECT_EQ(test::probe_video(path), "h264,64,48,yuv420p,12");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace usvs::sim
