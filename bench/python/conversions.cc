#include "bench/python/conversions.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sim/core/input_error.h"

namespace usvs::python {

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

}  // namespace usvs::python
