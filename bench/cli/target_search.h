// Choosing a servoing target for noisy sensing. At a target pose X*, the desired features s*
// are learnt from noisy images, so the pose the loop converges to is off by L^-1 (s*_learnt - s*):
// what matters is how the per-image feature noise maps through L^-1 to the pose (eq. 27's
// L_s at X*, from the mesh normals: the simulator's truth). A well-conditioned L alone is not
// enough: phi2, built from third-order moments, is noisy on compact, nearly symmetric sections.
//
// The search draws candidate planes around the arm's home orientation (depth axis tilted by up
// to ~26 degrees, any turn about it) through points around the mesh's bounding-box centre (a
// mesh left in scanner coordinates is found where it is), keeps those whose section is robustly
// usable (one component, in view, large enough, well conditioned, and still so along the scene's
// move-away and under random perturbations of the start-offset size), ranks them by the pose
// noise of one image, estimated from repeated noisy images of the scene's sensing model (by
// conditioning when the scene has no noise model), and verifies the best by running episodes of
// the scene at each: their measured recovery reorders them.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "bench/scene/scene.h"

namespace usvs::bench {

struct TargetSearchOptions {
  int candidates = 6000;            // planes drawn
  std::uint64_t seed = 7;
  int noise_images = 200;           // noisy images per candidate for the feature covariance
  double min_sqrt_area = 0.012;     // m: sections smaller than this are refused
  double min_singular_value = 0.05; // scaled by the rotation length (servo.singular_threshold's unit)
  int perturbations = 16;           // random poses within the bounds below must stay usable
  double perturbation_translation = 0.004;  // m per axis
  double perturbation_rotation = 0.1;       // rad per axis
  // Ranking: the larger of the position noise over this bound and the rotation noise over that.
  double position_bound_mm = 0.3;
  double rotation_bound_deg = 0.5;
  // Candidate points within this fraction of the mesh's half-extents around its centre.
  double centre_fraction = 0.25;
  // The best `verify_top` candidates (and the current target) run `verify_episodes` episodes of
  // the scene each (seeds 0, 1, ...); 0 episodes: none run.
  int verify_top = 10;
  int verify_episodes = 5;
  int threads = 1;  // for the verification episodes
};

struct TargetCandidate {
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();  // probe pose in the object frame
  double position_noise_mm = 0;   // per image: sqrt(trace) of the position covariance
  double rotation_noise_deg = 0;  // per image: sqrt(trace) of the theta-u covariance
  double min_singular_value = 0;  // of the scaled L at the candidate
  double sqrt_area_mm = 0;
  double score = 0;               // max(position / bound, rotation / bound); lower is better
  bool robust = false;            // usable along the move-away and under the perturbations
  int episodes = 0, recovered = 0;  // the verification: episodes run at it and how many recovered
};

// The pose noise of one noisy image at X_OS under the scene's sensing (the scene's noise, polar
// angles and smoothing); false when the section there is unusable (not one component in view,
// undefined features, a tangent surface). `noise_seed` seeds the noise draws.
bool evaluate_target(const SceneModel& model, const Eigen::Isometry3d& X_OS, int noise_images,
                     std::uint64_t noise_seed, TargetCandidate& out);

// Whether the plane at X_OS stays usable along the scene's move-away and under the options'
// random perturbations (drawn from `seed`).
bool robust_target(const SceneModel& model, const Eigen::Isometry3d& X_OS, const TargetSearchOptions& options,
                   std::uint64_t seed);

// Runs options.verify_episodes episodes of the scene with its target at c.X_OS (seeds 0, 1, ...):
// c.episodes and c.recovered.
void verify_target(const SceneModel& model, TargetCandidate& c, const TargetSearchOptions& options);

// Why the drawn planes were refused, for the user whose mesh gets none.
struct SearchCounts {
  int drawn = 0;
  int unusable = 0;      // not one component in view, undefined features, tangent, or ill-conditioned
  int too_small = 0;     // sqrt(a) under the threshold
  int not_robust = 0;    // unusable along the move-away or under a perturbation
  int kept = 0;
};

// Usable and robust candidates, best first: the verified ones by measured recovery (then score),
// then the others by score (then conditioning). Deterministic for a given seed.
std::vector<TargetCandidate> search_targets(const SceneModel& model, const TargetSearchOptions& options,
                                            SearchCounts* counts = nullptr);

}  // namespace usvs::bench
