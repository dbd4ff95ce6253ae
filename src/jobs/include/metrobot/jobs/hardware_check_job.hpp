#pragma once
// `metrobot hardware check CONFIG` (issue 13.4): the campaign YAML's driver
// and device (the file `campaign run` reads), each connected to and read by
// devices/hardware_check.hpp, one verdict each. Nothing moves, nothing is
// played and nothing is written.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/devices/hardware_check.hpp"

namespace metrobot::jobs {

struct HardwareCheckResult {
  std::string config_path;
  std::vector<dev::HardwareStatus> hardware;  ///< the driver, then the device
  /// Every entry ready.
  bool ready() const;
  /// exit_code::kOk when ready(), else exit_code::kNotReady.
  int exit_status() const;
  /// {"config", "ready", "exit_status", "hardware": [HardwareStatus::to_json(), ...]}.
  nlohmann::json to_json() const;
  /// A table (role, type, address or name, verdict) and one summary line.
  std::string brief_report() const;
};

/// Reads CONFIG as `campaign run` does (InputError file:line:key for a
/// section that does not parse, a robot that does not load) and checks the
/// driver with the robot's chain, then the device.
HardwareCheckResult hardware_check(const std::string& config_path, double rate_window_s = 0.5);

}  // namespace metrobot::jobs
