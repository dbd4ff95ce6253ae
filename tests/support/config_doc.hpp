#pragma once
// The documentation tests of the configuration readers: the rows
// `| \`key\` | meaning | default |` of one section of docs/CONFIG.md (the
// section starting at `heading`, up to the next `## `), key -> default as
// written; `prefix` is put before every key (a table that lists a section's
// keys without it).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

namespace testutil {

inline std::map<std::string, std::string> documented_rows(const std::string& heading, const std::string& prefix = "") {
  std::ifstream f(std::string(METROBOT_SOURCE_DIR) + "/docs/CONFIG.md");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string doc = ss.str();
  std::map<std::string, std::string> rows;
  const size_t a = doc.find(heading);
  EXPECT_NE(a, std::string::npos) << heading << " is not in docs/CONFIG.md";
  if (a == std::string::npos) return rows;
  const size_t b = doc.find("\n## ", a + 1);
  std::istringstream sec(doc.substr(a, b == std::string::npos ? std::string::npos : b - a));
  const std::regex row(R"(^\| `([a-z0-9_.]+)` \|.*\| ([^|]*) \|\s*$)");
  std::smatch m;
  for (std::string line; std::getline(sec, line);)
    if (std::regex_match(line, m, row)) rows[prefix + m[1].str()] = m[2];
  return rows;
}

}  // namespace testutil
