// The compiled part of the Python module usvs (usvs._usvs): meshes and their slices, scenes,
// episodes, suites, and the stepping environment bench::ServoEnv. The pure-Python package
// (bench/python/usvs/__init__.py) adds keyword conveniences, the spaces and the Env class.
// Arrays are copied in and out as numpy float64 (uint8 for images); every long C++ call (an
// episode, a batch, a step) runs with the GIL released. usvs::InputError becomes
// usvs.InputError (a ValueError) or FileNotFoundError, with its message and its file, field,
// value and expected as attributes.
// The bindings live by area: conversions.h, mesh_bindings.h, scene_bindings.h, env_bindings.h;
// this file defines the module and translates usvs::InputError.
#include <pybind11/pybind11.h>

#include <exception>
#include <string>

#include "bench/python/env_bindings.h"
#include "bench/python/mesh_bindings.h"
#include "bench/python/scene_bindings.h"
#include "sim/core/input_error.h"

namespace py = pybind11;

namespace usvs::python {
namespace {

bool names_missing_file(const InputError& e) {
  const std::string& x = e.expected();
  return x.rfind("an existing", 0) == 0 || x.find(" file or one of") != std::string::npos;
}

}  // namespace
}  // namespace usvs::python

PYBIND11_MODULE(_usvs, m) {
  using namespace usvs;
  using namespace usvs::python;
  m.doc() = "usvs: 2-D ultrasound probe visual servoing with image moments (compiled core)";
  m.attr("__version__") = USVS_VERSION;

  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyObject* type = names_missing_file(e) ? PyExc_FileNotFoundError : input_error.ptr();
      py::object error = py::reinterpret_borrow<py::object>(type)(e.what());
      error.attr("file") = e.file();
      error.attr("field") = e.field();
      error.attr("value") = e.value();
      error.attr("expected") = e.expected();
      PyErr_SetObject(type, error.ptr());
    }
  });

  bind_meshes(m);
  bind_scenes(m);
  bind_envs(m);
}
