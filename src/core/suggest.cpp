#include "metrobot/core/suggest.hpp"

#include <algorithm>
#include <numeric>

namespace metrobot {

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  std::iota(prev.begin(), prev.end(), 0);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<std::string> closest_matches(const std::string& typed, const std::vector<std::string>& candidates) {
  const int limit = std::max<int>(1, static_cast<int>(typed.size()) / 3);
  std::vector<std::pair<int, std::string>> scored;
  for (const auto& c : candidates) {
    if (c == typed) continue;
    int d = edit_distance(typed, c);
    if (!typed.empty() && c.rfind(typed, 0) == 0) d = std::min(d, 1);  // a prefix: `selec` -> `select`
    if (d <= limit) scored.emplace_back(d, c);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (const auto& [d, c] : scored)
    if (d == scored.front().first) out.push_back(c);  // the equally best ones only
  return out;
}

std::string did_you_mean(const std::string& typed, const std::vector<std::string>& candidates) {
  const auto m = closest_matches(typed, candidates);
  if (m.empty()) return {};
  std::string s = " (did you mean '" + m[0] + "'";
  for (size_t i = 1; i < m.size() && i < 3; ++i) s += (i + 1 == m.size() || i == 2 ? " or '" : ", '") + m[i] + "'";
  return s + "?)";
}

}  // namespace metrobot
