#include "metrobot/core/suggest.hpp"

#include <algorithm>
#include <numeric>

namespace metrobot {

int edit_distance(const std::string& a, const std::string& b) {
  // Optimal string alignment: Levenshtein plus the swap of two adjacent
  // letters as one edit (the commonest typo: `cuont` for `count`).
  const size_t m = a.size(), n = b.size();
  std::vector<std::vector<int>> d(m + 1, std::vector<int>(n + 1));
  for (size_t i = 0; i <= m; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= n; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= m; ++i)
    for (size_t j = 1; j <= n; ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[m][n];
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
