// `usvs slice`: the features and interaction matrix of one plane through a mesh, as JSON.
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "servo/measurement.h"
#include "sim/imaging/slicer.h"

namespace usvs::bench {

// {"area", "moments": {m00..m03}, "features": {xg..phi2}, "interaction_matrix": 6x6,
//  "contours", "segments", "bounds": {"x": [min, max], "y": [min, max]} (probe frame, m), "pose",
//  "undefined": {feature: reason}}. Undefined features and the
// out-of-plane columns of a tangent section are null. Throws usvs::InputError when the plane
// misses the object (field "pose"). The features are `set`'s (a scene's: `usvs slice --scene`),
// named by it.
nlohmann::json slice_report(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS,
                            const std::string& mesh_name, const servo::FeatureSet& set = {});

// JSON of a measurement alone (shared with the episode logs), its features named by `set`.
nlohmann::json measurement_json(const servo::SectionMeasurement& measurement, const servo::FeatureSet& set = {});

}  // namespace usvs::bench
