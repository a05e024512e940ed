#include "bench/python/scene_bindings.h"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench/batch/batch.h"
#include "bench/batch/batch_results.h"
#include "bench/batch/suite.h"
#include "bench/loop/episode.h"
#include "bench/loop/episode_log.h"
#include "bench/python/conversions.h"
#include "servo/features.h"
#include "sim/core/input_error.h"

namespace usvs::python {
namespace {
// --- Scenes and episodes. ---



// `bmode`: the scene's contours come from the snake, whose state per row is traced too.
py::dict trace_columns(const std::vector<bench::TraceRow>& trace, int dof, bool bmode) {
  const py::ssize_t n = static_cast<py::ssize_t>(trace.size());
  auto column = [&](auto get) {
    py::array_t<double> a(n);
    for (py::ssize_t k = 0; k < n; ++k) a.mutable_data()[k] = get(trace[k]);
    return a;
  };
  auto block = [&](int width, auto get) {
    py::array_t<double> a({n, static_cast<py::ssize_t>(width)});
    auto view = a.mutable_unchecked<2>();
    for (py::ssize_t k = 0; k < n; ++k) {
      const Eigen::VectorXd v = get(trace[k]);
      for (int c = 0; c < width; ++c) view(k, c) = c < v.size() ? v[c] : kNaN;
    }
    return a;
  };
  py::dict out;
  py::array_t<long> iteration(n);
  py::list phase;
  for (py::ssize_t k = 0; k < n; ++k) iteration.mutable_data()[k] = trace[k].iteration, phase.append(trace[k].phase);
  out["iteration"] = iteration;
  out["phase"] = py::module_::import("numpy").attr("array")(phase, "U9");
  out["time"] = column([](const bench::TraceRow& r) { return r.time; });
  out["s"] = block(6, [](const bench::TraceRow& r) { return Eigen::VectorXd(r.s); });
  out["s_desired"] = block(6, [](const bench::TraceRow& r) { return Eigen::VectorXd(r.s_desired); });
  out["error"] = block(6, [](const bench::TraceRow& r) { return Eigen::VectorXd(r.error); });
  out["v_command"] = block(6, [](const bench::TraceRow& r) { return Eigen::VectorXd(r.v_command); });
  out["v_achieved"] = block(6, [](const bench::TraceRow& r) { return Eigen::VectorXd(r.v_achieved); });
  out["pose"] = block(6, [](const bench::TraceRow& r) { return Eigen::VectorXd(r.pose); });
  out["joints"] = block(dof, [](const bench::TraceRow& r) { return r.joints; });
  out["position_error_mm"] = column([](const bench::TraceRow& r) { return r.position_error_mm; });
  out["rotation_error_deg"] = column([](const bench::TraceRow& r) { return r.rotation_error_deg; });
  out["min_singular_value"] = column([](const bench::TraceRow& r) { return r.min_singular_value; });
  out["condition_number"] = column([](const bench::TraceRow& r) { return r.condition_number; });
  out["normal_error_median_deg"] = column([](const bench::TraceRow& r) { return r.normal_error_median_deg; });
  out["normal_error_p95_deg"] = column([](const bench::TraceRow& r) { return r.normal_error_p95_deg; });
  if (bmode) {
    // trace.csv's snake_* columns.
    py::list status;
    for (const bench::TraceRow& r : trace) status.append(r.snake_status);
    out["snake_status"] = py::module_::import("numpy").attr("array")(status, py::arg("dtype") = "str");
    out["snake_energy"] = column([](const bench::TraceRow& r) { return r.snake_energy; });
    out["snake_iterations"] = column([](const bench::TraceRow& r) { return r.snake_iterations; });
    out["snake_lost_rays"] = column([](const bench::TraceRow& r) { return r.snake_lost_rays; });
  }
  return out;
}

py::dict run_episode(PyScene& scene, std::uint64_t seed, bool trace) {
  const std::shared_ptr<const bench::SceneModel> model = scene.model();
  bench::EpisodeResult result;
  {
    py::gil_scoped_release release;
    result = bench::run_episode(*model, {.seed = seed, .record_trace = trace});
  }
  py::dict out = to_python(bench::summary_json(result, model->config));
  out["seed"] = py::int_(seed);
  out["trace"] = trace_columns(result.trace, model->arm.dof(),
                              model->config.sensing_source == bench::SensingSource::bmode);
  return out;
}

// --- Suites. ---

py::list run_bench(const std::string& suite_name, int trials, int jobs, const std::string& out) {
  const bench::Suite suite = bench::load_suite(suite_name, trials);
  bench::BatchOptions options;
  options.jobs = jobs;
  options.out = out;
  options.force = true;
  options.progress = false;
  std::vector<bench::TrialRow> rows;
  {
    py::gil_scoped_release release;
    rows = bench::run_batch(suite, options).rows;  // the rows as results.csv has them, without reading it back
  }
  py::list table;
  for (const bench::TrialRow& r : rows) {
    py::dict row;
    row["job"] = r.job;
    row["trial"] = r.trial;
    row["seed"] = py::int_(r.seed);
    row["scene"] = r.scene;
    row["method"] = r.method;
    row["level"] = r.level;
    row["level_label"] = r.level_label;
    for (size_t k = 0; k < suite.sweeps.size() && k < r.sweep.size(); ++k) row[py::str(suite.sweeps[k].key)] = r.sweep[k];
    row["start"] = vector_array(r.start);
    row["start_translation_mm"] = r.start_translation_mm;
    row["start_rotation_deg"] = r.start_rotation_deg;
    for (const bench::ResultColumn& c : bench::result_columns()) {
      if (c.tracking && !r.tracking_suite) continue;  // a tracking suite's moving-target columns, as in results.csv
      switch (c.kind) {
        case bench::ColumnKind::number: row[c.name] = c.get(r); break;
        case bench::ColumnKind::integer: row[c.name] = static_cast<long long>(c.get(r)); break;
        case bench::ColumnKind::boolean: row[c.name] = c.get(r) != 0; break;
        case bench::ColumnKind::text: row[c.name] = c.get_text(r); break;
      }
    }
    table.append(row);
  }
  return table;
}

}  // namespace

void bind_scenes(py::module_& m) {
  py::class_<PyScene, std::shared_ptr<PyScene>>(m, "Scene", "A validated scene (scenes/*.json with overrides).")
      .def_property_readonly("name", [](const PyScene& s) { return s.config.name; })
      .def_property_readonly("source", [](const PyScene& s) { return s.config.source; })
      .def_property_readonly("description", [](const PyScene& s) { return s.config.description; })
      .def_property_readonly("config", [](const PyScene& s) { return to_python(s.config.to_json()); })
      .def_property_readonly("features", [](const PyScene& s) {
        py::list names;
        for (int k = 0; k < servo::kFeatureCount; ++k)
          if (s.config.law.features[k]) names.append(servo::feature_names(s.config.feature_set)[k]);
        return names;
      })
      // All six slots' names in the scene's feature set (servo.orientation): FEATURE_NAMES, or
      // with ecc_cos and ecc_sin in alpha's and phi1's places.
      .def_property_readonly("feature_names", [](const PyScene& s) {
        const auto& names = servo::feature_names(s.config.feature_set);
        return std::vector<std::string>(names.begin(), names.end());
      })
      .def_property_readonly("servo_rate_hz", [](const PyScene& s) { return s.config.servo_rate_hz; })
      .def("__repr__", [](const PyScene& s) { return "<usvs.Scene " + s.config.name + " (" + s.config.source + ")>"; });
  m.def("_load_scene", [](const std::string& name, const std::vector<std::string>& overrides) {
          return std::make_shared<PyScene>(bench::load_scene(name, overrides, "usvs.load_scene overrides"));
        }, py::arg("name_or_path"), py::arg("overrides"));
  m.def("scene_names", &bench::bundled_scene_names);
  m.def("_run_episode", &run_episode, py::arg("scene"), py::arg("seed"), py::arg("trace"));
  m.def("_bench", &run_bench, py::arg("suite"), py::arg("trials"), py::arg("jobs"), py::arg("out"));
  m.def("feature_names", [] { return std::vector<std::string>(servo::kFeatureNames.begin(), servo::kFeatureNames.end()); });
}

}  // namespace usvs::python
