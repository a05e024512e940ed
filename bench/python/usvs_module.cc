// The compiled part of the Python module usvs (usvs._usvs): meshes and their slices, scenes,
// episodes, suites, and the stepping environment bench::ServoEnv. The pure-Python package
// (bench/python/usvs/__init__.py) adds keyword conveniences, the spaces and the Env class.
// Arrays are copied in and out as numpy float64 (uint8 for images); every long C++ call (an
// episode, a batch, a step) runs with the GIL released. usvs::InputError becomes
// usvs.InputError (a ValueError) or FileNotFoundError, with its message and its file, field,
// value and expected as attributes.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/batch/batch.h"
#include "bench/batch/batch_results.h"
#include "bench/batch/suite.h"
#include "bench/loop/bmode_sensing.h"
#include "bench/loop/episode.h"
#include "bench/loop/episode_log.h"
#include "bench/scene/json_fields.h"
#include "bench/scene/scene.h"
#include "bench/scene/seeds.h"
#include "bench/env/servo_env.h"
#include "bench/env/vec_env.h"
#include "servo/measurement.h"
#include "servo/se3.h"
#include "sim/core/input_error.h"
#include "sim/imaging/bmode.h"
#include "sim/imaging/imager.h"
#include "sim/imaging/slicer.h"
#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"

namespace py = pybind11;

namespace usvs::python {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// --- Conversions. ---

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const auto& v : j) out.append(to_python(v));
      return out;
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (auto it = j.begin(); it != j.end(); ++it) out[py::str(it.key())] = to_python(it.value());
      return out;
    }
    default: return py::none();
  }
}

py::array_t<double> vector_array(const double* data, py::ssize_t n) {
  py::array_t<double> out(n);
  std::copy(data, data + n, out.mutable_data());
  return out;
}
template <typename Derived>
py::array_t<double> vector_array(const Eigen::MatrixBase<Derived>& v) {
  const Eigen::VectorXd copy = v;
  return vector_array(copy.data(), copy.size());
}
py::array_t<double> matrix_array(const Eigen::MatrixXd& m) {
  py::array_t<double> out({m.rows(), m.cols()});
  auto view = out.mutable_unchecked<2>();
  for (py::ssize_t r = 0; r < m.rows(); ++r)
    for (py::ssize_t c = 0; c < m.cols(); ++c) view(r, c) = m(r, c);
  return out;
}

// A pose from six numbers (tx ty tz rx ry rz: m, theta u in rad) or a 4x4 homogeneous matrix.
Eigen::Isometry3d pose_from_python(const py::handle& pose, const std::string& what) {
  const py::array_t<double, py::array::c_style | py::array::forcecast> a =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pose);
  if (!a) throw InputError("<python>", what, py::str(py::repr(pose)), "six numbers (tx ty tz rx ry rz) or a 4x4 matrix");
  for (py::ssize_t k = 0; k < a.size(); ++k)
    if (!std::isfinite(a.data()[k]))
      throw InputError("<python>", what, py::str(py::repr(pose)), "finite numbers");
  if (a.ndim() == 1 && a.shape(0) == 6) {
    servo::Vector6d v;
    std::copy(a.data(), a.data() + 6, v.data());
    return servo::pose_from_vector(v);
  }
  if (a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = a.at(r, c);
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
        (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12)
      throw InputError("<python>", what, "a 4x4 matrix", "a rigid transform (orthonormal rotation, last row 0 0 0 1)");
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R;
    X.translation() = m.topRightCorner<3, 1>();
    return X;
  }
  std::ostringstream shape;
  shape << "an array of shape (";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) shape << (d ? ", " : "") << a.shape(d);
  shape << (a.ndim() == 1 ? ",)" : ")");
  throw InputError("<python>", what, shape.str(), "six numbers (tx ty tz rx ry rz) or a 4x4 matrix");
}

servo::Vector6d twist_from_python(const py::handle& v, const std::string& what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
  if (!a || a.ndim() != 1 || a.shape(0) != 6)
    throw InputError("<python>", what, py::str(py::repr(v)), "six numbers (vx vy vz wx wy wz)");
  servo::Vector6d out;
  std::copy(a.data(), a.data() + 6, out.data());
  if (!out.allFinite()) throw InputError("<python>", what, py::str(py::repr(v)), "finite numbers");
  return out;
}

// --- Meshes. ---

struct PyMesh {
  PyMesh(sim::TriangleMesh triangles, std::string source)
      : name(std::move(source)), mesh(std::move(triangles), name), slicer(mesh) {}
  std::string name;
  sim::SlicingMesh mesh;
  sim::MeshSlicer slicer;  // reads `mesh`: declared after it
};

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

// --- Scenes and episodes. ---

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
      if (c.tracking && !r.tracking) continue;  // a tracking suite's moving-target columns, as in results.csv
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

// --- The environment. ---

// What an observation holds besides the features.
enum class EnvImage { none, binary, bmode };

// The image mode usvs.Env(image=...) names; 'bmode' needs a scene that renders B-mode images.
EnvImage image_kind(const std::string& image, const bench::SceneModel& model) {
  if (image == "none") return EnvImage::none;
  if (image == "binary") return EnvImage::binary;
  if (image != "bmode") throw std::invalid_argument("usvs.Env: image = '" + image + "': expected None, 'binary' or 'bmode'");
  if (model.config.sensing_source != bench::SensingSource::bmode)
    throw InputError(model.config.source, "sensing.source", "\"geometry\"",
                     "\"bmode\" for image='bmode' (the scene renders no B-mode image; overrides={'sensing.source': "
                     "'bmode'} or the scene soft-tissue-bmode)");
  return EnvImage::bmode;
}

bench::AgentSpec agent_spec(bool normalized, double max_translation_speed, double max_rotation_speed,
                            double success_bonus, double failure_penalty) {
  bench::AgentSpec a;
  a.normalized = normalized;
  for (int k = 0; k < 3; ++k) a.scale[k] = max_translation_speed, a.scale[k + 3] = max_rotation_speed;
  a.success_bonus = success_bonus;
  a.failure_penalty = failure_penalty;
  return a;
}

// An env's current image into `out` (rows x cols bytes): the B-mode image as it is, or the binary
// section as 0 / 255.
void copy_image(const bench::ServoEnv& env, EnvImage kind, std::uint8_t* out) {
  const bool bmode = kind == EnvImage::bmode;
  const auto& px = bmode ? env.bmode_image().pixels : env.image().pixels;
  const std::uint8_t* in = px.data();
  if (bmode) std::copy(in, in + px.size(), out);
  else for (Eigen::Index k = 0; k < px.size(); ++k) out[k] = in[k] ? 255 : 0;
}

// The compiled core of usvs.Env: observation = [s (6), s - s* (6)] (float64; the error on the
// driving features, 0 elsewhere), optionally with an image (uint8, row 0 at the transducer): the
// binary section (0 or 255), or the B-mode image the snake read (a sensing.source bmode scene). The action is the probe body twist (m/s, rad/s), or with `normalized` a
// vector in [-1, 1]^6 scaled by the speed limits; it is clipped to the action bounds.
// Reward: -|normalized error|_2 over the driving features, + success_bonus on convergence,
// - failure_penalty on a failure (not on truncation).
class PyEnv {
 public:
  PyEnv(std::shared_ptr<PyScene> scene, const std::string& image, bool normalized_action, double max_translation_speed,
        double max_rotation_speed, double success_bonus, double failure_penalty, int max_steps, std::uint64_t seed)
      : scene_(std::move(scene)), model_(scene_->model()), image_(image_kind(image, *model_)),
        env_(*model_, {.binary_image = image_ == EnvImage::binary, .max_steps = max_steps}),
        agent_(agent_spec(normalized_action, max_translation_speed, max_rotation_speed, success_bonus, failure_penalty)),
        base_seed_(seed) {
    const sim::ProbeGeometry& probe = model_->config.probe;
    const servo::BinaryImage blank = sim::rasterize({}, probe);
    image_rows_ = static_cast<int>(blank.pixels.rows());
    image_cols_ = static_cast<int>(blank.pixels.cols());
  }

  py::tuple reset(std::optional<std::uint64_t> seed, std::optional<py::object> start_offset) {
    if (seed) base_seed_ = *seed, episodes_since_seed_ = 0;
    const std::uint64_t episode_seed =
        episodes_since_seed_ == 0 ? base_seed_ : bench::splitmix64(base_seed_ + episodes_since_seed_);
    ++episodes_since_seed_;
    std::optional<servo::Vector6d> offset;
    if (start_offset && !start_offset->is_none()) offset = twist_from_python(*start_offset, "options['start_offset']");
    bool started;
    {
      py::gil_scoped_release release;
      started = env_.reset(episode_seed, offset);
    }
    if (!started)
      throw std::runtime_error(std::string("usvs.Env.reset: the episode ended before the servo started: ") +
                               bench::status_name(*env_.status()) + " (" + env_.reason() + ")");
    return py::make_tuple(observation(), info());
  }

  py::tuple step(const py::handle& action) {
    const servo::Vector6d v = agent_.twist(twist_from_python(action, "action"));
    if (env_.done())
      throw std::runtime_error("usvs.Env.step: the episode is over (" + env_.reason() + "): call reset()");
    {
      py::gil_scoped_release release;
      env_.step(v);
    }
    const bool terminated = env_.converged() || env_.failed();
    const bool truncated = env_.truncated();
    return py::make_tuple(observation(), reward(), terminated, truncated, info());
  }

  // The C++ step alone, `count` times (GIL released once) with the twist `action`, or the
  // scene's law when it is None, resetting with the next seed when an episode ends: for the
  // Python-overhead benchmark (bench/perf/env_benchmark.py). Returns the resets it made.
  long step_repeatedly(const py::object& action, long count) {
    const bool law = action.is_none();
    const servo::Vector6d constant = law ? servo::Vector6d::Zero() : twist_from_python(action, "action");
    long resets = 0;
    py::gil_scoped_release release;
    for (long k = 0; k < count; ++k) {
      if (env_.done()) {
        ++resets;
        if (!env_.reset(bench::splitmix64(base_seed_ + episodes_since_seed_++)))
          throw std::runtime_error(std::string("usvs.Env: reset failed: ") + env_.reason());
      }
      env_.step(law ? env_.control_law_twist() : constant);
    }
    return resets;
  }

  double reward() const { return bench::reward(env_, agent_); }

  py::object observation() const {
    py::array_t<double> features(12);
    double* out = features.mutable_data();
    std::copy(env_.features().data(), env_.features().data() + 6, out);
    std::copy(env_.error().data(), env_.error().data() + 6, out + 6);
    if (image_ == EnvImage::none) return features;
    py::dict obs;
    obs["features"] = features;
    obs["image"] = image();
    return obs;
  }

  py::array_t<std::uint8_t> image() const {
    const bool bmode = image_ == EnvImage::bmode;
    const auto& px = bmode ? env_.bmode_image().pixels : env_.image().pixels;
    py::array_t<std::uint8_t> out({static_cast<py::ssize_t>(px.rows()), static_cast<py::ssize_t>(px.cols())});
    copy_image(env_, image_, out.mutable_data());
    return out;
  }

  py::dict info() const {
    py::dict d;
    d["step"] = env_.steps();
    d["time"] = env_.time();
    d["settled_error"] = env_.settled_error();
    d["converged"] = env_.converged();
    d["status"] = env_.status() ? py::str(bench::status_name(*env_.status())) : py::object(py::none());
    d["reason"] = env_.reason();
    if (env_.bmode()) {
      // The polar snake on the last image (the trace's snake_* columns).
      const bench::SnakeReport& s = env_.snake();
      py::dict snake;
      snake["status"] = servo::snake_status_name(s.status);
      snake["energy"] = s.energy;
      snake["iterations"] = s.iterations;
      snake["lost_rays"] = s.lost_rays;
      snake["frame"] = env_.bmode_frame();
      d["snake"] = snake;
    }
    return d;
  }

  bench::ServoEnv& env() { return env_; }
  const bench::ServoEnv& env() const { return env_; }
  const servo::Vector6d& scale() const { return agent_.scale; }
  bool normalized() const { return agent_.normalized; }
  int image_rows() const { return image_rows_; }
  int image_cols() const { return image_cols_; }
  const std::shared_ptr<PyScene>& scene() const { return scene_; }

 private:
  std::shared_ptr<PyScene> scene_;
  std::shared_ptr<const bench::SceneModel> model_;
  EnvImage image_;
  bench::ServoEnv env_;
  bench::AgentSpec agent_;
  std::uint64_t base_seed_;
  std::uint64_t episodes_since_seed_ = 0;
  int image_rows_ = 0, image_cols_ = 0;
};

// The compiled core of usvs.VecEnv: bench::VecServoEnv with numpy arrays in and out (the GIL
// released while the envs step).
class PyVecEnv {
 public:
  PyVecEnv(std::shared_ptr<PyScene> scene, int num_envs, int threads, const std::string& image, bool normalized_action,
           double max_translation_speed, double max_rotation_speed, double success_bonus, double failure_penalty,
           int max_steps)
      : scene_(std::move(scene)), model_(scene_->model()), image_(image_kind(image, *model_)),
        vec_(*model_, num_envs, threads, {.binary_image = image_ == EnvImage::binary, .max_steps = max_steps},
             agent_spec(normalized_action, max_translation_speed, max_rotation_speed, success_bonus, failure_penalty)) {
    const servo::BinaryImage blank = sim::rasterize({}, model_->config.probe);
    image_rows_ = static_cast<int>(blank.pixels.rows());
    image_cols_ = static_cast<int>(blank.pixels.cols());
  }

  py::tuple reset(const std::vector<std::uint64_t>& seeds) {
    {
      py::gil_scoped_release release;
      vec_.reset(seeds);
    }
    return py::make_tuple(observations(), infos());
  }

  py::tuple step(const py::array_t<double, py::array::c_style | py::array::forcecast>& actions) {
    const int n = vec_.num_envs();
    if (actions.ndim() != 2 || actions.shape(0) != n || actions.shape(1) != 6)
      throw std::invalid_argument("usvs.VecEnv.step: actions of shape " + shape_text(actions) + ": expected (" +
                                  std::to_string(n) + ", 6)");
    {
      py::gil_scoped_release release;
      vec_.step(actions.data());
    }
    py::array_t<double> rewards(n);
    py::array_t<bool> terminated(n), truncated(n);
    std::copy(vec_.rewards().begin(), vec_.rewards().end(), rewards.mutable_data());
    for (int i = 0; i < n; ++i) {
      terminated.mutable_data()[i] = vec_.terminated()[i] != 0;
      truncated.mutable_data()[i] = vec_.truncated()[i] != 0;
    }
    return py::make_tuple(observations(), rewards, terminated, truncated, infos());
  }

  py::array_t<double> expert_actions() const {
    py::array_t<double> out({static_cast<py::ssize_t>(vec_.num_envs()), static_cast<py::ssize_t>(6)});
    double* data = out.mutable_data();
    py::gil_scoped_release release;
    vec_.expert_actions(data);
    return out;
  }

  py::object observations() const {
    const int n = vec_.num_envs();
    py::array_t<double> features({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(bench::VecServoEnv::kObservationSize)});
    std::copy(vec_.observations().begin(), vec_.observations().end(), features.mutable_data());
    if (image_ == EnvImage::none) return features;
    py::array_t<std::uint8_t> images({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(image_rows_),
                                      static_cast<py::ssize_t>(image_cols_)});
    std::uint8_t* out = images.mutable_data();
    const size_t size = static_cast<size_t>(image_rows_) * image_cols_;
    for (int i = 0; i < n; ++i) {
      const bench::ServoEnv& env = vec_.env(i);
      const auto& px = image_ == EnvImage::bmode ? env.bmode_image().pixels : env.image().pixels;
      if (static_cast<size_t>(px.size()) == size) copy_image(env, image_, out + i * size);
      else std::fill(out + i * size, out + (i + 1) * size, 0);
    }
    py::dict obs;
    obs["features"] = features;
    obs["image"] = images;
    return obs;
  }

  // Per-env arrays: step, episode_seed, converged, settled_error, and the status words.
  py::dict infos() const {
    const int n = vec_.num_envs();
    py::array_t<long> step(n);
    py::array_t<std::uint64_t> seed(n);
    py::array_t<bool> converged(n);
    py::array_t<double> settled(n);
    py::list status;
    for (int i = 0; i < n; ++i) {
      const bench::ServoEnv& env = vec_.env(i);
      step.mutable_data()[i] = env.steps();
      seed.mutable_data()[i] = env.seed();
      converged.mutable_data()[i] = env.converged();
      settled.mutable_data()[i] = env.settled_error();
      status.append(env.status() ? py::str(bench::status_name(*env.status())) : py::object(py::none()));
    }
    py::dict d;
    d["step"] = step;
    d["episode_seed"] = seed;
    d["converged"] = converged;
    d["settled_error"] = settled;
    d["status"] = status;
    return d;
  }

  int num_envs() const { return vec_.num_envs(); }
  int threads() const { return vec_.threads(); }
  py::tuple image_shape() const { return py::make_tuple(image_rows_, image_cols_); }
  const std::shared_ptr<PyScene>& scene() const { return scene_; }

 private:
  static std::string shape_text(const py::array& a) {
    std::string text = "(";
    for (py::ssize_t k = 0; k < a.ndim(); ++k) text += (k ? ", " : "") + std::to_string(a.shape(k));
    return text + ")";
  }

  std::shared_ptr<PyScene> scene_;
  std::shared_ptr<const bench::SceneModel> model_;
  EnvImage image_;
  bench::VecServoEnv vec_;
  int image_rows_ = 0, image_cols_ = 0;
};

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

  py::class_<PyScene, std::shared_ptr<PyScene>>(m, "Scene", "A validated scene (scenes/*.json with overrides).")
      .def_property_readonly("name", [](const PyScene& s) { return s.config.name; })
      .def_property_readonly("source", [](const PyScene& s) { return s.config.source; })
      .def_property_readonly("description", [](const PyScene& s) { return s.config.description; })
      .def_property_readonly("config", [](const PyScene& s) { return to_python(s.config.to_json()); })
      .def_property_readonly("features", [](const PyScene& s) {
        py::list names;
        for (int k = 0; k < servo::kFeatureCount; ++k)
          if (s.config.law.features[k]) names.append(servo::kFeatureNames[k]);
        return names;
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

  py::class_<PyEnv>(m, "_Env")
      .def(py::init<std::shared_ptr<PyScene>, std::string, bool, double, double, double, double, int, std::uint64_t>(),
           py::arg("scene"), py::arg("image"), py::arg("normalized_action"), py::arg("max_translation_speed"),
           py::arg("max_rotation_speed"), py::arg("success_bonus"), py::arg("failure_penalty"), py::arg("max_steps"),
           py::arg("seed"))
      .def("_reset", &PyEnv::reset, py::arg("seed"), py::arg("start_offset"))
      .def("step", &PyEnv::step, py::arg("action"),
           "Applies the action for one servo period: (obs, reward, terminated, truncated, info).")
      .def("_step_repeatedly", &PyEnv::step_repeatedly, py::arg("action"), py::arg("count"))
      .def("expert_action", [](const PyEnv& e) {
             servo::Vector6d v = e.env().control_law_twist();
             if (e.normalized()) v = v.cwiseQuotient(e.scale());
             return vector_array(v);
           }, "The scene's control law (eq. 55-56) at the current image, as an action.")
      .def_property_readonly("interaction_matrix", [](const PyEnv& e) { return matrix_array(e.env().interaction()); })
      .def_property_readonly("interaction_matrix_desired",
                             [](const PyEnv& e) { return matrix_array(e.env().interaction_desired()); })
      .def_property_readonly("features", [](const PyEnv& e) { return vector_array(e.env().features()); })
      .def_property_readonly("desired_features", [](const PyEnv& e) { return vector_array(e.env().desired()); })
      .def_property_readonly("error", [](const PyEnv& e) { return vector_array(e.env().error()); })
      .def_property_readonly("normalized_error", [](const PyEnv& e) { return vector_array(e.env().normalized_error()); })
      .def_property_readonly("probe_pose", [](const PyEnv& e) { return vector_array(servo::pose_to_vector(e.env().probe_pose())); })
      .def_property_readonly("target_pose", [](const PyEnv& e) { return vector_array(servo::pose_to_vector(e.env().target())); })
      .def_property_readonly("joint_positions", [](const PyEnv& e) { return vector_array(e.env().joint_positions()); })
      .def_property_readonly("achieved_twist", [](const PyEnv& e) { return vector_array(e.env().achieved_twist()); })
      .def_property_readonly("position_error_mm", [](const PyEnv& e) { return e.env().position_error_mm(); })
      .def_property_readonly("rotation_error_deg", [](const PyEnv& e) { return e.env().rotation_error_deg(); })
      .def_property_readonly("episode_seed", [](const PyEnv& e) { return e.env().seed(); })
      .def_property_readonly("max_steps", [](const PyEnv& e) { return e.env().max_steps(); })
      .def_property_readonly("scale", [](const PyEnv& e) { return vector_array(e.scale()); })
      .def_property_readonly("image_shape", [](const PyEnv& e) { return py::make_tuple(e.image_rows(), e.image_cols()); })
      .def_property_readonly("scene", &PyEnv::scene)
      .def_property_readonly("driving_mask", [](const PyEnv& e) {
        py::list mask;
        for (int k = 0; k < 6; ++k) mask.append(bool(e.env().driving_features()[k]));
        return mask;
      });

  py::class_<PyVecEnv>(m, "_VecEnv")
      .def(py::init<std::shared_ptr<PyScene>, int, int, std::string, bool, double, double, double, double, int>(),
           py::arg("scene"), py::arg("num_envs"), py::arg("threads"), py::arg("image"), py::arg("normalized_action"),
           py::arg("max_translation_speed"), py::arg("max_rotation_speed"), py::arg("success_bonus"),
           py::arg("failure_penalty"), py::arg("max_steps"))
      .def("_reset", &PyVecEnv::reset, py::arg("seeds"))
      .def("step", &PyVecEnv::step, py::arg("actions"),
           "Steps every env (autoreset in next-step mode): (obs, rewards, terminated, truncated, infos).")
      .def("expert_actions", &PyVecEnv::expert_actions, "The scene's law at every env's current image, (num_envs, 6).")
      .def_property_readonly("num_envs", &PyVecEnv::num_envs)
      .def_property_readonly("threads", &PyVecEnv::threads)
      .def_property_readonly("image_shape", &PyVecEnv::image_shape)
      .def_property_readonly("scene", &PyVecEnv::scene);
}
