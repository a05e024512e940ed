#include "servo/motion/object_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace usvs::servo {
namespace {

// The Lujan weight cos^(2n)(x) in [0, 1].
double cos_power(double x, int n) { return std::pow(std::cos(x) * std::cos(x), n); }

}  // namespace

double lujan_position(double t, const LujanParameters& p) {
  return p.z0 - p.amplitude * cos_power(std::numbers::pi * t / p.period - p.phase, p.n);
}

double lujan_mean(const LujanParameters& p) {
  // C(2n, n) / 4^n, the mean of cos^(2n), as a product of (2k - 1) / 2k.
  double mean = 1;
  for (int k = 1; k <= p.n; ++k) mean *= (2.0 * k - 1) / (2.0 * k);
  return p.z0 - p.amplitude * mean;
}

void BreathingMotion::weight(double t, double& w, double& amplitude_scale) const {
  const double pi = std::numbers::pi;
  // Phase x = pi t / T - phi; exhales (cycle boundaries) at x = pi/2 + k pi. The cycle holding
  // t = 0 ends at the first boundary above x0; cycle j's phase runs at pi / (T s_j).
  const double x0 = -lujan.phase;
  double boundary = pi / 2 + (std::floor((x0 - pi / 2) / pi) + 1) * pi;
  double x_start = x0, t_start = 0;
  amplitude_scale = 1;
  for (size_t j = 0;; ++j) {
    const BreathingCycle c = j < cycles.size() ? cycles[j] : BreathingCycle{};
    const double rate = pi / (lujan.period * c.period_scale);  // phase per second
    const double t_end = t_start + (boundary - x_start) / rate;
    if (t < t_end || j >= cycles.size()) {
      amplitude_scale = c.amplitude_scale;
      w = cos_power(x_start + (t - t_start) * rate, lujan.n);
      return;
    }
    t_start = t_end;
    x_start = boundary;
    boundary += pi;
  }
}

Eigen::Isometry3d BreathingMotion::displacement(double t) const {
  double w = 0, scale = 1;
  weight(t, w, scale);
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  M.translation() = (lujan.z0 - scale * lujan.amplitude * w) * direction;
  M.linear() = rotation_from_vector(scale * rotation_amplitude * w * rotation_axis);
  return M;
}

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double u) {
  return a * twist_exp(twist_log(a.inverse() * b), u);
}

Eigen::Isometry3d TrajectoryMotion::displacement(double t) const {
  if (t <= times.front()) return poses.front();
  if (t >= times.back()) return poses.back();
  const size_t i = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  return interpolate_pose(poses[i], poses[i + 1], (t - times[i]) / (times[i + 1] - times[i]));
}

}  // namespace usvs::servo
