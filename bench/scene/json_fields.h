// Validated reading of a JSON configuration object (scenes, suites): every field is read through
// one of these calls, with its default and its admissible range, and finish() rejects the keys
// nobody read. Errors are usvs::InputError naming the file, the dotted field path, the value and
// what was expected:  scenes/x.json: servo.gain = -1: expected a number in (0, 10]
#pragma once

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace usvs::bench {

class JsonFields {
 public:
  JsonFields(const nlohmann::json& object, std::string file, std::string path = "");

  double number(const std::string& key, double fallback, double low, double high,
                bool low_open = false) const;
  int integer(const std::string& key, int fallback, int low, int high) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  // One of `choices`.
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& choices) const;
  // A fixed-length array of finite numbers.
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback,
                              size_t count) const;
  bool has(const std::string& key) const;
  // The raw value (nullptr when absent), marked as read: for arrays and objects of free-form
  // content (suite methods, sweeps) that the caller validates itself, throwing InputError with
  // field(key).
  const nlohmann::json* value(const std::string& key) const { return lookup(key); }
  // A nested object (empty when absent); read it through the returned fields.
  JsonFields object(const std::string& key) const;
  // Throws for any key that was not read.
  void finish() const;
  // Throws for the first key not among `keys`, before anything is read: a misspelt section is
  // named as such instead of as the missing field it leaves.
  void expect_only(const std::vector<std::string>& keys) const;

  const std::string& file() const { return file_; }
  std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

 private:
  const nlohmann::json* lookup(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const nlohmann::json& value, const std::string& expected) const;

  nlohmann::json object_;
  std::string file_, path_;
  mutable std::set<std::string> read_;
};

// Parses a JSON file that may contain // and /* */ comments. Throws InputError naming the file
// for a missing file or a syntax error (with nlohmann's byte position).
nlohmann::json read_json_file(const std::string& path);

// The names (file stems) of the .json files in `directory`, sorted: the bundled scenes or suites.
std::vector<std::string> json_names_in(const std::string& directory);

// Resolves a configuration argument: an existing regular file is taken as it is; a bare NAME
// (no '/', no .json) is `directory`/NAME.json. Throws InputError naming the argument as a `kind`
// ("scene", "suite") and listing the bundled names when neither exists.
std::string resolve_named_file(const std::string& name_or_file, const std::string& directory, const std::string& kind);

// Applies "a.b.c=value" to `root` (value parsed as JSON, else taken as a string); "a.b.c=null"
// removes a.b.c (an optional block or field back to its default). Throws InputError when the
// assignment has no '='.
void apply_override(nlohmann::json& root, const std::string& assignment, const std::string& source);

}  // namespace usvs::bench
