#include "bench/loop/section_tracker.h"

#include "sim/imaging/section_components.h"

namespace usvs::bench {

void SectionTracker::reset() {
  cut_ = {};
  previous_faces_.clear();
  followed_centres_.clear();
  nearby_.clear();
  frame_ = 0;
}

const sim::PlaneSection& SectionTracker::cut(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OP,
                                             const SceneConfig& config, bool tracked) {
  const SectionComponents components = config.section_components();
  const bool full = !tracked || previous_faces_.empty() || frame_ % config.full_slice_period == 0;
  cut_ = full ? slicer.slice(X_OP) : slicer.slice_near(X_OP, previous_faces_);
  // The walk follows the previous image's components only: another one entering the view is
  // in this image, so the whole plane is cut again (a tracker masks it instead).
  if (!full && components != SectionComponents::tracked && frame_ % config.split_check_period == 0 &&
      slicer.crosses_elsewhere_in_view(X_OP, cut_, config.probe, nearby_))
    cut_ = slicer.slice(X_OP);
  cut_ = sim::components_in_view(std::move(cut_), config.probe);
  if (components == SectionComponents::tracked) {
    if (full) cut_ = sim::nearest_components(std::move(cut_), followed_centres_);
    followed_centres_ = sim::component_centres(cut_.contours);
  }
  ++frame_;
  previous_faces_ = cut_.faces;
  return cut_;
}

}  // namespace usvs::bench
