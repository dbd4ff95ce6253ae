#include "metrobot/pipelines/stage_times.hpp"

#include "metrobot/core/timing.hpp"

namespace metrobot::pipelines {

void StageTimes::add(const std::string& name, double seconds) {
  for (auto& [n, s] : entries_)
    if (n == name) {
      s += seconds;
      return;
    }
  entries_.emplace_back(name, seconds);
}

void StageTimes::add(const std::string& name, std::chrono::steady_clock::time_point t0) {
  add(name, seconds_since(t0));
}

double StageTimes::seconds(const std::string& name) const {
  for (const auto& [n, s] : entries_)
    if (n == name) return s;
  return 0.0;
}

double StageTimes::total_s() const {
  double t = 0;
  for (const auto& e : entries_) t += e.second;
  return t;
}

nlohmann::ordered_json StageTimes::to_json() const {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [n, s] : entries_) j[n + "_s"] = s;
  return j;
}

}  // namespace metrobot::pipelines
