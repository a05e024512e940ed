// Targets drawn by a neutral rule (issue 13): the image a clinician would choose, not one filtered
// for being easy to servo to. A scene with "target_pose": "auto" has no hand-picked target; each
// episode draws its own from its seed:
//   - the orientation: the arm's home probe orientation (the natural hold of the probe over the
//     object), turned by an angle uniform in [0, tilt_deg] about an axis uniform on the sphere;
//   - the plane: through a point uniform in the box of +-offset_fraction of the mesh's half-extents
//     around its bounding-box centre, that point at the image's lateral centre and mid-depth;
//   - accepted when the section is one component, entirely in the field of view, of area at least
//     min_area_cm2 (and so is the section of every plane of also_in_view's layout); the first
//     accepted draw of up to `attempts` is the target.
// Nothing about the features, their conditioning or the servo's success enters the rule.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "sim/imaging/imager.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

struct TargetRule {
  double tilt_deg = 20;           // largest turn from the home orientation
  double offset_fraction = 0.25;  // of the mesh's half-extents, around its bounding-box centre
  double min_area_cm2 = 1.5;      // smallest section area
  int attempts = 1000;
  // The multi-plane layout (bench/scene/plane_layout.h) whose other planes must show the section too,
  // each as one in-view component of at least min_area_cm2: "single" adds none. Method-neutral:
  // the same targets whether the probe images those planes or not.
  std::string also_in_view = "single";
};

// The seed of an episode's target draw, apart from its sensing noise: splitmix64(seed ^ "target").
std::uint64_t target_seed(std::uint64_t episode_seed);

// The drawn target (probe pose in the object frame), or nothing when no draw of `rule.attempts`
// passes. `home` is the arm's home probe pose in the object frame (its rotation is used).
std::optional<Eigen::Isometry3d> draw_target(const sim::MeshSlicer& slicer, const Eigen::Vector3d& mesh_lower,
                                             const Eigen::Vector3d& mesh_upper, const sim::ProbeGeometry& probe,
                                             const Eigen::Isometry3d& home, const TargetRule& rule,
                                             std::uint64_t seed);

}  // namespace usvs::bench
