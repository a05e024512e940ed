// The compiled cores of usvs.Env and usvs.VecEnv (bench/env/servo_env.h, vec_env.h) with numpy
// arrays in and out; bench/python/usvs/__init__.py wraps them in the Env and VecEnv classes.
#pragma once

#include <pybind11/pybind11.h>

namespace usvs::python {

void bind_envs(pybind11::module_& m);

}  // namespace usvs::python
