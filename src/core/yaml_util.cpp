#include "metrobot/core/yaml_util.hpp"

#include <cmath>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace metrobot {

YAML::Node parse_yaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
}

YAML::Node load_yaml_file(const std::string& path) { return parse_yaml(read_text_file(path), path); }

namespace {

bool same_mark(const YAML::Mark& a, const YAML::Mark& b) { return a.line == b.line && a.column == b.column; }

/// Depth-first search for the node starting at `mark`; fills `path`.
bool find_key(const YAML::Node& n, const YAML::Mark& mark, const std::string& prefix, std::string& path,
              YAML::Node* found) {
  if (!n.IsDefined()) return false;
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      const std::string p = prefix.empty() ? k : prefix + "." + k;
      if (same_mark(it->first.Mark(), mark) || same_mark(it->second.Mark(), mark)) {
        path = p;
        if (found) *found = it->second;
        return true;
      }
      if (find_key(it->second, mark, p, path, found)) return true;
    }
  } else if (n.IsSequence()) {
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string p = fmt::format("{}[{}]", prefix, i);
      if (same_mark(n[i].Mark(), mark)) {
        path = p;
        if (found) *found = n[i];
        return true;
      }
      if (find_key(n[i], mark, p, path, found)) return true;
    }
  }
  return false;
}

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) {
    std::string v = n.Scalar();
    if (v.size() > 40) v = v.substr(0, 40) + "...";
    return "the value '" + v + "'";
  }
  if (n.IsSequence()) return "a list";
  return "a mapping";
}

}  // namespace

std::string yaml_key_at(const YAML::Node& root, const YAML::Mark& mark) {
  std::string path;
  if (mark.is_null()) return path;
  find_key(root, mark, "", path, nullptr);
  return path;
}

void throw_yaml_input_error(const YAML::Node& root, const std::string& source, const YAML::Exception& e) {
  const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
  std::string key;
  YAML::Node at;
  if (!e.mark.is_null()) find_key(root, e.mark, "", key, &at);
  const std::string found = at.IsDefined() ? describe(at) : std::string();
  std::string what;
  if (dynamic_cast<const YAML::BadSubscript*>(&e)) {
    what = "expected a mapping (key: value lines)";
  } else if (dynamic_cast<const YAML::BadConversion*>(&e)) {
    what = at.IsDefined() && !at.IsScalar() ? "expected a single value" : "wrong type";
  } else if (dynamic_cast<const YAML::InvalidNode*>(&e)) {
    what = "missing or misplaced key";
    // yaml-cpp names the first invalid key in its message: `... key: "name"`
    const size_t q = e.msg.find('"');
    if (key.empty() && q != std::string::npos) key = e.msg.substr(q + 1, e.msg.rfind('"') - q - 1);
  } else {
    what = "unexpected YAML structure: " + e.msg;
  }
  if (!found.empty()) what += ", got " + found;
  throw InputError(source, line, key, what);
}

std::vector<Vec3> read_point_list_yaml(const std::string& path, const std::string& key) {
  YAML::Node root = load_yaml_file(path);
  if (!root.IsMap() || !root[key])
    throw InputError(path, 1, key, "missing key (expected '" + key + ":' with a list of [x, y, z])");
  YAML::Node list = root[key];
  if (!list.IsSequence() || list.size() == 0)
    throw InputError(path, list.Mark().line + 1, key, "expected a non-empty list of [x, y, z]");
  std::vector<Vec3> pts;
  for (size_t i = 0; i < list.size(); ++i) {
    const YAML::Node& p = list[i];
    const std::string field = fmt::format("{}[{}]", key, i);
    if (!p.IsSequence() || p.size() != 3)
      throw InputError(path, p.Mark().line + 1, field, "expected [x, y, z] in metres");
    Vec3 v;
    for (int j = 0; j < 3; ++j) {
      try {
        v[j] = p[j].as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(path, p[j].Mark().line + 1, field, "not a number", p[j].Scalar());
      }
      if (!std::isfinite(v[j])) throw InputError(path, p[j].Mark().line + 1, field, "not finite");
      if (std::abs(v[j]) > 10.0)
        throw InputError(path, p[j].Mark().line + 1, field, "larger than 10 m: units must be metres", p[j].Scalar());
    }
    pts.push_back(v);
  }
  return pts;
}

}  // namespace metrobot
