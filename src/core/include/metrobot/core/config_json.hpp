#pragma once
// The config archive (core/config_archive.hpp) for sections given as JSON:
// the devices' and drivers' option sections (`device:`, `driver:`), which the
// campaign, scan and run readers hand over as JSON (config::yaml_to_json).
// The same `serialize(A&)` that config::KeyLister lists is walked by
//  - JsonReader: strict. Every declared key present is read into its field
//    (absent keys keep the struct's default); a key the struct does not
//    declare is an InputError "unknown key for <what> (<the declared keys>)"
//    with a did-you-mean, naming `<prefix>.<key>` (e.g. device.setle_time_s);
//    a wrong type or a non-finite number is an InputError naming the key path.
//    The line is 0: the YAML reader that made the JSON knows the lines
//    (YamlReader::line_of) and adds them.
//  - JsonWriter: every declared key with its value, as JSON (reading what it
//    writes gives the same struct).
// pose6() declares a transform key `[x, y, z, roll, pitch, yaw]` in either
// archive family (YAML or JSON).
// Value types: double (finite number), int (an integer, or a number with an
// integral value), unsigned long (a non-negative integer), bool, std::string
// (text; a number is taken as its text: `frequencies: 1000`), enums with
// config::EnumNames, and std::vector of those.
#include <cmath>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/geometry.hpp"

namespace metrobot::config {

namespace detail {
/// InputError(source, 0, field, "wrong type (expected <expected>)", v.dump()).
[[noreturn]] void json_wrong_type(const std::string& source, const std::string& field, const char* expected,
                                  const nlohmann::json& v);
void read_json_value(const nlohmann::json& v, const std::string& source, const std::string& field, double& out);
void read_json_value(const nlohmann::json& v, const std::string& source, const std::string& field, int& out);
void read_json_value(const nlohmann::json& v, const std::string& source, const std::string& field, unsigned long& out);
void read_json_value(const nlohmann::json& v, const std::string& source, const std::string& field, bool& out);
void read_json_value(const nlohmann::json& v, const std::string& source, const std::string& field, std::string& out);
}  // namespace detail

/// Reads a JSON object strictly into a struct's declared keys.
class JsonReader {
 public:
  /// `section` must be an object (else an InputError naming `prefix`);
  /// `prefix` ("device") starts every field name, `source` is the file errors
  /// name and `what` ("the simulated device") the unknown-key message. "type"
  /// (the registry's selector) is always accepted; `ignored` adds more such
  /// keys. The message's list of keys leaves the selectors out.
  JsonReader(const nlohmann::json& section, std::string prefix, std::string source, std::string what,
             std::vector<std::string> ignored = {});

  template <class T>
  void operator()(const char* key, T& value, const char* /*doc*/ = "") {
    const nlohmann::json* v = find(key);
    if (v) read_value(*v, field(key), value);
  }
  /// A key that must be present (InputError "missing" naming `prefix.key`).
  template <class T>
  void required(const char* key, T& value, const char* doc = "") {
    if (!frames_.back().node->contains(key)) throw InputError(source_, 0, field(key), "missing");
    (*this)(key, value, doc);
  }
  /// A nested object (`prefix.key.field`); absent: defaults.
  template <class F>
  void section(const char* key, F&& body) {
    const nlohmann::json* v = find(key);
    if (!v || v->is_null()) {
      static const nlohmann::json empty = nlohmann::json::object();
      v = &empty;
    } else if (!v->is_object()) {
      throw InputError(source_, 0, field(key), "expected a mapping", v->dump());
    }
    frames_.push_back(Frame{v, field(key), {}});
    body();
    check_unknown(frames_.back());
    frames_.pop_back();
  }
  /// A value kept as JSON for a reader of its own.
  void json_section(const char* key, nlohmann::json& value, const char* /*doc*/ = "") {
    if (const nlohmann::json* v = find(key)) value = *v;
  }
  /// Refuses keys of the top level that no declaration named; call after serialize().
  void finish() const { check_unknown(frames_.front()); }

  /// `prefix.key` of the current section.
  std::string field(const std::string& key) const { return frames_.back().prefix + "." + key; }
  const std::string& source() const { return source_; }

 private:
  struct Frame {
    const nlohmann::json* node;
    std::string prefix;
    std::vector<std::string> declared;  // in declaration order (the message lists them so)
  };
  const nlohmann::json* find(const char* key);
  void check_unknown(const Frame& f) const;

  template <class T>
  void read_value(const nlohmann::json& v, const std::string& field, T& out) const {
    if constexpr (std::is_enum_v<T>) {
      if (!v.is_string()) detail::json_wrong_type(source_, field, "name", v);
      try {
        out = enum_from_string<T>(v.get<std::string>(), field);
      } catch (const InputError& e) {
        throw InputError(source_, 0, field, e.message(), e.value());
      }
    } else if constexpr (config::detail::is_vector<T>::value) {
      if (!v.is_array()) detail::json_wrong_type(source_, field, "list", v);
      T list;
      for (size_t i = 0; i < v.size(); ++i) {
        typename T::value_type x{};
        read_value(v[i], field + "[" + std::to_string(i) + "]", x);
        list.push_back(x);
      }
      out = std::move(list);
    } else {
      detail::read_json_value(v, source_, field, out);
    }
  }

  std::string source_, what_;
  std::vector<std::string> ignored_;
  std::vector<Frame> frames_;
};

/// Writes every declared key with its value, as a JSON object.
class JsonWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value, const char* /*doc*/ = "") {
    (*frames_.back())[key] = to_json_value(value);
  }
  template <class T>
  void required(const char* key, const T& value, const char* doc = "") {
    (*this)(key, value, doc);
  }
  template <class F>
  void section(const char* key, F&& body) {
    nlohmann::json& sub = (*frames_.back())[key] = nlohmann::json::object();
    frames_.push_back(&sub);
    body();
    frames_.pop_back();
  }
  void json_section(const char* key, const nlohmann::json& value, const char* /*doc*/ = "") {
    if (!value.is_null()) (*frames_.back())[key] = value;
  }
  /// The object written (call after serialize()).
  const nlohmann::json& json() const { return root_; }

 private:
  template <class T>
  static nlohmann::json to_json_value(const T& v) {
    if constexpr (std::is_enum_v<T>) {
      return enum_to_string(v);
    } else if constexpr (config::detail::is_vector<T>::value) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& x : v) a.push_back(to_json_value(x));
      return a;
    } else {
      return v;
    }
  }
  nlohmann::json root_ = nlohmann::json::object();
  std::vector<nlohmann::json*> frames_{&root_};
};

/// Reads `C` from a JSON section with C::serialize (strict, see JsonReader).
template <class C>
C read_json_config(const nlohmann::json& section, const std::string& prefix, const std::string& source,
                   const std::string& what, C c = C{}, std::vector<std::string> ignored = {}) {
  JsonReader r(section, prefix, source, what, std::move(ignored));
  c.serialize(r);
  r.finish();
  return c;
}
/// Every declared key of `c` as a JSON object.
template <class C>
nlohmann::json write_json_config(const C& c) {
  JsonWriter w;
  const_cast<C&>(c).serialize(w);  // the writer only reads the fields
  return w.json();
}

/// A transform key `[x, y, z, roll, pitch, yaw]` (m, rad; URDF RPY) in any
/// archive: written from the transform's RPY; read (when given) into the
/// transform; InputError naming the key (as the archive qualifies it; `field`
/// for a list of another length, line 0) unless it is six finite numbers.
template <class A>
void pose6(A& a, const char* key, const std::string& field, Iso3& T, const char* doc = "") {
  const Vec3 t = T.translation(), rpy = matrix_to_rpy(T.linear());
  std::vector<double> before = {t.x(), t.y(), t.z(), rpy.x(), rpy.y(), rpy.z()};
  for (double& x : before) x += 0.0;  // -0 (an RPY of the identity) is written 0
  std::vector<double> v = before;
  const char* shape = "expected [x, y, z, roll, pitch, yaw] (m, rad)";
  try {
    a(key, v, doc);
  } catch (const InputError& e) {  // an element's error names the key ("pose[3]" -> "pose"), as read
    std::string f = e.field();
    if (!f.empty() && f.back() == ']') f.resize(f.rfind('['));
    const bool finite = e.message().find("finite") != std::string::npos;
    throw InputError(e.file(), e.line(), f, finite ? "must be finite" : shape, e.value());
  }
  if (v == before) return;
  if (v.size() != 6) throw InputError("", 0, field, shape, format_value(v));
  T = make_transform(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]));
}

/// A rigid transform stored as a 4x4 row-major matrix of numbers (geometry's
/// to_rows), e.g. a results file's T_flange_camera: InputError naming `path`
/// and `field` when it is not 4 x 4 numbers or its rotation block is not a
/// rotation.
Iso3 transform_from_json(const nlohmann::json& rows, const std::string& path, const std::string& field);

}  // namespace metrobot::config
