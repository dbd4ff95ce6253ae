#pragma once
// The main job (`metrobot run`): the whole chain that exists so far on the
// embedded simulated default — calibrate the arm (select configurations,
// measure them with the simulated tracker, identify, verify), then scan and
// acoustics when available — and one HTML report.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/run_config.hpp"

namespace metrobot::jobs {

/// pipelines::RunConfig read from a YAML file.
struct RunConfig : pipelines::RunConfig {
  RunConfig() = default;
  RunConfig(const pipelines::RunConfig& c) : pipelines::RunConfig(c) {}
  /// Reads a YAML config (keys as in serialize()); unknown keys and bad values
  /// are InputErrors naming file, line and `section.key`.
  static RunConfig from_yaml(const std::string& path);
  /// The effective configuration: every key with its value.
  std::string to_yaml() const;
};

/// Runs everything into `output` (created), returns the summary printed by the CLI.
nlohmann::json run_main(const RunConfig& config, const std::string& output);

}  // namespace metrobot::jobs
