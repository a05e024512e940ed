#include "bench/python/env_bindings.h"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bench/env/servo_env.h"
#include "bench/env/vec_env.h"
#include "bench/loop/episode_log.h"
#include "bench/scene/seeds.h"
#include "bench/python/conversions.h"
#include "bench/python/scene_bindings.h"
#include "sim/core/input_error.h"

namespace usvs::python {
namespace {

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

}  // namespace

void bind_envs(py::module_& m) {
  py::class_<PyEnv>(m, "_Env")
      .def(py::init<std::shared_ptr<PyScene>, std::string, bool, double, double, double, double, int, std::uint64_t>(),
           py::arg("scene"), py::arg("image"), py::arg("normalized_action"), py::arg("max_translation_speed"),
           py::arg("max_rotation_speed"), py::arg("success_bonus"), py::arg("failure_penalty"), py::arg("max_steps"),
           py::arg("seed"))
      .def("_reset", &PyEnv::reset, py::arg("seed"), py::arg("start_offset"))
      .def("step", &PyEnv::step, py::arg("action"),
           "Applies the action for one servo period: (obs, reward, terminated, truncated, info).")
      .def("_step_repeatedly", &PyEnv::step_repeatedly, py::arg("action"), py::arg("count"))
      .def("episode_summary", [](PyEnv& e) {
             if (!e.env().done()) throw std::runtime_error("usvs.Env.episode_summary: the episode is not over: step until it ends");
             return to_python(bench::summary_json(e.env().result(), e.env().config()));
           },
           "After the episode ended: what summary.json of usvs run holds (outcome, status, pose errors, "
           "observability, the resolved scene).")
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

}  // namespace usvs::python
