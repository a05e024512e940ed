// The model-free servo's surface normals on one image plane (servo.normals = "estimated"): the
// estimator of the scene's estimator.method, what it learns from, and the target's contour where
// it gives L(s*).
//   curves         the paper's section IV: a quadratic curve per polar angle, fitted over the
//                  move-away's images in the initial probe frame (servo/estimation/normal_estimator.h);
//                  polar sensing only
//   surface_patch  the surface points every image showed, placed by the odometry, and a local
//                  height-field fit at each contour segment (servo/estimation/surface_patch_estimator.h);
//                  any contour: the exact cut (every component), a clipped section, polar samples
// Both learn on the move-away's images and, with estimator.recursive, on the servo's.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "bench/loop/sensing.h"
#include "bench/scene/scene.h"
#include "servo/estimation/normal_estimator.h"
#include "servo/estimation/surface_patch_estimator.h"
#include "servo/measurement.h"
#include "servo/polar_contour.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

class ModelFreeNormals {
 public:
  explicit ModelFreeNormals(const SceneConfig& config);

  // The target's image at odometry pose X_BP: where L(s*) is evaluated as the estimate refines.
  void keep_target(const servo::PolarContour& polar, const sim::PlaneSection& cut, const Eigen::Isometry3d& X_BP);
  // A move-away image (the learning phase), then the end of it (the curves' batch fit).
  void learn(const servo::PolarContour& polar, const sim::PlaneSection& cut, const Eigen::Isometry3d& X_BP);
  void finish_learning();
  // A servo image's moments and L with the estimated normals (eq. 25-26), the estimator first fed
  // the image. `truth`, when given with `negated_cosines`, scores the estimate: minus the cosine
  // between each estimated normal and the mesh's where the contour lies.
  servo::SectionMeasurement measure(const servo::PolarContour& polar, const sim::PlaneSection& cut,
                                    const Eigen::Isometry3d& X_BP, bool redundant, const SensedTruth* truth = nullptr,
                                    std::vector<double>* negated_cosines = nullptr);
  // L(s*) at the target's contour with the current estimate, when the estimate changed since the
  // last call (else none: the previous one holds).
  std::optional<servo::SectionMeasurement> desired_if_changed(bool redundant);

 private:
  // The contour an image shows: the polar samples' polygon, or the exact cut; clipped to the view
  // under sensing.partial_view "clip".
  servo::Section observed_section(const servo::PolarContour& polar, const sim::PlaneSection& cut) const;

  const SceneConfig* config_;
  std::optional<servo::NormalEstimator> curves_;
  std::optional<servo::SurfacePatchEstimator> patch_;
  servo::PolarContour target_polar_;
  servo::Section target_section_;
  Eigen::Isometry3d X_B_target_ = Eigen::Isometry3d::Identity();
  std::optional<std::uint64_t> desired_revision_;
};

}  // namespace usvs::bench
