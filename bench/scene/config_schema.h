// A configuration's fields declared once (as MuJoCo's mjs/mjModel field lists and Drake's
// Serialize with DRAKE_NVP do): each field's key, kind, range, unit, one doc line, where its
// value lives in the configuration struct, when it is written, and when it cannot act. One
// table drives parsing (validated, with the file and field in every error), to_json, the
// inactive-setting check of `usvs run` and the suites, and the generated field reference
// (`usvs fields`, scenes/FIELDS.md). Defaults are the configuration struct's own initialisers:
// written once, in its header.
//
// A field whose value needs more than one number (a pose, a file resolved against the scene's
// folder, a feature mask) is `custom`: its code reads and writes it, the table documents it and
// holds its inactivity rule.
#pragma once

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "bench/scene/json_fields.h"

namespace usvs::bench {

// section: a whole block (its rule covers every key under it); custom: read and written by code.
// The accessors of a number, integer or boolean member of a configuration, read and written as a
// double: `.get` and `.set` of a Field (or of any table entry with members of those names).
#define USVS_FIELD_MEMBER(Config, member)                                 \
  .get = [](const Config& c) { return static_cast<double>(c.member); }, \
  .set = [](Config& c, double v) { c.member = static_cast<std::remove_reference_t<decltype(c.member)>>(v); }

enum class FieldKind { number, integer, boolean, choice, custom, section };

// Why a setting cannot change an episode of a configuration, and when that is so: a rule shared
// by every field it covers, so its words are written once.
template <class Config>
struct InactiveRule {
  const char* reason;
  bool (*applies)(const Config&);
};

template <class Config>
struct Field {
  std::string key;   // dotted path from the file's root, e.g. "servo.gain"
  FieldKind kind = FieldKind::number;
  std::string unit;  // SI unless the key names another (mm, deg, dB)
  std::string doc;
  double low = 0, high = 0;  // number, integer: the closed range [low, high] ...
  bool low_open = false;     // ... or (low, high]
  std::vector<std::string> choices;
  // number, integer, boolean: the value as a double (exact for integers and booleans).
  double (*get)(const Config&) = nullptr;
  void (*set)(Config&, double) = nullptr;
  // choice: the value as its word.
  std::string (*get_choice)(const Config&) = nullptr;
  void (*set_choice)(Config&, const std::string&) = nullptr;
  double (*fallback)(const Config&) = nullptr;   // a default that depends on fields read before it
  double (*high_of)(const Config&) = nullptr;    // an upper bound that does
  bool (*written)(const Config&) = nullptr;      // to_json writes it only when this holds
  const InactiveRule<Config>* inactive = nullptr;

  // The section (parent path) and the name within it.
  std::string section() const {
    const auto dot = key.rfind('.');
    return dot == std::string::npos ? "" : key.substr(0, dot);
  }
  std::string name() const {
    const auto dot = key.rfind('.');
    return dot == std::string::npos ? key : key.substr(dot + 1);
  }
};

template <class Config>
class Schema {
 public:
  explicit Schema(std::vector<Field<Config>> fields) : fields_(std::move(fields)) {}
  const std::vector<Field<Config>>& fields() const { return fields_; }

  // Reads the fields directly under `section` from `group` (the JSON object at that path), in
  // table order; an absent field keeps the configuration's value (its default).
  void read(const JsonFields& group, const std::string& section, Config& c) const {
    for (const Field<Config>& f : fields_) {
      if (f.kind == FieldKind::custom || f.kind == FieldKind::section || f.section() != section) continue;
      const std::string name = f.name();
      const double fallback = f.fallback ? f.fallback(c) : (f.get ? f.get(c) : 0.0);
      const double high = f.high_of ? f.high_of(c) : f.high;
      switch (f.kind) {
        case FieldKind::number: f.set(c, group.number(name, fallback, f.low, high, f.low_open)); break;
        case FieldKind::integer:
          f.set(c, group.integer(name, static_cast<int>(fallback), static_cast<int>(f.low), static_cast<int>(high)));
          break;
        case FieldKind::boolean: f.set(c, group.boolean(name, fallback != 0)); break;
        case FieldKind::choice: f.set_choice(c, group.choice(name, f.get_choice(c), f.choices)); break;
        case FieldKind::custom:
        case FieldKind::section: break;
      }
    }
  }

  // Writes the fields directly under `section` into `out` (a JSON object), those whose `written`
  // holds.
  void write(const Config& c, const std::string& section, nlohmann::json& out) const {
    for (const Field<Config>& f : fields_) {
      if (f.kind == FieldKind::custom || f.kind == FieldKind::section || f.section() != section ||
          (f.written && !f.written(c)))
        continue;
      switch (f.kind) {
        case FieldKind::number: out[f.name()] = f.get(c); break;
        case FieldKind::integer: out[f.name()] = static_cast<int>(f.get(c)); break;
        case FieldKind::boolean: out[f.name()] = f.get(c) != 0; break;
        case FieldKind::choice: out[f.name()] = f.get_choice(c); break;
        case FieldKind::custom:
        case FieldKind::section: break;
      }
    }
  }

  // Why setting `key` (a dotted path, as in --set) cannot change an episode of `c`: the rule of
  // the first field or section that is `key` or holds it, when the rule applies; "" otherwise.
  std::string inactive(const Config& c, const std::string& key) const {
    for (const Field<Config>& f : fields_) {
      const bool covered = key == f.key || key.rfind(f.key + ".", 0) == 0;
      if (covered && f.inactive && f.inactive->applies(c)) return f.inactive->reason;
    }
    return "";
  }

  // The field reference as Markdown: one table row per field, its default read from `defaults`.
  std::string reference(const Config& defaults, const std::string& key_prefix = "") const {
    std::string out;
    for (const Field<Config>& f : fields_) {
      std::string kind, range, value;
      switch (f.kind) {
        case FieldKind::number: kind = "number"; break;
        case FieldKind::integer: kind = "integer"; break;
        case FieldKind::boolean: kind = "boolean"; break;
        case FieldKind::choice: kind = "choice"; break;
        case FieldKind::custom: kind = "see text"; break;
        case FieldKind::section: kind = "section"; break;
      }
      if (f.kind == FieldKind::number || f.kind == FieldKind::integer) {
        range = std::string(f.low_open ? "(" : "[") + format(f.low) + ", " +
                (f.high_of ? std::string("see text") : format(f.high)) + "]";
      } else if (f.kind == FieldKind::choice) {
        for (const std::string& choice : f.choices) range += (range.empty() ? "" : " \\| ") + choice;
      }
      if (f.kind == FieldKind::choice) value = f.get_choice(defaults);
      else if (f.kind == FieldKind::boolean) value = f.get(defaults) != 0 ? "true" : "false";
      else if (f.kind != FieldKind::custom && f.kind != FieldKind::section) value = format(f.fallback ? f.fallback(defaults) : f.get(defaults));
      std::string doc = f.doc;
      if (f.inactive) doc += " *No effect when " + std::string(f.inactive->reason) + ".*";
      out += "| `" + key_prefix + f.key + "` | " + kind + " | " + (value.empty() ? "" : "`" + value + "`") + " | " +
             range + " | " + f.unit + " | " + doc + " |\n";
    }
    return out;
  }

 private:
  static std::string format(double v) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return text;
  }

  std::vector<Field<Config>> fields_;
};

}  // namespace usvs::bench
