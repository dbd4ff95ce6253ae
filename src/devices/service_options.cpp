// ServiceDeviceOptions: validation and the `device:` config section.
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "device_options.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/devices/service_device.hpp"

namespace metrobot::dev {
namespace {

void check_seconds(double v, const char* field, bool allow_zero, const std::string& source) {
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0))
    throw InputError(source, 0, std::string("device.") + field,
                     allow_zero ? "must be a finite number of seconds >= 0" : "must be a finite number of seconds > 0",
                     fmt::format("{}", v));
}

void validate_impl(const ServiceDeviceOptions& o, const std::string& source) {
  if (o.host != "127.0.0.1" && o.host != "::1" && o.host != "localhost")
    throw InputError(source, 0, "device.host",
                     "the measurement service is loopback only: use 127.0.0.1, ::1 or localhost", o.host);
  if (o.port < 0 || o.port > 65535)
    throw InputError(source, 0, "device.port", "must be between 0 and 65535", std::to_string(o.port));
  if (o.port == 0 && o.launch_command.empty())
    throw InputError(source, 0, "device.port", "port 0 (read the port the device prints) needs device.launch_command",
                     "0");
  if (!o.launch_command.empty() && o.launch_command.front().empty())
    throw InputError(source, 0, "device.launch_command", "the program name (first element) is empty");
  check_seconds(o.connect_timeout_s, "connect_timeout_s", false, source);
  check_seconds(o.reply_timeout_s, "reply_timeout_s", false, source);
  check_seconds(o.retry_backoff_s, "retry_backoff_s", true, source);
  check_seconds(o.settle_time_s, "settle_time_s", true, source);
  if (o.retries < 0 || o.retries > 100)
    throw InputError(source, 0, "device.retries", "must be between 0 and 100", std::to_string(o.retries));
}

}  // namespace

void ServiceDeviceOptions::validate() const { validate_impl(*this, ""); }

template <class A>
void ServiceDeviceOptions::serialize(A& a) {
  std::string type = "service";  // the registry's selector: read by it, written back
  a("type", type, "device or driver type (registry.hpp)");
  a("host", host, "loopback only: 127.0.0.1, ::1 or localhost");
  a("port", port, "TCP port; 0: read the port the launched device prints");
  a("launch_command", launch_command, "program and arguments started (and stopped) by metrobot");
  a("connect_timeout_s", connect_timeout_s, "s, > 0");
  a("reply_timeout_s", reply_timeout_s, "s, > 0");
  a("retries", retries, "extra attempts after a failed or timed-out request, 0 to 100");
  a("retry_backoff_s", retry_backoff_s, "s, >= 0");
  a("settle_time_s", settle_time_s, "s, >= 0");
}

ServiceDeviceOptions ServiceDeviceOptions::from_json(const nlohmann::json& j, const std::string& source) {
  // `kind`: the selector's synonym (`type: service`), not ours to check further.
  ServiceDeviceOptions o =
      detail::read_options<ServiceDeviceOptions>(j, "device", source, "the measurement service", {"kind"});
  validate_impl(o, source);
  return o;
}

nlohmann::json ServiceDeviceOptions::to_json() const {
  nlohmann::json j = config::write_json_config(*this);
  return j;
}

}  // namespace metrobot::dev
