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
        throw InputError(path, p[j].Mark().line + 1, field,
                         "larger than 10 m: units must be metres", p[j].Scalar());
    }
    pts.push_back(v);
  }
  return pts;
}

}  // namespace metrobot
