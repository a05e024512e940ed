#include "servo/measurement.h"

namespace usvs::servo {

SectionMeasurement measure_section(const Section& section, ShapeInvariants invariants) {
  SectionMeasurement out;
  out.integrals = integrate_section(section);
  out.features = compute_features(out.integrals.moments, invariants);
  out.L = feature_interaction(out.features, out.integrals);
  return out;
}

}  // namespace usvs::servo
