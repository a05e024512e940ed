// The section one image plane shows, image after image (sensing.components, issue 34): the walk
// from the previous image's faces (MeshSlicer::slice_near), the whole plane cut again at the image
// where another component enters the field of view (MeshSlicer::crosses_elsewhere_in_view) or
// every servo.full_slice_period images, components outside the view dropped, and under
// "tracked" the components nearest the previous image's kept. One per image plane of a probe.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "bench/scene/scene.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

class SectionTracker {
 public:
  // The section the plane of X_OP (plane frame in the object frame) shows. `tracked` false cuts
  // the whole plane (the first image at a pose, after a jump).
  const sim::PlaneSection& cut(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OP, const SceneConfig& config,
                               bool tracked);
  const sim::PlaneSection& section() const { return cut_; }
  void reset();

 private:
  sim::PlaneSection cut_;
  sim::ContourFaces previous_faces_;  // the last image's cut, where the next one starts
  std::vector<Eigen::Vector2d> followed_centres_;  // sensing.components tracked: the last image's components
  sim::NearbyFaces nearby_;  // the faces near the field of view, for the look for another component
  long frame_ = 0;
};

}  // namespace usvs::bench
