#pragma once
// YAML loading with messages that name file, line and key. yaml-cpp stays out
// of this header: callers get plain C++ values.
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"

namespace metrobot {

/// Reads `key:` as a list of [x, y, z] points (metres). InputError with
/// file:line and the key on malformed YAML, a missing key, a point that is
/// not three finite numbers, or an empty list.
std::vector<Vec3> read_point_list_yaml(const std::string& path, const std::string& key);

}  // namespace metrobot
