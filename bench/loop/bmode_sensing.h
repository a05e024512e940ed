// Sensing from simulated B-mode images (sensing.source = "bmode"): each frame renders the probe's
// B-mode image of the scene (sim/imaging/bmode.h, from the cut and its elevational neighbours) and
// extracts the contour with the polar snake (servo/segmentation/polar_snake.h), initialised from the previous
// frame's contour, the first one from the true section's outline (as an operator outlines the
// object in the first image) or from a point inside it (snake.seed = point). With the snake's
// likelihood_ratio region the inside's and outside's speckle means are learned from the episode's
// first image around that seed. The snake's failures are statuses, never silently used.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/scene/bmode_settings.h"
#include "servo/intensity/intensity_features.h"
#include "servo/polar_contour.h"
#include "servo/segmentation/polar_snake.h"
#include "sim/imaging/bmode.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// The snake's state in one frame, for the trace.
struct SnakeReport {
  servo::SnakeStatus status = servo::SnakeStatus::ok;
  double energy = 0;
  int iterations = 0;
  int lost_rays = 0;
  // The contour comes within two pixels of the beams' edge (BmodeSensing::reaches_view_edge).
  bool at_view_edge = false;
  double time_image_s = 0, time_snake_s = 0;
};

// Mutable, one per episode.
class BmodeSensing {
 public:
  // Why a frame cannot be servoed on (run_episode's and ServoEnv's out_of_view and contour_lost).
  static constexpr const char* kOutOfViewReason =
      "the snake's contour reached the edge of the B-mode image's field of view (the beams' reach)";
  static std::string lost_contour_reason(const SnakeReport& report, int rays);

  // `structures`: the slicers of the scene's other tissues (settings.structures, in order; they
  // must outlive this), which the images show beside the object.
  BmodeSensing(const BmodeSensingSettings& settings, const sim::ProbeGeometry& probe, std::uint64_t seed,
               std::vector<const sim::MeshSlicer*> structures = {});
  // The contour of the image at X_OS (its samples carry no surface normal): `section` is the true
  // cut (the first frame's seed outline), `origin` the previous observed centre (none: the first
  // frame after a start or a jump). `truth_normals`, when given, gets the mesh's normals where the
  // contour's rays meet the true section (the model-based normals and the estimator's check).
  servo::PolarContour sense(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS, const servo::Section& section,
                            const servo::PolarRays& rays, const std::optional<Eigen::Vector2d>& origin, SnakeReport& report,
                            std::vector<Eigen::Vector3d>* truth_normals = nullptr);
  // The image at X_OS alone, without the snake (the intensity-based law reads its grey levels):
  // the sequence's next frame, kept as image().
  const servo::GrayImage& render_image(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS);
  // Another frame beside the sequence's image (e.g. a parallel frame of an elevation sweep): the
  // next frame number (its own noise), not kept as image().
  servo::GrayImage render_aside(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS) {
    return std::move(render_frame(slicer, X_OS).image);
  }
  // Which pixels of `image`'s grid the beams reach (the field of view), by the simulator's shows().
  servo::ViewMask view_mask(const servo::GrayImage& image) const;
  // Forget the previous contour (a jump): the next frame starts from the true outline again.
  void reset() { previous_.reset(); }
  // Whether sense() with `origin` tracks the previous contour (else it seeds the snake anew from
  // the section, as a user outlines or clicks the organ in a first image).
  bool tracking(const std::optional<Eigen::Vector2d>& origin) const { return origin && previous_; }
  // Whether `contour` (its found points, each gap of lost rays bridged by the radius linear in
  // angle between the found rays either side) comes within `margin` [m] of the field of view's
  // edge along some ray. Where the organ runs out of the image its edge is not there to find: the
  // rays there are lost, and the bridge crosses the beams' edge.
  bool reaches_view_edge(const servo::PolarContour& contour, const servo::PolarRays& rays, double margin) const;
  // Images rendered so far: the last one's frame number is frames_rendered() - 1.
  std::uint64_t frames_rendered() const { return frame_; }
  const sim::BmodeSimulator& simulator() const { return simulator_; }
  // The last image rendered (8 bits, the probe's pixel grid; empty before the first).
  const servo::GrayImage& image() const { return image_; }

 private:
  sim::BmodeFrame render_frame(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS);

  BmodeSensingSettings settings_;
  servo::PolarSnakeSettings snake_;  // settings_.snake with the learned region means
  bool means_learned_ = false;
  sim::BmodeSimulator simulator_;
  std::vector<const sim::MeshSlicer*> structures_;
  std::optional<servo::PolarContour> previous_;
  std::uint64_t frame_ = 0;
  servo::GrayImage image_;
};

}  // namespace usvs::bench
