// Values between C++ and Python for the module usvs._usvs: JSON as Python objects, Eigen vectors
// and matrices as numpy float64 arrays (copied), poses and twists from Python sequences or arrays.
// A bad value is a usvs::InputError naming what it is ("<python>" as its file).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "servo/se3.h"

namespace usvs::python {

namespace py = pybind11;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

py::object to_python(const nlohmann::json& j);
py::array_t<double> vector_array(const double* data, py::ssize_t n);
template <typename Derived>
py::array_t<double> vector_array(const Eigen::MatrixBase<Derived>& v) {
  const Eigen::VectorXd copy = v;
  return vector_array(copy.data(), copy.size());
}
py::array_t<double> matrix_array(const Eigen::MatrixXd& m);
// A pose from six numbers (tx ty tz rx ry rz: m, theta u in rad) or a 4x4 homogeneous matrix.
Eigen::Isometry3d pose_from_python(const py::handle& pose, const std::string& what);
// A twist (vx vy vz wx wy wz: m/s, rad/s) from six finite numbers.
servo::Vector6d twist_from_python(const py::handle& v, const std::string& what);

}  // namespace usvs::python
