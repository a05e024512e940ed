#include "bench/cli/slice_report.h"

#include <sstream>

#include "servo/se3.h"
#include "sim/core/input_error.h"

namespace usvs::bench {

nlohmann::json measurement_json(const servo::SectionMeasurement& mm, const servo::FeatureSet& set) {
  using nlohmann::json;
  json out;
  out["area"] = mm.integrals.moments.m[0];
  json moments = json::object();
  for (int k = 0; k < servo::kMomentCount; ++k) moments[servo::kMomentNames[k]] = mm.integrals.moments.m[k];
  out["moments"] = moments;
  json features = json::object(), undefined = json::object();
  for (int k = 0; k < servo::kFeatureCount; ++k) {
    const char* name = servo::feature_names(set)[k];
    if (mm.features.defined(k)) {
      features[name] = mm.features.s[k];
    } else {
      features[name] = nullptr;
      undefined[name] = mm.features.undefined_reason[k];
    }
  }
  out["features"] = features;
  out["undefined"] = undefined;
  json rows = json::array();
  for (int r = 0; r < 6; ++r) {
    json row = json::array();
    for (int c = 0; c < 6; ++c) {
      const bool out_of_plane = c == 2 || c == 3 || c == 4;
      if (!mm.features.defined(r) || (out_of_plane && mm.tangent()))
        row.push_back(nullptr);
      else
        row.push_back(mm.L(r, c));
    }
    rows.push_back(row);
  }
  out["interaction_matrix"] = rows;
  out["tangent_segments"] = mm.integrals.tangent_segments;
  if (mm.tangent())
    undefined["interaction_matrix"] =
        "the surface is tangent to the image plane on some segment: out-of-plane columns undefined";
  return out;
}

nlohmann::json slice_report(const sim::MeshSlicer& slicer, const Eigen::Isometry3d& X_OS,
                            const std::string& mesh_name, const servo::FeatureSet& set) {
  const sim::PlaneSection section = slicer.slice(X_OS);
  if (section.empty()) {
    std::ostringstream pose;
    pose << servo::pose_to_vector(X_OS).transpose();
    throw InputError(mesh_name, "pose", pose.str(),
                     "a probe pose whose image plane cuts the object (the plane misses it)");
  }
  nlohmann::json out = measurement_json(servo::measure_section(section.contours, set), set);
  out["contours"] = section.contours.size();
  Eigen::Vector2d lower = Eigen::Vector2d::Constant(1e300), upper = -lower;
  for (const auto& c : section.contours)
    for (const auto& p : c.points) lower = lower.cwiseMin(p), upper = upper.cwiseMax(p);
  out["bounds"] = {{"x", {lower.x(), upper.x()}}, {"y", {lower.y(), upper.y()}}};
  out["segments"] = section.segment_count();
  const servo::Vector6d pose = servo::pose_to_vector(X_OS);
  out["pose"] = std::vector<double>(pose.data(), pose.data() + 6);
  return out;
}

}  // namespace usvs::bench
