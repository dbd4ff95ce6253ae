#pragma once
// "Did you mean ...?" for mistyped names (robots, subcommands, flags, keys).
#include <string>
#include <vector>

namespace metrobot {

/// Edit distance: insertions, deletions, substitutions and swaps of two
/// adjacent letters (optimal string alignment; case-sensitive).
int edit_distance(const std::string& a, const std::string& b);

/// The candidates closest to `typed` (distance <= max(1, typed.size() / 3),
/// or `typed` a prefix of the candidate), best first; empty if none is close.
std::vector<std::string> closest_matches(const std::string& typed, const std::vector<std::string>& candidates);

/// " (did you mean 'x'?)" or " (did you mean 'x' or 'y'?)", or "" when nothing is close.
std::string did_you_mean(const std::string& typed, const std::vector<std::string>& candidates);

}  // namespace metrobot
