#include "sim/render/video_encoder.h"

#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace usvs::sim {
namespace {

// One argument for sh -c, single-quoted.
std::string shell_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

bool is_executable_file(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

std::string exit_description(int status) {
  if (status == -1) return "could not be waited for (" + std::string(std::strerror(errno)) + ")";
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
  return "ended with status " + std::to_string(status);
}

// Writes to the pipe with SIGPIPE blocked on this thread, so that ffmpeg dying makes the write
// fail with EPIPE instead of killing the process; a SIGPIPE raised meanwhile is consumed.
bool write_all(FILE* pipe, const std::uint8_t* data, std::size_t size) {
  sigset_t pipe_set, old_set;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  sigset_t pending_before;
  sigpending(&pending_before);
  const bool already_pending = sigismember(&pending_before, SIGPIPE) == 1;
  const std::size_t written = std::fwrite(data, 1, size, pipe);
  const bool ok = written == size && std::fflush(pipe) == 0;
  if (!ok && !already_pending) {
    const timespec no_wait{0, 0};
    while (sigtimedwait(&pipe_set, nullptr, &no_wait) == SIGPIPE) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  return ok;
}

}  // namespace

std::string find_executable(const std::string& program) {
  if (program.empty()) return "";
  if (program.find('/') != std::string::npos) return is_executable_file(program) ? program : "";
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + program;
    if (is_executable_file(candidate)) return candidate;
  }
  return "";
}

VideoEncoder::VideoEncoder(const std::string& path, int width, int height, double fps,
                           const VideoEncoderOptions& options)
    : path_(path), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2) {
    throw std::invalid_argument("VideoEncoder: frame size " + std::to_string(width) + "x" +
                                std::to_string(height) + ": expected even positive sizes (yuv420p)");
  }
  if (!(fps > 0 && fps <= 1000)) {
    throw std::invalid_argument("VideoEncoder: fps = " + std::to_string(fps) + ": expected (0, 1000]");
  }
  const std::string ffmpeg = find_executable(options.ffmpeg);
  if (ffmpeg.empty()) {
    throw EncoderError("video encoding needs ffmpeg: '" + options.ffmpeg +
                       "' is not an executable on PATH (install it: apt-get install ffmpeg)");
  }
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.9g", fps);
  std::ostringstream command;
  command << "exec " << shell_quote(ffmpeg)
          << " -hide_banner -loglevel error -nostats -y -f rawvideo -pix_fmt rgb24 -video_size "
          << width << "x" << height << " -framerate " << rate << " -i pipe:0 -an -c:v libx264"
          << " -preset " << shell_quote(options.preset) << " -crf " << options.crf
          << " -pix_fmt yuv420p -movflags +faststart " << shell_quote(path);
  pipe_ = ::popen(command.str().c_str(), "w");
  if (!pipe_) {
    throw EncoderError("could not start ffmpeg (" + std::string(std::strerror(errno)) + ")");
  }
}

VideoEncoder::~VideoEncoder() {
  if (pipe_) ::pclose(pipe_);
}

void VideoEncoder::write(const RgbImage& frame) {
  if (frame.width != width_ || frame.height != height_) {
    throw std::invalid_argument("VideoEncoder::write: a " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + " frame for a " +
                                std::to_string(width_) + "x" + std::to_string(height_) + " video");
  }
  if (!pipe_) throw EncoderError("ffmpeg writing " + path_ + " is already closed");
  if (!write_all(pipe_, frame.pixels.data(), frame.pixels.size())) {
    const int status = ::pclose(pipe_);
    pipe_ = nullptr;
    throw EncoderError("ffmpeg stopped reading frames for " + path_ + ": it " + exit_description(status));
  }
  ++frames_;
}

void VideoEncoder::finish() {
  if (!pipe_) throw EncoderError("ffmpeg writing " + path_ + " is already closed");
  const int status = ::pclose(pipe_);
  pipe_ = nullptr;
  if (status != 0) throw EncoderError("ffmpeg failed writing " + path_ + ": it " + exit_description(status));
}

}  // namespace usvs::sim
