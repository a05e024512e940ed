// Procedural organ-like shapes: a seeded family of smooth, closed blobs between an ellipsoid and a
// kidney. The servoing results on the bundled meshes say little about anatomy, because the gains
// and thresholds were tuned on exactly those meshes; a benchmark over many random, organ-sized
// shapes that nobody tuned on measures how the method generalises.
//
// The family (units: metres; the long axis lies along x, the shortest along z):
//   semi-axes      1 : [0.45, 0.85] : [0.5, 1.0] x the middle one (kidney, spleen, liver lobe,
//                  prostate and thyroid lobe proportions), exact at irregularity 0;
//   bumps          3..7 spherical Gaussians, 0.35..0.7 rad wide, random directions, signed heights
//                  of up to 0.12 of the radius each and 0.25 in all (times irregularity);
//   hilum          with probability 1/2, a dent 0.3..0.45 rad wide taking 22..29 % off the radius
//                  (at irregularity 1) on a random side across the long axis, so that some
//                  sections are non-convex (about half the seeds have a pocket deeper than 2 % of
//                  the size, the deepest about as deep as the bundled kidney's);
//   taper, bend    a thickening of up to +-15 % towards one pole and a bend moving the tips by
//                  0.05..0.25 of the half-length (times irregularity), towards the hilum if any.
// The random draws do not depend on the parameters, so one seed at irregularity 0, 1 and 2 gives
// the same shape, plain, organ-like and exaggerated.
#pragma once

#include <cstdint>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

struct OrganShapeParameters {
  double size_mm = 60;        // length of the longest bounding-box side, mm (the shape is scaled to it exactly)
  double irregularity = 1.0;  // 0: a smooth ellipsoid; 1: the default organ-like bumps; up to 2
  int target_faces = 20000;   // approximate face count (icosphere subdivision closest to it; 20*4^s faces)
};

// A smooth, closed, watertight, organ-like random shape, deterministic per seed (the draws come
// from std::mt19937_64, whose output the standard fixes; the coordinates also depend on the
// platform's exp/sqrt). A positive radial profile over the unit icosphere (star-shaped about the
// centre, radius >= 0.3 of the ellipsoid's even at irregularity 2), scaled to the semi-axes, then
// tapered and bent by maps that keep every x slice intact: a closed, outward-oriented 2-manifold
// without self-intersections. Centred on its volume centroid, then scaled so that its longest
// bounding-box side is size_mm. Throws std::invalid_argument unless size_mm is finite and > 0,
// irregularity is in [0, 2] and target_faces in [1, 2621440] (s <= 8).
TriangleMesh make_organ_shape(std::uint64_t seed, const OrganShapeParameters& p = {});

}  // namespace usvs::sim
