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

/// The key path ("robot", "trajectory.waypoints[3]") of the node of `root`
/// that starts at `mark`, or "" when there is none.
std::string yaml_key_at(const YAML::Node& root, const YAML::Mark& mark);

/// Turns a yaml-cpp exception raised while walking `root` (a scalar where a
/// mapping is expected: BadSubscript; a list or mapping where a value is
/// expected: BadConversion; InvalidNode) into an InputError naming `source`,
/// the line and the key at the error's position, and what was found there.
[[noreturn]] void throw_yaml_input_error(const YAML::Node& root, const std::string& source, const YAML::Exception& e);

/// Runs `read()`, a reader walking `root`; any YAML::Exception escaping it
/// becomes an InputError (file:line:key, exit 2) instead of an internal error.
template <class F>
auto read_yaml_checked(const YAML::Node& root, const std::string& source, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const YAML::Exception& e) {
    throw_yaml_input_error(root, source, e);
  }
}

}  // namespace metrobot
