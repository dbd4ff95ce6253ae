#pragma once
// Private to the planning module: the lines of the keys a config::YamlReader
// read, for the checks that run after it (core/config_archive.hpp).
#include <string>

#include "metrobot/core/config_archive.hpp"

namespace metrobot::plan::detail {

/// The line of `field` ("objects[2].size") if the reader saw it, else of the
/// nearest enclosing key it saw ("objects[2]", "objects"), else `fallback`.
inline int line_near(const config::YamlReader& r, std::string field, int fallback) {
  while (!field.empty()) {
    if (const int l = r.line_of(field)) return l;
    const size_t cut = field.find_last_of(".[");
    if (cut == std::string::npos) break;
    field.resize(cut);
  }
  return fallback;
}

}  // namespace metrobot::plan::detail
