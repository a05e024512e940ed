// s = f(section): the one feature function of the project. Everything that needs features or
// their interaction matrix — the servo loop, the CLI, the finite-difference checks — calls this.
#pragma once

#include "servo/features.h"
#include "servo/interaction.h"
#include "servo/moments.h"
#include "servo/section.h"

namespace usvs::servo {

struct SectionMeasurement {
  SectionIntegrals integrals;  // moments and normal integrals
  Features features;           // s, its validity, ds/dm
  Matrix6d L = Matrix6d::Zero();  // L_s (eq. 25-26 and the chain rule); rows in feature order
  // The redundant invariants and their rows of L, when asked for (measure_section's `redundant`).
  RedundantFeatures redundant;
  RedundantInteraction L_redundant = RedundantInteraction::Zero();
  // The out-of-plane columns are unusable: some contour segment is tangent to the surface.
  bool tangent() const { return integrals.tangent_segments > 0; }
};

SectionMeasurement measure_section(const Section& section, const FeatureSet& set = {}, bool redundant = false);

}  // namespace usvs::servo
