#include "bench/cli/target_search.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include "bench/loop/episode.h"
#include "bench/loop/sensing.h"
#include "bench/env/worker_pool.h"
#include "servo/control_law.h"
#include "servo/measurement.h"
#include "servo/observability.h"
#include "servo/polar_contour.h"
#include "sim/imaging/imager.h"

namespace usvs::bench {
namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;
// The section centre of a candidate sits this deep in the image, like the bundled targets.
constexpr double kSectionDepth = 0.05;
// Half-range of the candidate draws' tilt of the depth axis (rad).
constexpr double kTilt = 0.45;

// A plane's section, its exact measurement and its smallest scaled singular value.
struct Cut {
  sim::PlaneSection section;
  servo::SectionMeasurement measurement;
  double min_singular_value = 0;
};

// The cut when it is usable: one component in view, features defined, no tangent surface,
// conditioned at least `min_singular_value`.
std::optional<Cut> usable_cut(const SceneModel& model, const Eigen::Isometry3d& X_OS, double min_singular_value) {
  const SceneConfig& c = model.config;
  Cut cut;
  cut.section = model.slicer.slice(X_OS);
  if (cut.section.contours.size() != 1 || !sim::section_in_view(cut.section.contours, c.probe)) return std::nullopt;
  cut.measurement = servo::measure_section(cut.section.contours, c.feature_set);
  if (!cut.measurement.features.defined(c.law.features) || cut.measurement.tangent()) return std::nullopt;
  const Eigen::VectorXd sv = servo::scaled_singular_values(cut.measurement.L, c.law.features, c.law.rotation_length);
  cut.min_singular_value = sv[sv.size() - 1];
  if (!(cut.min_singular_value >= min_singular_value)) return std::nullopt;
  return cut;
}

// evaluate_target on a cut already made.
bool evaluate_cut(const SceneModel& model, const Eigen::Isometry3d& X_OS, const Cut& cut, int noise_images,
                  std::uint64_t noise_seed, TargetCandidate& out) {
  if (noise_images < 2) return false;
  const SceneConfig& c = model.config;
  const servo::SectionMeasurement& truth = cut.measurement;
  // The episodes' polar sensing (rays from the true centre, the scene's noise and smoothing), its
  // noise model whatever sensing.source says: a B-mode scene is ranked on its geometry.
  PolarSensor sensor(c, noise_seed);
  std::vector<servo::FeatureVector> samples;
  for (int k = 0; k < noise_images; ++k) {
    const Observation seen = sensor.sense(X_OS, cut.section);
    if (!seen.usable()) return false;
    samples.push_back(servo::measure_section(servo::section_of(seen.polar.polygon()), c.feature_set).features.s);
  }
  servo::FeatureVector mean = servo::FeatureVector::Zero();
  for (const auto& s : samples) mean += s;
  mean /= static_cast<double>(samples.size());
  servo::Matrix6d covariance = servo::Matrix6d::Zero();
  for (const auto& s : samples) {
    const servo::FeatureVector e = servo::feature_error(s, mean, c.feature_set);  // an alpha modulo pi
    covariance += e * e.transpose();
  }
  covariance /= static_cast<double>(samples.size() - 1);
  // Pose covariance of one image: L^+ C L^+T over the scene's features (L^-1 for six).
  const servo::Matrix6d pose_covariance = servo::equilibrium_pose_covariance(truth.L, c.law.features, covariance);
  out.X_OS = X_OS;
  const servo::PoseSpread spread = servo::pose_spread(pose_covariance);
  out.position_noise_mm = 1e3 * spread.position;
  out.rotation_noise_deg = kDegrees * spread.rotation;
  out.min_singular_value = cut.min_singular_value;
  out.sqrt_area_mm = 1e3 * truth.features.s[servo::kSqrtA];
  return true;
}

}  // namespace

bool evaluate_target(const SceneModel& model, const Eigen::Isometry3d& X_OS, int noise_images,
                     std::uint64_t noise_seed, TargetCandidate& out) {
  const std::optional<Cut> cut = usable_cut(model, X_OS, 0.0);
  return cut && evaluate_cut(model, X_OS, *cut, noise_images, noise_seed, out);
}

bool robust_target(const SceneModel& model, const Eigen::Isometry3d& X, const TargetSearchOptions& o,
                   std::uint64_t seed) {
  const SceneConfig& c = model.config;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const double leave_time = c.start_mode == StartMode::velocity ? c.start_iterations / c.servo_rate_hz : 0;
  for (double t = 0.5; t <= leave_time + 1e-9; t += 0.5)
    if (!usable_cut(model, X * servo::twist_exp(c.start_velocity, t), 0.0)) return false;
  for (int k = 0; k < o.perturbations; ++k) {
    servo::Vector6d d;
    for (int i = 0; i < 3; ++i) d[i] = o.perturbation_translation * uniform(rng);
    for (int i = 3; i < 6; ++i) d[i] = o.perturbation_rotation * uniform(rng);
    if (!usable_cut(model, X * servo::twist_exp(d, 1.0), o.min_singular_value)) return false;
  }
  return true;
}

void verify_target(const SceneModel& model, TargetCandidate& c, const TargetSearchOptions& o) {
  SceneConfig config = model.config;
  config.target = c.X_OS;
  config.target_rule.reset();
  const SceneModel at(config, model.world);
  std::vector<std::uint8_t> recovered(o.verify_episodes, 0);
  WorkerPool pool(std::min(o.threads, std::max(o.verify_episodes, 1)));
  pool.run(o.verify_episodes, [&](int k) {
    recovered[k] = run_episode(at, {.seed = static_cast<std::uint64_t>(k), .record_trace = false}).pose_recovered;
  });
  c.episodes = o.verify_episodes;
  c.recovered = static_cast<int>(std::count(recovered.begin(), recovered.end(), 1));
}

std::vector<TargetCandidate> search_targets(const SceneModel& model, const TargetSearchOptions& o,
                                            SearchCounts* counts) {
  SearchCounts seen;
  sim::ArmState arm(model.arm);
  const Eigen::Isometry3d X_home = model.X_WO.inverse() * arm.probe_pose_world();
  const Eigen::Vector3d centre = 0.5 * (model.mesh.lower() + model.mesh.upper());
  const Eigen::Vector3d half_range = 0.5 * o.centre_fraction * (model.mesh.upper() - model.mesh.lower());
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<TargetCandidate> out;
  for (int n = 0; n < o.candidates; ++n) {
    // The depth axis tilted from home's, any turn about it; a random object point around the
    // mesh's centre at the image's centre line, kSectionDepth deep.
    const Eigen::Vector3d w(kTilt * uniform(rng), std::numbers::pi * uniform(rng), kTilt * uniform(rng));
    Eigen::Isometry3d X = X_home;
    if (w.norm() > 0) X.linear() = X_home.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    const Eigen::Vector3d point =
        centre + half_range.cwiseProduct(Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)));
    X.translation() = point - X.linear() * Eigen::Vector3d(0, kSectionDepth, 0);

    ++seen.drawn;
    const std::optional<Cut> cut = usable_cut(model, X, o.min_singular_value);
    if (!cut) {
      ++seen.unusable;
      continue;
    }
    if (cut->measurement.features.s[servo::kSqrtA] < o.min_sqrt_area) {
      ++seen.too_small;
      continue;
    }
    if (!robust_target(model, X, o, rng())) {
      ++seen.not_robust;
      continue;
    }
    TargetCandidate candidate;
    if (!evaluate_cut(model, X, *cut, o.noise_images, o.seed + 11 + n, candidate)) continue;
    candidate.robust = true;
    // Without a noise model the pose noise is round-off: no score, the conditioning decides.
    candidate.score = model.config.noise.any() ? std::max(candidate.position_noise_mm / o.position_bound_mm,
                                                          candidate.rotation_noise_deg / o.rotation_bound_deg)
                                               : 0.0;
    out.push_back(candidate);
  }
  seen.kept = static_cast<int>(out.size());
  if (counts) *counts = seen;
  // By score; without a noise model every score is 0, and the better conditioned come first.
  std::stable_sort(out.begin(), out.end(), [](const TargetCandidate& a, const TargetCandidate& b) {
    return a.score != b.score ? a.score < b.score : a.min_singular_value > b.min_singular_value;
  });
  const int verified = o.verify_episodes > 0 ? std::min<int>(o.verify_top, static_cast<int>(out.size())) : 0;
  for (int k = 0; k < verified; ++k) verify_target(model, out[k], o);
  std::stable_sort(out.begin(), out.begin() + verified,
                   [](const TargetCandidate& a, const TargetCandidate& b) { return a.recovered > b.recovered; });
  return out;
}

}  // namespace usvs::bench
