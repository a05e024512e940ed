#include "servo/measurement.h"

namespace usvs::servo {

SectionMeasurement measure_section(const Section& section) {
  SectionMeasurement out;
  out.integrals = integrate_section(section);
  out.features = compute_features(out.integrals.moments);
  out.L = feature_interaction(out.features, out.integrals);
  return out;
}

}  // namespace usvs::servo
