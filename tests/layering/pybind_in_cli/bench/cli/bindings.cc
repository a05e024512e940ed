// A tree that breaks a rule: pybind11 outside bench/python/, even in bench/cli/ (which may include
// any other third-party header). scripts/check_layering.cmake must refuse it.
#include <pybind11/pybind11.h>
