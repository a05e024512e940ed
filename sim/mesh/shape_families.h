// Procedural anatomy beyond the organ family (issue 34): shapes the organ family's smooth blobs
// do not cover, where a plane's section splits into several components or thins out under a
// small tilt. Each family is a smooth union of capsules and ellipsoids (implicit_surface.h),
// deterministic per seed, centred on its volume centroid and scaled so that its longest side is
// size_mm; irregularity scales every random deviation from the family's mean shape (0: the mean
// shape; 1: the default spread; up to 2).
//   organ   the organ family of organ_shape.h (radial blobs: kidney, spleen, liver lobe)
//   bone    a long bone: a bowed shaft flaring into two condyles at one end and a head on a neck
//           (femur-like) or a broad plateau (tibia-like) at the other; shaft 9-14 % of the length
//   vessel  a curved tube with one to three branches, radii by Murray's law (r^3 = sum of the
//           branches' r^3), rounded ends
//   lobed   two to four ellipsoidal lobes along an arc, joined by clefts (liver, lung, brain-like)
//   limbed  a trunk with four limbs, a neck and head and a tail (an animal shape)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/mesh/mesh.h"
#include "sim/mesh/organ_shape.h"

namespace usvs::sim {

enum class ShapeFamily { organ, bone, vessel, lobed, limbed };

// "organ", "bone", "vessel", "lobed", "limbed", in this order.
const std::vector<std::string>& shape_family_names();
const std::string& shape_family_name(ShapeFamily family);
// Throws std::invalid_argument for a name not in shape_family_names().
ShapeFamily shape_family_from_name(const std::string& name);

// The shape of `family` and `seed`. target_faces is approximate (within ~15 % for the implicit
// families unless the thinnest part needs more; the organ family's icosphere levels within a factor 2). Throws std::invalid_argument
// unless size_mm is finite and > 0, irregularity in [0, 2] and target_faces in [200, 2621440]
// (organ: [1, 2621440]).
TriangleMesh make_family_shape(ShapeFamily family, std::uint64_t seed, const OrganShapeParameters& p = {});

}  // namespace usvs::sim
