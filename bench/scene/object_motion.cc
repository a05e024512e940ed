#include "bench/scene/object_motion.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "bench/scene/seeds.h"
#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;
namespace {

constexpr double kRadians = std::numbers::pi / 180;

Eigen::Vector3d unit_vector(const JsonFields& f, const std::string& key, const std::vector<double>& fallback) {
  const std::vector<double> v = f.numbers(key, fallback, 3);
  const Eigen::Vector3d u(v[0], v[1], v[2]);
  if (!(u.norm() > 1e-12))
    throw InputError(f.file(), f.field(key), "[" + InputError::number(v[0]) + "," + InputError::number(v[1]) + "," +
                                                 InputError::number(v[2]) + "]", "a non-zero direction (three numbers)");
  return u.normalized();
}

double uniform(std::uint64_t seed, std::uint64_t k) {
  return static_cast<double>(splitmix64(seed + (k + 1) * kSplitmixGamma) >> 11) * 0x1.0p-53;
}

}  // namespace

const char* motion_model_name(MotionModel m) {
  switch (m) {
    case MotionModel::none: return "none";
    case MotionModel::breathing: return "breathing";
    case MotionModel::drift: return "drift";
    case MotionModel::trajectory: return "trajectory";
  }
  return "?";
}

MotionConfig parse_motion(const JsonFields& f, const std::string& base) {
  MotionConfig c;
  const std::string model = f.choice("model", "breathing", {"breathing", "drift", "trajectory"});
  if (model == "breathing") {
    c.model = MotionModel::breathing;
    servo::LujanParameters& p = c.breathing.lujan;
    p.amplitude = 1e-3 * f.number("amplitude_mm", 12, 0, 200);
    p.period = f.number("period_s", 4, 0.1, 1000);
    p.n = f.integer("n", 2, 1, 10);
    p.phase = kRadians * f.number("phase_deg", 90, -360, 360);
    c.breathing.direction = unit_vector(f, "direction", {0, 0, 1});
    c.breathing.rotation_amplitude = kRadians * f.number("rotation_deg", 0, 0, 90);
    c.breathing.rotation_axis = unit_vector(f, "rotation_axis", {1, 0, 0});
    c.period_jitter = f.number("period_jitter", 0, 0, 0.3);
    c.amplitude_jitter = f.number("amplitude_jitter", 0, 0, 0.3);
  } else if (model == "drift") {
    c.model = MotionModel::drift;
    const std::vector<double> v = f.numbers("twist", {0, 0, 0, 0, 0, 0}, 6);
    c.drift.twist = Eigen::Map<const servo::Vector6d>(v.data());
  } else {
    c.model = MotionModel::trajectory;
    const std::string written = f.text("file", "");
    if (written.empty()) throw InputError(f.file(), f.field("file"), "\"\"", "a trajectory CSV file (t,tx,ty,tz,rx,ry,rz)");
    const fs::path p(written);
    c.trajectory_file = (p.is_absolute() ? p : fs::path(base) / p).lexically_normal().string();
    if (!fs::is_regular_file(c.trajectory_file))
      throw InputError(f.file(), f.field("file"), "\"" + written + "\"", "an existing trajectory CSV file (not found at " +
                                                                             c.trajectory_file + ")");
    c.trajectory = read_trajectory_csv(c.trajectory_file);
  }
  c.hold_s = f.number("hold_s", 0, 0, 1e6);
  f.finish();
  return c;
}

servo::TrajectoryMotion read_trajectory_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "trajectory", "", "a readable CSV file");
  servo::TrajectoryMotion t;
  std::string line;
  long number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream cells(line);
    double v[7];
    int read = 0;
    while (read < 7 && cells >> v[read]) ++read;
    std::string rest;
    const bool whole = read == 7 && !(cells >> rest);
    if (!whole) {
      if (t.times.empty() && number == 1) continue;  // a header
      throw InputError(path, "line " + std::to_string(number), "'" + line.substr(0, 80) + "'",
                       "seven numbers: t tx ty tz rx ry rz (s, m, rad)");
    }
    if (!std::all_of(v, v + 7, [](double x) { return std::isfinite(x); }) || (!t.times.empty() && v[0] <= t.times.back()))
      throw InputError(path, "line " + std::to_string(number), "'" + line.substr(0, 80) + "'",
                       "finite numbers with a time after the previous line's");
    t.times.push_back(v[0]);
    t.poses.push_back(servo::pose_from_vector(Eigen::Map<const servo::Vector6d>(v + 1)));
  }
  if (t.times.empty()) throw InputError(path, "trajectory", "", "at least one line t,tx,ty,tz,rx,ry,rz");
  return t;
}

std::vector<servo::BreathingCycle> draw_breathing_cycles(std::uint64_t seed, int count, double period_jitter,
                                                         double amplitude_jitter) {
  std::vector<servo::BreathingCycle> cycles(std::max(count, 0));
  auto normal = [&](std::uint64_t k) {
    const double u1 = 1 - uniform(seed, 2 * k), u2 = uniform(seed, 2 * k + 1);  // u1 in (0, 1]
    const double z = std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
    return std::clamp(z, -3.0, 3.0);
  };
  for (int j = 0; j < count; ++j) {
    cycles[j].period_scale = std::max(0.1, 1 + period_jitter * normal(2 * j));
    cycles[j].amplitude_scale = std::max(0.1, 1 + amplitude_jitter * normal(2 * j + 1));
  }
  return cycles;
}

std::uint64_t motion_seed(std::uint64_t episode_seed) { return splitmix64(episode_seed ^ 0x6d6f74696f6eull); }

EpisodeMotion::EpisodeMotion(const MotionConfig& c, std::uint64_t episode_seed, double horizon_s)
    : model_(c.model), hold_s_(c.hold_s), breathing_(c.breathing), drift_(c.drift), trajectory_(c.trajectory) {
  if (model_ == MotionModel::breathing && (c.period_jitter > 0 || c.amplitude_jitter > 0)) {
    // Shortest cycle: 1 - 3 sigma of the period (at least 0.1): enough cycles to pass the horizon.
    const double shortest = c.breathing.lujan.period * std::max(0.1, 1 - 3 * c.period_jitter);
    const int count = static_cast<int>(std::ceil(horizon_s / shortest)) + 2;
    breathing_.cycles = draw_breathing_cycles(motion_seed(episode_seed), count, c.period_jitter, c.amplitude_jitter);
  }
}

Eigen::Isometry3d EpisodeMotion::displacement(double time) const {
  const double t = std::max(0.0, time - hold_s_);
  switch (model_) {
    case MotionModel::none: return Eigen::Isometry3d::Identity();
    case MotionModel::breathing: return breathing_.displacement(t);
    case MotionModel::drift: return drift_.displacement(t);
    case MotionModel::trajectory: return trajectory_.displacement(t);
  }
  return Eigen::Isometry3d::Identity();
}

nlohmann::json MotionConfig::to_json() const {
  nlohmann::json j;
  j["model"] = motion_model_name(model);
  if (model == MotionModel::breathing) {
    const servo::LujanParameters& p = breathing.lujan;
    const Eigen::Vector3d& d = breathing.direction;
    const Eigen::Vector3d& a = breathing.rotation_axis;
    j["amplitude_mm"] = 1e3 * p.amplitude;
    j["period_s"] = p.period;
    j["n"] = p.n;
    j["phase_deg"] = p.phase / kRadians;
    j["direction"] = {d.x(), d.y(), d.z()};
    j["rotation_deg"] = breathing.rotation_amplitude / kRadians;
    j["rotation_axis"] = {a.x(), a.y(), a.z()};
    j["period_jitter"] = period_jitter;
    j["amplitude_jitter"] = amplitude_jitter;
  } else if (model == MotionModel::drift) {
    j["twist"] = std::vector<double>(drift.twist.data(), drift.twist.data() + 6);
  } else if (model == MotionModel::trajectory) {
    j["file"] = trajectory_file;
  }
  if (hold_s > 0) j["hold_s"] = hold_s;
  return j;
}

}  // namespace usvs::bench
