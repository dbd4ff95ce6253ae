#pragma once
// One description of a configuration's keys serves reading, writing and the
// documentation check (issue 11.6). A config struct declares its keys once:
//
//   template <class Archive>
//   void serialize(Archive& a) {
//     a("seed", seed, "seed of every random draw");
//     a.section("calibration", [&] {
//       a("robot", robot, "shipped robot name or URDF path");
//       a("tracker_noise_m", simulation.tracker_noise_m, "tracker noise per coordinate, m");
//     });
//   }
//
// and three archives walk it:
//  - YamlReader: strict. Every key present is read into its field (absent
//    keys keep the struct's default); a key the struct does not declare, a
//    value of the wrong type, a non-finite number or a section that is not a
//    mapping is an InputError naming the file, line and `section.key`.
//  - YamlWriter: the effective configuration, every key with its value,
//    numbers in their shortest round-tripping form (0.15, never
//    0.14999999999999999). Reading what it writes gives the same struct.
//  - KeyLister: every `section.key` with its documentation and default, for
//    docs/CONFIG.md and its test.
// Two more declarations:
//  - a.required("urdf", robot_urdf, doc): as a("urdf", ...), and an absent key
//    is an InputError "missing" naming the section's line;
//  - a.json_section("device", section, doc): a mapping kept as JSON for a
//    reader of its own (the devices' option readers), its keys' lines
//    remembered (YamlReader::line_of) so that reader's errors get a line;
//  - a.list("objects", items, doc): a list of mappings, each element a struct
//    with its own serialize() (fields `objects[0].name`; KeyLister lists
//    `objects[].name`). An absent list keeps `items`.
// Enumerations are read and written through `to_string(E)` and
// `E x_from_string(const std::string&, E*)`-style functions: a type E with
// `metrobot::config::EnumNames<E>` specialised (a list of {value, name}).
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"

namespace metrobot::config {

/// Specialise for an enum to read/write it by name:
///   template <> struct EnumNames<Loss> {
///     static constexpr std::pair<Loss, const char*> names[] = {{Loss::Huber, "huber"}, ...};
///   };
template <class E>
struct EnumNames;

template <class E, class = void>
struct has_enum_names : std::false_type {};
template <class E>
struct has_enum_names<E, std::void_t<decltype(EnumNames<E>::names)>> : std::true_type {};

/// "a, b or c" of an enum's names.
template <class E>
std::string enum_name_list() {
  std::string s;
  const auto& names = EnumNames<E>::names;
  const size_t n = std::size(names);
  for (size_t i = 0; i < n; ++i) s += (i == 0 ? "" : i + 1 == n ? " or " : ", ") + std::string(names[i].second);
  return s;
}
template <class E>
std::string enum_to_string(E e) {
  for (const auto& [v, name] : EnumNames<E>::names)
    if (v == e) return name;
  return "?";
}
/// The enum value named `s`, or an InputError(field) listing the names.
template <class E>
E enum_from_string(const std::string& s, const std::string& field) {
  for (const auto& [v, name] : EnumNames<E>::names)
    if (s == name) return v;
  throw InputError("", 0, field, "unknown value (expected " + enum_name_list<E>() + ")", s);
}

/// A YAML node's data as JSON: mappings, lists, and scalars as integers,
/// numbers, booleans or text (a quoted scalar stays text). The canonical form
/// of a YAML file's content (comments and formatting do not count) and the
/// JSON copy of a section that a JSON reader walks.
nlohmann::json yaml_to_json(const YAML::Node& node);

namespace detail {
template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};

std::string format_scalar(double x);
}  // namespace detail

/// A value as the writer prints it (shortest round-tripping numbers).
template <class T>
std::string format_value(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_floating_point_v<T>) {
    return detail::format_scalar(v);
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else if constexpr (std::is_enum_v<T>) {
    return enum_to_string(v);
  } else if constexpr (detail::is_vector<T>::value) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_value(v[i]);
    return s + "]";
  } else {
    return v;  // std::string
  }
}

/// Reads a YAML mapping strictly into a struct's declared keys.
class YamlReader {
 public:
  /// `root` is the document (null: everything keeps its default); `path`
  /// names it in errors.
  YamlReader(YAML::Node root, std::string path);

  template <class T>
  void operator()(const char* key, T& value, const char* /*doc*/ = "") {
    Frame& f = frames_.back();
    f.declared.insert(key);
    if (!f.node) return;
    const YAML::Node n = f.node[key];
    if (!n) return;
    lines_[qualified(key)] = n.Mark().line + 1;
    read_value(n, qualified(key), value);
  }

  /// A key that must be present (InputError "missing" naming the section's line).
  template <class T>
  void required(const char* key, T& value, const char* doc = "") {
    const Frame& f = frames_.back();
    if (!f.node || !f.node[key]) throw InputError(path_, f.line, qualified(key), "missing");
    (*this)(key, value, doc);
  }

  /// A mapping kept as JSON (config::yaml_to_json) for its own reader; an
  /// absent section leaves `value` as it is. Remembers its keys' lines.
  void json_section(const char* key, nlohmann::json& value, const char* doc = "");

  /// The line of `field` ("device.object", "execution.seed") if it was read,
  /// else 0.
  int line_of(const std::string& field) const {
    const auto it = lines_.find(field);
    return it == lines_.end() ? 0 : it->second;
  }

  /// A nested mapping; absent sections keep their defaults.
  template <class F>
  void section(const char* key, F&& body) {
    Frame& f = frames_.back();
    f.declared.insert(key);
    YAML::Node n;
    if (f.node && f.node[key]) {
      n = f.node[key];
      if (n.IsNull())
        n = YAML::Node();
      else if (!n.IsMap())
        throw InputError(path_, n.Mark().line + 1, qualified(key), "expected a mapping");
    }
    const int line = n ? n.Mark().line + 1 : frames_.back().line;
    if (n) lines_[qualified(key)] = line;
    frames_.push_back(Frame{n, qualified(key), {}, line});
    body();
    check_unknown(frames_.back());
    frames_.pop_back();
  }

  /// A list of mappings, each read strictly into a default T with
  /// T::serialize (fields `key[i].field`, lines remembered as `key[i]`).
  template <class T>
  void list(const char* key, std::vector<T>& items, const char* /*doc*/ = "") {
    Frame& f = frames_.back();
    f.declared.insert(key);
    if (!f.node || !f.node[key]) return;
    const YAML::Node n = f.node[key];
    const std::string field = qualified(key);
    if (!n.IsSequence()) throw InputError(path_, n.Mark().line + 1, field, "expected a list");
    lines_[field] = n.Mark().line + 1;
    std::vector<T> out;
    for (size_t i = 0; i < n.size(); ++i) {
      const YAML::Node e = n[i];
      const std::string item_field = field + "[" + std::to_string(i) + "]";
      if (!e.IsMap()) throw InputError(path_, e.Mark().line + 1, item_field, "expected a mapping");
      lines_[item_field] = e.Mark().line + 1;
      frames_.push_back(Frame{e, item_field, {}, e.Mark().line + 1});
      T item{};
      item.serialize(*this);
      check_unknown(frames_.back());
      frames_.pop_back();
      out.push_back(std::move(item));
    }
    items = std::move(out);
  }

  /// Refuses keys at the top level that no declaration named; call after
  /// serialize().
  void finish();

  const std::string& path() const { return path_; }

 private:
  struct Frame {
    YAML::Node node;     // null when absent
    std::string prefix;  // "calibration" ("" at the top)
    std::set<std::string> declared;
    int line = 1;  // of the section (absent: its parent's)
  };
  std::string qualified(const char* key) const;
  void check_unknown(const Frame& f) const;
  [[noreturn]] void wrong_type(const YAML::Node& n, const std::string& field, const char* expected) const;

  template <class T>
  void read_value(const YAML::Node& n, const std::string& field, T& out) const {
    if constexpr (std::is_enum_v<T>) {
      if (!n.IsScalar()) wrong_type(n, field, "name");
      try {
        out = enum_from_string<T>(n.Scalar(), field);
      } catch (const InputError& e) {
        throw InputError(path_, n.Mark().line + 1, field, e.message(), n.Scalar());
      }
    } else if constexpr (detail::is_vector<T>::value) {
      if (!n.IsSequence()) wrong_type(n, field, "list");
      T v;
      for (size_t i = 0; i < n.size(); ++i) {
        typename T::value_type x{};
        read_value(n[i], field + "[" + std::to_string(i) + "]", x);
        v.push_back(x);
      }
      out = std::move(v);
    } else {
      if (!n.IsScalar()) wrong_type(n, field, std::is_same_v<T, std::string> ? "text" : "number");
      try {
        out = n.as<T>();
      } catch (const YAML::Exception&) {
        wrong_type(n, field,
                   std::is_same_v<T, bool>       ? "true or false"
                   : std::is_integral_v<T>       ? "whole number"
                   : std::is_floating_point_v<T> ? "number"
                                                 : "text");
      }
      if constexpr (std::is_floating_point_v<T>) {
        if (!std::isfinite(out))
          throw InputError(path_, n.Mark().line + 1, field, "must be a finite number", n.Scalar());
      }
      if constexpr (std::is_unsigned_v<T> && !std::is_same_v<T, bool>) {
        if (!n.Scalar().empty() && n.Scalar()[0] == '-')
          throw InputError(path_, n.Mark().line + 1, field, "must not be negative", n.Scalar());
      }
    }
  }

  std::string path_;
  std::vector<Frame> frames_;
  std::map<std::string, int> lines_;
};

/// Writes every declared key with its value, as YAML.
class YamlWriter {
 public:
  YamlWriter();
  template <class T>
  void operator()(const char* key, const T& value, const char* /*doc*/ = "") {
    out_ << YAML::Key << key << YAML::Value;
    if constexpr (detail::is_vector<T>::value) {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& x : value) scalar(x);
      out_ << YAML::EndSeq;
    } else {
      scalar(value);
    }
  }
  template <class T>
  void required(const char* key, const T& value, const char* doc = "") {
    (*this)(key, value, doc);
  }
  /// Written as YAML (strings quoted, so that they read back as text); an
  /// empty section is left out.
  void json_section(const char* key, const nlohmann::json& value, const char* doc = "");
  template <class F>
  void section(const char* key, F&& body) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    body();
    out_ << YAML::EndMap;
  }
  template <class T>
  void list(const char* key, const std::vector<T>& items, const char* /*doc*/ = "") {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (const T& item : items) {
      out_ << YAML::BeginMap;
      const_cast<T&>(item).serialize(*this);  // the writer only reads the fields
      out_ << YAML::EndMap;
    }
    out_ << YAML::EndSeq;
  }
  /// The document (call once, after serialize()).
  std::string str();

 private:
  template <class T>
  void scalar(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      out_ << v;
    } else if constexpr (std::is_same_v<T, bool>) {
      out_ << v;
    } else {
      // Numbers and enum names as plain scalars in their shortest form.
      out_ << format_value(v);
    }
  }
  void json_value(const nlohmann::json& v);
  YAML::Emitter out_;
  bool closed_ = false;
};

/// Every declared `section.key`, its documentation and its value as the
/// writer prints it (the default, on a default-constructed struct).
struct KeyInfo {
  std::string key;  ///< "calibration.robot"
  std::string doc;
  std::string value;
};
class KeyLister {
 public:
  template <class T>
  void operator()(const char* key, const T& value, const char* doc = "") {
    keys_.push_back({qualified(key), doc, format_value(value)});
  }
  template <class T>
  void required(const char* key, const T& value, const char* doc = "") {
    keys_.push_back({qualified(key), doc, "(required)"});
    (void)value;
  }
  void json_section(const char* key, const nlohmann::json& /*value*/, const char* doc = "") {
    keys_.push_back({qualified(key), doc, "(section)"});
  }
  template <class F>
  void section(const char* key, F&& body) {
    prefix_.push_back(key);
    body();
    prefix_.pop_back();
  }
  /// The keys of one (default) element, as `key[].field`.
  template <class T>
  void list(const char* key, const std::vector<T>& /*items*/, const char* /*doc*/ = "") {
    prefix_.push_back(std::string(key) + "[]");
    T item{};
    item.serialize(*this);
    prefix_.pop_back();
  }
  const std::vector<KeyInfo>& keys() const { return keys_; }

 private:
  std::string qualified(const char* key) const;
  std::vector<std::string> prefix_;
  std::vector<KeyInfo> keys_;
};

/// Reads `C` from a YAML node with C::serialize (strict, see YamlReader).
template <class C>
C read_config(const YAML::Node& root, const std::string& path, C c = C{}) {
  if (root && !root.IsNull() && !root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  YamlReader r(root, path);
  c.serialize(r);
  r.finish();
  return c;
}
template <class C>
std::string write_config(const C& c) {
  YamlWriter w;
  const_cast<C&>(c).serialize(w);  // the writer only reads the fields
  return w.str();
}
template <class C>
std::vector<KeyInfo> list_keys(const C& c = C{}) {
  KeyLister l;
  const_cast<C&>(c).serialize(l);
  return l.keys();
}

}  // namespace metrobot::config
