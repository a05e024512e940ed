// A model-based servo whose model is not exactly where the object is: the registration error
// (servo.registration). The paper's model-based L takes the normals of the known object at the
// contour (eq. 25-26 with exact normals); a real system knows the object only through a
// registration of its model (from CT, say) to the robot, with a residual error. Here the model is
// the mesh moved by a similarity drawn per episode, x_model = c + s R (x - c) + t (c the mesh's
// centre), and L is the model's: the L of the model's section by the image plane, while the
// features still come from the image of the true object. With no error the model's section is the
// true one, so the scene's own L is kept (servo.registration zero is the exact model).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <random>

#include "bench/scene/scene.h"
#include "servo/measurement.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// x -> scale * R x + offset (object frame): the model's placement.
struct ModelPlacement {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double scale = 1;
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (rotation * x) + offset; }
};

// A direction uniform on the unit sphere: three normal draws, normalized (Muller 1959).
Eigen::Vector3d uniform_direction(std::mt19937_64& rng);

// The placement servo.registration describes for an episode: a translation of length
// `error.translation` and a rotation of angle `error.rotation` about `centre`, each in a
// direction drawn uniformly on the sphere, and a scale 1 + `error.scale` or 1 - `error.scale`
// (even odds), all from `seed`.
ModelPlacement draw_model_placement(const SceneConfig::RegistrationError& error, const Eigen::Vector3d& centre,
                                    std::uint64_t seed);

// The model's section by the image plane X_OS (the probe in the object frame) as the image would
// show it: the section of scale * R M + offset by that plane is `scale` times the mesh M's section
// by the plane X' = (R^T R_OS, R^T (t_OS - offset) / scale), its normals (in the plane's frame) the
// same; the contours outside the field of view dropped (sim::components_in_view), as from the
// true cut.
sim::PlaneSection model_section(const sim::MeshSlicer& slicer, const ModelPlacement& placement,
                                const Eigen::Isometry3d& X_OS, const sim::ProbeGeometry& probe);

// The servo's measurement with the model's L: `measured` (from the image) with its L and
// redundant L replaced by those of the model's section: of every model component in view with
// sensing.components = all, else, per component of the image's cut `image_cut`, the model's
// component whose centre is nearest it. Where the model shows nothing (its plane misses it in
// view) the model gives no L: zero, as a model-based system without a model section has none.
servo::SectionMeasurement with_model_interaction(const servo::SectionMeasurement& measured,
                                                 const sim::PlaneSection& model_cut,
                                                 const sim::PlaneSection& image_cut, const SceneConfig& config,
                                                 bool redundant);

}  // namespace usvs::bench
