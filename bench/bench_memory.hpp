#pragma once
// Shared by the BEM benchmarks (bem_scale, bem_radiate): wall clock, the
// peak resident memory of the process (VmHWM) and its reset, an integer list
// flag.
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace benchutil {

inline double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Peak resident set size since the last reset_peak(), MB.
inline double peak_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

inline void reset_peak() { std::ofstream("/proc/self/clear_refs") << "5"; }

/// "12,32,64" -> {12, 32, 64}.
inline std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  for (const char* p = s; *p;) {
    out.push_back(std::atoi(p));
    while (*p && *p != ',') ++p;
    if (*p == ',') ++p;
  }
  return out;
}

}  // namespace benchutil
