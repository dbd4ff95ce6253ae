#pragma once
// Measurement device served by another process over loopback TCP
// (protocol v1, docs/PROTOCOL.md): a Python sound-card script, a camera
// program... Timeouts, retries and garbage replies are reported as
// MeasureStatus::Failed / Timeout, never thrown.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

struct ServiceDeviceOptions {
  std::string host = "127.0.0.1";           ///< loopback only
  int port = 0;                             ///< 0: read the port the launched device prints
  std::vector<std::string> launch_command;  ///< optional: program started (and stopped) by metrobot
  double connect_timeout_s = 5.0;
  double reply_timeout_s = 10.0;
  int retries = 2;  ///< extra attempts after a failed/timed-out request
  double retry_backoff_s = 0.5;
  double settle_time_s = 0.0;
  void validate() const;  ///< InputError naming the field
  /// The `device:` keys (as the fields above), once, for reading and writing
  /// (core/config_json.hpp; defined in service_options.cpp).
  template <class A>
  void serialize(A& a);
  /// From a YAML/JSON `device:` section (keys as the fields above; `type` or
  /// its synonym `kind` selects the device), validated.
  static ServiceDeviceOptions from_json(const nlohmann::json& j, const std::string& source);
  /// Every key serialize() declares, with "type": "service" (from_json reads it back).
  nlohmann::json to_json() const;
};

/// Creates the client (and launches the device program if configured).
std::unique_ptr<exec::MeasurementDevice> make_service_device(const ServiceDeviceOptions& options);

}  // namespace metrobot::dev
