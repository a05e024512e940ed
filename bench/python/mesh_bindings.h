// usvs.Mesh and what a mesh gives Python: loading, bundled shapes, arrays, slices and B-mode images.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "sim/imaging/slicer.h"
#include "sim/mesh/mesh.h"

namespace usvs::python {

struct PyMesh {
  PyMesh(sim::TriangleMesh triangles, std::string source)
      : name(std::move(source)), mesh(std::move(triangles), name), slicer(mesh) {}
  std::string name;
  sim::SlicingMesh mesh;
  sim::MeshSlicer slicer;  // reads `mesh`: declared after it
};

void bind_meshes(pybind11::module_& m);

}  // namespace usvs::python
