#include "bench/env/servo_env.h"

#include <algorithm>
#include <stdexcept>

#include "sim/imaging/imager.h"

namespace usvs::bench {

servo::Vector6d AgentSpec::twist(const servo::Vector6d& action) const {
  servo::Vector6d v = action;
  for (int k = 0; k < 6; ++k) {
    const double bound = normalized ? 1.0 : scale[k];
    v[k] = std::clamp(v[k], -bound, bound);
    if (normalized) v[k] *= scale[k];
  }
  return v;
}

double reward(const ServoEnv& env, const AgentSpec& agent) {
  double r = -env.normalized_error().norm();
  if (env.converged()) r += agent.success_bonus;
  else if (env.failed()) r -= agent.failure_penalty;
  return r;
}

ServoEnv::ServoEnv(const SceneModel& model, const ServoEnvOptions& options) : options_(options), episode_(model, {.record_trace = false, .time_stages = false}) {}

const servo::GrayImage& ServoEnv::bmode_image() const {
  static const servo::GrayImage empty;
  const servo::GrayImage* image = started_ ? episode_.sensor().image() : nullptr;
  return image ? *image : empty;
}

void ServoEnv::take_image() {
  if (options_.binary_image && episode_.observation().usable())
    image_ = sim::rasterize(episode_.section().contours, config().probe);
}

bool ServoEnv::reset(std::uint64_t seed, const std::optional<servo::Vector6d>& start_offset) {
  steps_ = 0;
  result_.reset();
  image_ = {};
  started_ = true;
  const bool started = episode_.reset(seed, start_offset);
  max_steps_ = options_.max_steps >= 0 ? options_.max_steps : std::max(episode_.image_limit() - 1, 0);
  if (started) take_image();
  return started;
}

void ServoEnv::step(const servo::Vector6d& v_S) {
  episode_.step(v_S);
  ++steps_;
  take_image();
  if (!episode_.done() && steps_ >= max_steps_) episode_.truncate();
}

const EpisodeResult& ServoEnv::result() {
  if (!episode_.done()) throw std::logic_error("ServoEnv::result: the episode is not over");
  if (!result_) result_ = episode_.finish();
  return *result_;
}

}  // namespace usvs::bench
