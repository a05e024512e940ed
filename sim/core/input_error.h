// The one error type for bad input at every boundary of usvs (mesh files, scenes, suites, MJCF,
// command-line values). Its message names the file, the field, the value and what was expected,
// on one line, so a researcher can fix the input without reading the code:
//   meshes/kidney.stl: mesh-scale = -1: expected a finite number > 0
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace usvs {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string field, std::string value, std::string expected)
      : std::runtime_error(compose(file, field, value, expected)),
        file_(std::move(file)), field_(std::move(field)), value_(std::move(value)),
        expected_(std::move(expected)) {}

  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& expected() const { return expected_; }

  // A number as an error shows it: 9 significant digits (4, 0.0015, 1000000, 1e+12, nan), not
  // std::to_string's fixed six decimals (4.000000, 0.001500, 1000000.000000); 17 when 9 would
  // not tell it from its neighbours (25.000000005 is not 25).
  static std::string number(double value) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.9g", value);
    if (std::strtod(buffer, nullptr) != value && value == value) std::snprintf(buffer, sizeof buffer, "%.17g", value);
    return buffer;
  }

 private:
  static std::string compose(const std::string& file, const std::string& field,
                             const std::string& value, const std::string& expected) {
    std::ostringstream out;
    out << (file.empty() ? "<input>" : file) << ": " << field;
    if (!value.empty()) out << " = " << value;
    out << ": expected " << expected;
    return out.str();
  }
  std::string file_, field_, value_, expected_;
};

}  // namespace usvs
