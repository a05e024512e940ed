#include "servo/measurement.h"

namespace usvs::servo {

SectionMeasurement measure_section(const Section& section, const FeatureSet& set, bool redundant) {
  SectionMeasurement out;
  out.integrals = integrate_section(section);
  out.features = compute_features(out.integrals.moments, set);
  out.L = feature_interaction(out.features, out.integrals);
  if (redundant) {
    out.redundant = compute_redundant_features(out.integrals.moments);
    if (out.redundant.defined) out.L_redundant = out.redundant.ds_dm * moment_interaction(out.integrals);
  }
  return out;
}

}  // namespace usvs::servo
