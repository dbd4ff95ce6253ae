#include "metrobot/core/config_json.hpp"

#include <algorithm>
#include <cmath>

#include "metrobot/core/rotation.hpp"
#include "metrobot/core/suggest.hpp"

namespace metrobot::config {

using nlohmann::json;

namespace detail {

void json_wrong_type(const std::string& source, const std::string& field, const char* expected, const json& v) {
  throw InputError(source, 0, field, std::string("wrong type (expected ") + expected + ")", v.dump());
}

void read_json_value(const json& v, const std::string& source, const std::string& field, double& out) {
  if (!v.is_number()) json_wrong_type(source, field, "a number", v);
  out = v.get<double>();
  if (!std::isfinite(out)) throw InputError(source, 0, field, "must be finite", v.dump());
}

void read_json_value(const json& v, const std::string& source, const std::string& field, int& out) {
  if (v.is_number_integer()) {
    const long x = v.get<long>();
    if (x >= -1000000000L && x <= 1000000000L) {
      out = static_cast<int>(x);
      return;
    }
  } else if (v.is_number_float()) {  // 2.0: an integral value written as a float
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 1e9) {
      out = static_cast<int>(d);
      return;
    }
  }
  json_wrong_type(source, field, "an integer", v);
}

void read_json_value(const json& v, const std::string& source, const std::string& field, unsigned long& out) {
  if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long>() < 0))
    json_wrong_type(source, field, "a non-negative integer", v);
  out = v.get<unsigned long>();
}

void read_json_value(const json& v, const std::string& source, const std::string& field, bool& out) {
  if (!v.is_boolean()) json_wrong_type(source, field, "true or false", v);
  out = v.get<bool>();
}

void read_json_value(const json& v, const std::string& source, const std::string& field, std::string& out) {
  if (v.is_string())
    out = v.get<std::string>();
  else if (v.is_number())
    out = v.dump();
  else
    json_wrong_type(source, field, "a string", v);
}

}  // namespace detail

JsonReader::JsonReader(const json& section, std::string prefix, std::string source, std::string what,
                       std::vector<std::string> ignored)
    : source_(std::move(source)), what_(std::move(what)), ignored_(std::move(ignored)) {
  if (!section.is_object()) throw InputError(source_, 0, prefix, "expected a mapping", section.dump());
  ignored_.push_back("type");
  frames_.push_back(Frame{&section, std::move(prefix), {}});
}

const json* JsonReader::find(const char* key) {
  Frame& f = frames_.back();
  if (std::find(f.declared.begin(), f.declared.end(), key) == f.declared.end()) f.declared.push_back(key);
  const auto it = f.node->find(key);
  return it == f.node->end() ? nullptr : &*it;
}

void JsonReader::check_unknown(const Frame& f) const {
  for (auto it = f.node->begin(); it != f.node->end(); ++it) {
    const std::string& k = it.key();
    if (std::find(f.declared.begin(), f.declared.end(), k) != f.declared.end()) continue;
    const bool selector = &f == &frames_.front() && std::find(ignored_.begin(), ignored_.end(), k) != ignored_.end();
    if (selector) continue;
    // The message lists the keys of the options (not the selectors).
    std::vector<std::string> keys;
    for (const auto& d : f.declared)
      if (&f != &frames_.front() || std::find(ignored_.begin(), ignored_.end(), d) == ignored_.end()) keys.push_back(d);
    std::string list;
    for (const auto& d : keys) list += (list.empty() ? "" : ", ") + d;
    throw InputError(source_, 0, f.prefix + "." + k,
                     "unknown key for " + what_ + " (" + list + ")" + did_you_mean(k, keys));
  }
}

Iso3 transform_from_json(const nlohmann::json& j, const std::string& path, const std::string& field) {
  std::vector<std::vector<double>> rows;
  try {
    rows = j.get<std::vector<std::vector<double>>>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, 0, field, "expected a 4x4 matrix of numbers");
  }
  if (rows.size() != 4 || rows[0].size() != 4 || rows[1].size() != 4 || rows[2].size() != 4 || rows[3].size() != 4)
    throw InputError(path, 0, field, "expected a 4x4 matrix");
  for (const auto& r : rows)
    for (double x : r)
      if (!std::isfinite(x)) throw InputError(path, 0, field, "expected a 4x4 matrix of finite numbers");
  const Iso3 T = from_rows(rows);
  if (!is_rotation(T.linear())) throw InputError(path, 0, field, "the rotation block is not a rotation");
  return T;
}

}  // namespace metrobot::config
