#include "metrobot/core/config_archive.hpp"

#include "metrobot/core/suggest.hpp"

namespace metrobot::config {

nlohmann::json yaml_to_json(const YAML::Node& n) {
  using nlohmann::json;
  if (n.IsMap()) {
    json j = json::object();
    for (auto it = n.begin(); it != n.end(); ++it) j[it->first.as<std::string>()] = yaml_to_json(it->second);
    return j;
  }
  if (n.IsSequence()) {
    json j = json::array();
    for (const auto& x : n) j.push_back(yaml_to_json(x));
    return j;
  }
  if (!n.IsScalar()) return nullptr;
  if (n.Tag() == "!") return n.Scalar();  // quoted string
  try {
    return n.as<long>();
  } catch (const YAML::Exception&) {
  }
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
  }
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
  }
  return n.Scalar();
}

namespace detail {
std::string format_scalar(double x) { return fmt::format("{}", x); }
}  // namespace detail

YamlReader::YamlReader(YAML::Node root, std::string path) : path_(std::move(path)) {
  if (root && root.IsNull()) root = YAML::Node();
  frames_.push_back(Frame{root, "", {}, 1});
}

void YamlReader::json_section(const char* key, nlohmann::json& value, const char* /*doc*/) {
  Frame& f = frames_.back();
  f.declared.insert(key);
  if (!f.node || !f.node[key]) return;
  const YAML::Node n = f.node[key];
  const std::string field = qualified(key);
  if (n.IsNull()) return;
  if (!n.IsMap()) throw InputError(path_, n.Mark().line + 1, field, "expected a mapping");
  lines_[field] = n.Mark().line + 1;
  for (auto it = n.begin(); it != n.end(); ++it)
    lines_[field + "." + it->first.as<std::string>()] = it->second.Mark().line + 1;
  value = yaml_to_json(n);
}

std::string YamlReader::qualified(const char* key) const {
  const std::string& p = frames_.back().prefix;
  return p.empty() ? std::string(key) : p + "." + key;
}

void YamlReader::check_unknown(const Frame& f) const {
  if (!f.node || !f.node.IsMap()) return;
  for (auto it = f.node.begin(); it != f.node.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (f.declared.count(k)) continue;
    const std::vector<std::string> known(f.declared.begin(), f.declared.end());
    throw InputError(path_, it->first.Mark().line + 1, f.prefix.empty() ? k : f.prefix + "." + k,
                     "unknown key" + did_you_mean(k, known));
  }
}

void YamlReader::finish() { check_unknown(frames_.front()); }

void YamlReader::wrong_type(const YAML::Node& n, const std::string& field, const char* expected) const {
  std::string found = n.IsScalar() ? n.Scalar() : n.IsSequence() ? "a list" : n.IsMap() ? "a mapping" : "nothing";
  throw InputError(path_, n.Mark().line + 1, field, std::string("wrong type (expected a ") + expected + ")", found);
}

YamlWriter::YamlWriter() { out_ << YAML::BeginMap; }

void YamlWriter::json_value(const nlohmann::json& v) {
  if (v.is_object()) {
    out_ << YAML::BeginMap;
    for (auto it = v.begin(); it != v.end(); ++it) {
      out_ << YAML::Key << it.key() << YAML::Value;
      json_value(*it);
    }
    out_ << YAML::EndMap;
  } else if (v.is_array()) {
    out_ << YAML::Flow << YAML::BeginSeq;
    for (const auto& x : v) json_value(x);
    out_ << YAML::EndSeq;
  } else if (v.is_string()) {
    out_ << YAML::DoubleQuoted << v.get<std::string>();
  } else if (v.is_boolean()) {
    out_ << v.get<bool>();
  } else if (v.is_number_float()) {
    std::string x = format_value(v.get<double>());  // stays a float when read back (-0.0, 1.0)
    if (x.find_first_of(".eEn") == std::string::npos) x += ".0";
    out_ << x;
  } else if (v.is_number()) {
    out_ << v.dump();
  } else {
    out_ << YAML::Null;
  }
}

void YamlWriter::json_section(const char* key, const nlohmann::json& value, const char* /*doc*/) {
  if (value.is_null() || (value.is_object() && value.empty())) return;
  out_ << YAML::Key << key << YAML::Value;
  json_value(value);
}

std::string YamlWriter::str() {
  if (!closed_) {
    out_ << YAML::EndMap;
    closed_ = true;
  }
  return std::string(out_.c_str()) + "\n";
}

std::string KeyLister::qualified(const char* key) const {
  std::string s;
  for (const auto& p : prefix_) s += p + ".";
  return s + key;
}

}  // namespace metrobot::config
