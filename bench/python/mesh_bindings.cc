#include "bench/python/mesh_bindings.h"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bench/python/conversions.h"
#include "bench/scene/bmode_settings.h"
#include "bench/scene/json_fields.h"
#include "servo/measurement.h"
#include "sim/core/input_error.h"
#include "sim/imaging/bmode.h"
#include "sim/imaging/imager.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::python {
namespace {


std::shared_ptr<PyMesh> mesh_from_arrays(const py::array_t<double, py::array::c_style | py::array::forcecast>& vertices,
                                         const py::array_t<long, py::array::c_style | py::array::forcecast>& faces,
                                         const std::string& name) {
  if (vertices.ndim() != 2 || vertices.shape(1) != 3)
    throw InputError(name, "vertices", "an array of " + std::to_string(vertices.ndim()) + " dimensions",
                     "an (n, 3) array of vertex coordinates in metres");
  if (faces.ndim() != 2 || faces.shape(1) != 3)
    throw InputError(name, "faces", "an array of " + std::to_string(faces.ndim()) + " dimensions",
                     "an (m, 3) array of vertex indices, counter-clockwise seen from outside");
  sim::TriangleMesh m;
  const auto v = vertices.unchecked<2>();
  for (py::ssize_t k = 0; k < v.shape(0); ++k) m.vertices.emplace_back(v(k, 0), v(k, 1), v(k, 2));
  const auto f = faces.unchecked<2>();
  for (py::ssize_t k = 0; k < f.shape(0); ++k) {
    std::array<int, 3> face;
    for (int c = 0; c < 3; ++c) {
      if (f(k, c) < 0 || f(k, c) >= v.shape(0))
        throw InputError(name, "faces[" + std::to_string(k) + "]", "vertex index " + std::to_string(f(k, c)),
                         "an index in [0, " + std::to_string(v.shape(0)) + ")");
      face[c] = static_cast<int>(f(k, c));
    }
    m.faces.push_back(face);
  }
  return std::make_shared<PyMesh>(sim::weld_vertices(m, 1e-12), name);
}

py::dict slice_dict(const PyMesh& mesh, const py::handle& pose) {
  const Eigen::Isometry3d X_OS = pose_from_python(pose, "pose");
  sim::PlaneSection section;
  servo::SectionMeasurement mm;
  {
    py::gil_scoped_release release;
    section = mesh.slicer.slice(X_OS);
    if (!section.empty()) mm = servo::measure_section(section.contours);
  }
  if (section.empty()) {
    std::ostringstream text;
    text << servo::pose_to_vector(X_OS).transpose();
    throw InputError(mesh.name, "pose", text.str(), "a probe pose whose image plane cuts the object (the plane misses it)");
  }
  py::dict out;
  out["area"] = mm.integrals.moments.m[0];
  py::dict moments, features, undefined;
  for (int k = 0; k < servo::kMomentCount; ++k) moments[servo::kMomentNames[k]] = mm.integrals.moments.m[k];
  Eigen::Matrix<double, 6, 1> s;
  Eigen::MatrixXd L = mm.L;
  for (int k = 0; k < servo::kFeatureCount; ++k) {
    const char* name = servo::kFeatureNames[k];
    if (mm.features.defined(k)) {
      features[name] = mm.features.s[k];
      s[k] = mm.features.s[k];
    } else {
      features[name] = py::none();
      undefined[name] = mm.features.undefined_reason[k];
      s[k] = kNaN;
      L.row(k).setConstant(kNaN);
    }
  }
  if (mm.tangent()) {
    L.middleCols(2, 3).setConstant(kNaN);
    undefined["interaction_matrix"] =
        "the surface is tangent to the image plane on some segment: out-of-plane columns undefined";
  }
  out["moments"] = moments;
  out["features"] = features;
  out["s"] = vector_array(s);
  out["interaction_matrix"] = matrix_array(L);
  out["undefined"] = undefined;
  out["tangent_segments"] = mm.integrals.tangent_segments;
  py::list contours, normals;
  Eigen::Vector2d lower = Eigen::Vector2d::Constant(1e300), upper = -lower;
  for (const servo::Contour& c : section.contours) {
    Eigen::MatrixXd points(c.points.size(), 2), n(c.normals.size(), 3);
    for (size_t k = 0; k < c.points.size(); ++k) {
      points.row(k) = c.points[k].transpose();
      lower = lower.cwiseMin(c.points[k]), upper = upper.cwiseMax(c.points[k]);
    }
    for (size_t k = 0; k < c.normals.size(); ++k) n.row(k) = c.normals[k].transpose();
    contours.append(matrix_array(points));
    normals.append(matrix_array(n));
  }
  out["contours"] = contours;
  out["normals"] = normals;
  out["segments"] = section.segment_count();
  py::dict bounds;
  bounds["x"] = py::make_tuple(lower.x(), upper.x());
  bounds["y"] = py::make_tuple(lower.y(), upper.y());
  out["bounds"] = bounds;
  out["pose"] = vector_array(servo::pose_to_vector(X_OS));
  return out;
}

// The simulated B-mode image at a probe pose (`usvs slice --bmode`): `bmode_json` holds the fields
// of a scene's sensing.bmode (validated as there), the default probe's grid.
py::array_t<std::uint8_t> bmode_image(const PyMesh& mesh, const py::handle& pose, std::uint64_t seed,
                                      std::uint64_t frame, const std::string& bmode_json) {
  const Eigen::Isometry3d X_OS = pose_from_python(pose, "pose");
  nlohmann::json fields;
  try {
    fields = nlohmann::json::parse(bmode_json);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("<python>", "bmode", bmode_json, std::string("a dict of sensing.bmode fields (") + e.what() + ")");
  }
  const nlohmann::json sensing = {{"bmode", fields}};
  bench::SensingSource source;
  bench::BmodeSensingSettings settings;
  const sim::ProbeGeometry probe;
  bench::read_bmode_sensing(bench::JsonFields(sensing, "<python>"), source, settings, probe.pixel_size);
  servo::GrayImage image;
  {
    py::gil_scoped_release release;
    const sim::BmodeSimulator simulator(settings.image, probe, seed);
    image = simulator.render(sim::elevation_cuts(mesh.slicer, X_OS, simulator.cut_offsets()), X_OS, frame).image;
  }
  py::array_t<std::uint8_t> out({static_cast<py::ssize_t>(image.rows()), static_cast<py::ssize_t>(image.cols())});
  std::copy(image.pixels.data(), image.pixels.data() + image.pixels.size(), out.mutable_data());
  return out;
}

}  // namespace

void bind_meshes(py::module_& m) {
  py::class_<PyMesh, std::shared_ptr<PyMesh>>(m, "Mesh", "A closed triangle mesh (metres) ready to slice.")
      .def_readonly("name", &PyMesh::name)
      .def_property_readonly("vertices", [](const PyMesh& p) {
        Eigen::MatrixXd v(p.mesh.vertices().size(), 3);
        for (size_t k = 0; k < p.mesh.vertices().size(); ++k) v.row(k) = p.mesh.vertices()[k].transpose();
        return matrix_array(v);
      })
      .def_property_readonly("faces", [](const PyMesh& p) {
        py::array_t<int> f({static_cast<py::ssize_t>(p.mesh.face_count()), py::ssize_t{3}});
        auto view = f.mutable_unchecked<2>();
        for (int k = 0; k < p.mesh.face_count(); ++k)
          for (int c = 0; c < 3; ++c) view(k, c) = p.mesh.faces()[k][c];
        return f;
      })
      .def_property_readonly("face_count", [](const PyMesh& p) { return p.mesh.face_count(); })
      .def_property_readonly("volume", [](const PyMesh& p) { return p.mesh.volume(); })
      .def_property_readonly("lower", [](const PyMesh& p) { return vector_array(p.mesh.lower()); })
      .def_property_readonly("upper", [](const PyMesh& p) { return vector_array(p.mesh.upper()); })
      .def("__repr__", [](const PyMesh& p) {
        return "<usvs.Mesh " + p.name + ": " + std::to_string(p.mesh.face_count()) + " faces>";
      });

  m.def("load_mesh", [](const std::string& path, double scale) {
          sim::TriangleMesh triangles;
          {
            py::gil_scoped_release release;
            triangles = sim::load_mesh(path, {.scale = scale});
          }
          return std::make_shared<PyMesh>(std::move(triangles), path);
        }, py::arg("path"), py::arg("scale") = 1.0,
        "Reads a mesh file (STL, OBJ, PLY, OFF), scales it to metres and checks it is a closed 2-manifold.");
  m.def("shape", [](const std::string& name) { return std::make_shared<PyMesh>(sim::make_bundled_shape(name), name); },
        py::arg("name"), "A bundled generated shape: ellipsoid, cylinder, sphere, kidney.");
  m.def("shape_names", &sim::bundled_shape_names);
  m.def("mesh_from_arrays", &mesh_from_arrays, py::arg("vertices"), py::arg("faces"), py::arg("name") = "arrays",
        "A mesh from an (n, 3) float array of vertices (m) and an (m, 3) int array of faces "
        "(counter-clockwise seen from outside).");
  m.def("_bmode_image", &bmode_image, py::arg("mesh"), py::arg("pose"), py::arg("seed"), py::arg("frame"),
        py::arg("bmode_json"));
  m.def("slice", &slice_dict, py::arg("mesh"), py::arg("pose"),
        "The section of the probe's image plane at `pose` (six numbers tx ty tz rx ry rz, or 4x4).");
}

}  // namespace usvs::python
