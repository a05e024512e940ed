// A closed triangle mesh of the zero level set of a function (f < 0 inside), by marching
// tetrahedra on a regular grid (Doi & Koide 1991; the cube split into the six Kuhn tetrahedra
// around its main diagonal, the same in every cube, so neighbouring tetrahedra share their faces
// and the surface is a closed, consistently oriented 2-manifold without the ambiguous cases of
// marching cubes). The shape families of shape_families.h are built this way: shapes with limbs,
// branches and thin shafts are not star-shaped, so the organ family's radial map cannot make them.
//
// CGAL 5.5's Surface_mesher would give better-shaped triangles, but it draws its initial points
// from CGAL's default random generator, a per-thread state, so the same seed could give
// different meshes in different batch workers; this mesher is deterministic and a few dozen lines.
#pragma once

#include <Eigen/Core>
#include <functional>

#include "sim/mesh/mesh.h"

namespace usvs::sim {

// The surface f = 0 inside the box [lower, upper] sampled at `cell` (metres). f must be
// positive on the box's boundary (the shape strictly inside it). Each vertex lies on a grid edge
// at the linear interpolation of f, clamped to the edge's middle 80 % so that no triangle
// degenerates where the surface passes a grid point (it moves the surface by at most a tenth of
// a cell). Faces are counter-clockwise seen from outside (f > 0). Throws std::invalid_argument
// for an empty surface or a box of more than 2^31 grid points.
TriangleMesh mesh_level_set(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::Vector3d& lower,
                            const Eigen::Vector3d& upper, double cell);

}  // namespace usvs::sim
