#pragma once
// YAML documents as yaml-cpp nodes, with parse errors turned into InputError
// (file, line). For modules that walk YAML themselves; yaml_util.hpp offers
// plain C++ values instead.
#include <string>

#include <yaml-cpp/yaml.h>

namespace metrobot {

/// Parses YAML text; `source` names it in messages.
YAML::Node parse_yaml(const std::string& text, const std::string& source);
/// Reads and parses a YAML file.
YAML::Node load_yaml_file(const std::string& path);

}  // namespace metrobot
