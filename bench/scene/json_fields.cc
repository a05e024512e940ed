#include "bench/scene/json_fields.h"

#include <cmath>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace {

// Levenshtein distance, for "did you mean" on a misspelt key.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Line and column (from 1) of byte offset `byte` (nlohmann counts from 1 past the error) in text.
std::string line_and_column(const std::string& text, size_t byte) {
  size_t line = 1, column = 1;
  for (size_t k = 0; k + 1 < byte && k < text.size(); ++k) {
    if (text[k] == '\n') ++line, column = 1;
    else ++column;
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::string range_text(double low, double high, bool low_open) {
  std::ostringstream out;
  out << "a number in " << (low_open ? "(" : "[") << low << ", " << high << "]";
  return out.str();
}

}  // namespace

JsonFields::JsonFields(const nlohmann::json& object, std::string file, std::string path)
    : object_(object), file_(std::move(file)), path_(std::move(path)) {
  if (!object_.is_null() && !object_.is_object())
    throw InputError(file_, path_.empty() ? "<root>" : path_, object_.dump(), "a JSON object");
}

const nlohmann::json* JsonFields::lookup(const std::string& key) const {
  read_.insert(key);
  if (!object_.is_object()) return nullptr;
  const auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

void JsonFields::fail(const std::string& key, const nlohmann::json& value, const std::string& expected) const {
  throw InputError(file_, field(key), value.dump(), expected);
}

bool JsonFields::has(const std::string& key) const {
  return object_.is_object() && object_.contains(key);
}

double JsonFields::number(const std::string& key, double fallback, double low, double high, bool low_open) const {
  const auto* v = lookup(key);
  if (!v) return fallback;
  if (!v->is_number()) fail(key, *v, range_text(low, high, low_open));
  const double x = v->get<double>();
  if (!std::isfinite(x) || x < low || x > high || (low_open && x == low)) fail(key, *v, range_text(low, high, low_open));
  return x;
}

int JsonFields::integer(const std::string& key, int fallback, int low, int high) const {
  const auto* v = lookup(key);
  if (!v) return fallback;
  std::ostringstream expected;
  expected << "an integer in [" << low << ", " << high << "]";
  if (!v->is_number_integer()) fail(key, *v, expected.str());
  const auto x = v->get<long long>();
  if (x < low || x > high) fail(key, *v, expected.str());
  return static_cast<int>(x);
}

bool JsonFields::boolean(const std::string& key, bool fallback) const {
  const auto* v = lookup(key);
  if (!v) return fallback;
  if (!v->is_boolean()) fail(key, *v, "true or false");
  return v->get<bool>();
}

std::string JsonFields::text(const std::string& key, const std::string& fallback) const {
  const auto* v = lookup(key);
  if (!v) return fallback;
  if (!v->is_string()) fail(key, *v, "a string");
  return v->get<std::string>();
}

std::string JsonFields::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& choices) const {
  const std::string value = text(key, fallback);
  for (const auto& c : choices)
    if (value == c) return value;
  std::string expected = "one of";
  for (size_t k = 0; k < choices.size(); ++k) expected += (k ? ", " : " ") + choices[k];
  fail(key, value, expected);
}

std::vector<double> JsonFields::numbers(const std::string& key, const std::vector<double>& fallback, size_t count) const {
  const auto* v = lookup(key);
  if (!v) return fallback;
  const std::string expected = "an array of " + std::to_string(count) + " finite numbers";
  if (!v->is_array() || v->size() != count) fail(key, *v, expected);
  std::vector<double> out;
  for (const auto& x : *v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) fail(key, *v, expected);
    out.push_back(x.get<double>());
  }
  return out;
}

JsonFields JsonFields::object(const std::string& key) const {
  const auto* v = lookup(key);
  if (v && !v->is_object()) fail(key, *v, "a JSON object");
  return JsonFields(v ? *v : nlohmann::json::object(), file_, field(key));
}

namespace {

// The error for `key` of `fields`, listing `known` and the nearest of them within two edits.
template <class Keys>
[[noreturn]] void unknown_key(const JsonFields& fields, const std::string& key, const Keys& known_keys) {
  std::string known, nearest;
  size_t nearest_distance = 3;  // suggest only a key within two edits
  for (const auto& k : known_keys) {
    known += (known.empty() ? "" : ", ") + std::string(k);
    const size_t d = edit_distance(key, k);
    if (d < nearest_distance) nearest_distance = d, nearest = k;
  }
  throw InputError(fields.file(), fields.field(key), "(unknown key)",
                   "one of the known keys: " + known +
                       (nearest.empty() ? "" : " (did you mean " + fields.field(nearest) + "?)"));
}

}  // namespace

void JsonFields::finish() const {
  if (!object_.is_object()) return;
  for (const auto& [key, value] : object_.items())
    if (!read_.count(key)) unknown_key(*this, key, read_);
}

void JsonFields::expect_only(const std::vector<std::string>& keys) const {
  if (!object_.is_object()) return;
  for (const auto& [key, value] : object_.items())
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) unknown_key(*this, key, keys);
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "file", "", "an existing, readable JSON file");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::json::parse(text.str(), nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, "json", "syntax error at " + line_and_column(text.str(), e.byte),
                     "valid JSON (comments allowed)");
  } catch (const nlohmann::json::out_of_range&) {
    // The only range error of parsing: a number literal beyond a double (1e400).
    throw InputError(path, "json", "a number too large for a double", "numbers within +-1.8e308");
  }
}

std::vector<std::string> json_names_in(const std::string& directory) {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  if (fs::is_directory(directory))
    for (const auto& entry : fs::directory_iterator(directory))
      if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string resolve_named_file(const std::string& name_or_file, const std::string& directory, const std::string& kind) {
  namespace fs = std::filesystem;
  std::string path = name_or_file;
  // A bare name is a bundled file unless a file (not a directory) of that name is here.
  if (!fs::is_regular_file(path) && name_or_file.find('/') == std::string::npos &&
      fs::path(name_or_file).extension() != ".json")
    path = (fs::path(directory) / (name_or_file + ".json")).string();
  if (!fs::is_regular_file(path)) {
    std::string known;
    for (const auto& n : json_names_in(directory)) known += (known.empty() ? "" : ", ") + n;
    throw InputError(name_or_file, kind, "'" + name_or_file + "'", "a " + kind + " file or one of: " + known);
  }
  return path;
}

void apply_override(nlohmann::json& root, const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(source, "--set", "'" + assignment + "'", "key=value, e.g. servo.gain=0.5");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  const std::string label = source == "command line" ? "--set " + key : key;
  nlohmann::json value;
  try {
    value = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    value = text;  // a bare word: a string
  } catch (const nlohmann::json::out_of_range&) {
    throw InputError(source, label, text, "a number within +-1.8e308");
  }
  nlohmann::json* node = &root;
  std::stringstream path(key);
  std::string part;
  std::vector<std::string> parts;
  while (std::getline(path, part, '.')) parts.push_back(part);
  for (size_t k = 0; k + 1 < parts.size(); ++k) {
    if (!node->is_object()) throw InputError(source, label, text, "a path through JSON objects");
    // Removing a key under a block that is absent removes nothing (and creates no block).
    if (value.is_null() && !node->contains(parts[k])) return;
    node = &(*node)[parts[k]];
  }
  if (node->is_null()) *node = nlohmann::json::object();
  if (!node->is_object()) throw InputError(source, label, text, "a path through JSON objects");
  // key=null removes the key: an optional block or field back to its absence (its default).
  if (value.is_null()) node->erase(parts.back());
  else (*node)[parts.back()] = value;
}

}  // namespace usvs::bench
