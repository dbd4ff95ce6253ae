#pragma once
// What each stage of a pipeline cost in wall-clock time, in the order the
// stages ran (a report's "timings" table and summary.json's "timing").
#include <chrono>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace metrobot::pipelines {

class StageTimes {
 public:
  /// Runs `fn()` and records its wall-clock time under `name`; returns what
  /// `fn` returns. A stage that throws records nothing.
  template <class Fn>
  decltype(auto) time(const std::string& name, Fn&& fn) {
    const auto t0 = std::chrono::steady_clock::now();
    if constexpr (std::is_void_v<decltype(fn())>) {
      fn();
      add(name, t0);
    } else {
      decltype(auto) r = fn();
      add(name, t0);
      return r;
    }
  }
  /// Records `seconds` under `name` (a stage timed elsewhere, or one resumed
  /// from a previous run); a name recorded twice accumulates.
  void add(const std::string& name, double seconds);
  void add(const std::string& name, std::chrono::steady_clock::time_point t0);

  double seconds(const std::string& name) const;  ///< 0 when never recorded
  double total_s() const;
  const std::vector<std::pair<std::string, double>>& entries() const { return entries_; }
  /// {"<name>_s": seconds, ...} in the order recorded.
  nlohmann::ordered_json to_json() const;

 private:
  std::vector<std::pair<std::string, double>> entries_;
};

}  // namespace metrobot::pipelines
