// Generators for the bundled test objects (units: metres, object frame centred on the object).
// Every generator returns a closed, outward-oriented 2-manifold.
#pragma once

#include <string>
#include <vector>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

// Ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 as a subdivided icosahedron projected radially onto
// the surface; `subdivisions` s gives 20 * 4^s faces (s=4: 5,120; s=5: 20,480; ...).
// `target_faces` variant picks the UV-sphere resolution closest to the requested face count.
TriangleMesh make_ellipsoid(double a, double b, double c, int subdivisions);
TriangleMesh make_ellipsoid_with_faces(double a, double b, double c, int target_faces);

// Sphere of radius r.
TriangleMesh make_sphere(double r, int subdivisions);

// Elliptic cylinder x^2/a^2 + y^2/b^2 <= 1, |z| <= length/2, capped; `segments` around.
TriangleMesh make_elliptic_cylinder(double a, double b, double length, int segments, int rings);

// An organ-like, kidney-shaped object (about 5.5 x 3 x 2.5 cm) with no symmetry plane: a bent,
// tapered, twisted ellipsoid with a hilum dent. Smooth and star-shaped about its centroid in
// every cross-section through the centroid's neighbourhood.
TriangleMesh make_kidney(int subdivisions);
// The same shape on a UV sphere of about `target_faces` faces (any size, e.g. CT-sized test meshes).
TriangleMesh make_kidney_with_faces(int target_faces);

// Shared with make_organ_shape (organ_shape.h), which builds on the same radial-profile scheme:
// the centroid of the volume a closed, outward-oriented mesh encloses, and a smooth bump on the
// unit sphere, 1 at unit direction `centre` and ~`width` radians wide.
Eigen::Vector3d volume_centroid(const TriangleMesh& mesh);
double spherical_gaussian(const Eigen::Vector3d& direction, const Eigen::Vector3d& centre,
                          double width);
// Moves a closed mesh's volume centroid to the origin and scales it so that its longest
// bounding-box side is `longest_side` (the procedural families' common last step).
void centre_and_fit(TriangleMesh& mesh, double longest_side);

// Names the `usvs mesh` command knows: "ellipsoid", "cylinder", "sphere", "kidney".
std::vector<std::string> bundled_shape_names();
// The bundled shape of that name at its bundled resolution; throws InputError for an unknown name.
TriangleMesh make_bundled_shape(const std::string& name);

}  // namespace usvs::sim
