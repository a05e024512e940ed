// usvs.Scene, episodes and suites from Python: a validated scene sharing one world, usvs.run
// (an episode's summary and trace columns) and usvs.bench (a suite's rows, in memory).
#pragma once

#include <pybind11/pybind11.h>

#include <memory>

#include "bench/scene/scene.h"

namespace usvs::python {

namespace py = pybind11;

// A validated scene and, built on first use and shared by every episode and Env of it, its world.
struct PyScene {
  explicit PyScene(bench::SceneConfig c) : config(std::move(c)) {}
  bench::SceneConfig config;
  std::shared_ptr<const bench::SceneModel> model() {
    if (!model_) {
      py::gil_scoped_release release;
      model_ = std::make_shared<const bench::SceneModel>(config);
    }
    return model_;
  }

 private:
  std::shared_ptr<const bench::SceneModel> model_;
};

void bind_scenes(py::module_& m);

}  // namespace usvs::python
