// ServiceDeviceOptions: validation and the `device:` config section.
#include <cmath>
#include <string>

#include <fmt/format.h>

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

double get_number(const nlohmann::json& v, const std::string& key, const std::string& source) {
  if (!v.is_number()) throw InputError(source, 0, "device." + key, "must be a number (seconds)", v.dump());
  return v.get<double>();
}

int get_int(const nlohmann::json& v, const std::string& key, const std::string& source) {
  if (v.is_number_integer()) return v.get<int>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 1e9) return static_cast<int>(d);
  }
  throw InputError(source, 0, "device." + key, "must be an integer", v.dump());
}

}  // namespace

void ServiceDeviceOptions::validate() const { validate_impl(*this, ""); }

ServiceDeviceOptions ServiceDeviceOptions::from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, 0, "device", "must be a mapping", j.dump());
  ServiceDeviceOptions o;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const nlohmann::json& v = it.value();
    if (key == "type" || key == "kind") {
      // Selector used by the campaign config (`type: service`); not ours to check further.
      continue;
    } else if (key == "host") {
      if (!v.is_string()) throw InputError(source, 0, "device.host", "must be a string", v.dump());
      o.host = v.get<std::string>();
    } else if (key == "port") {
      o.port = get_int(v, key, source);
    } else if (key == "launch_command") {
      if (!v.is_array())
        throw InputError(source, 0, "device.launch_command", "must be a list of strings (program and arguments)",
                         v.dump());
      o.launch_command.clear();
      for (const auto& a : v) {
        if (!a.is_string())
          throw InputError(source, 0, "device.launch_command", "every element must be a string", a.dump());
        o.launch_command.push_back(a.get<std::string>());
      }
    } else if (key == "connect_timeout_s") {
      o.connect_timeout_s = get_number(v, key, source);
    } else if (key == "reply_timeout_s") {
      o.reply_timeout_s = get_number(v, key, source);
    } else if (key == "retries") {
      o.retries = get_int(v, key, source);
    } else if (key == "retry_backoff_s") {
      o.retry_backoff_s = get_number(v, key, source);
    } else if (key == "settle_time_s") {
      o.settle_time_s = get_number(v, key, source);
    } else {
      throw InputError(source, 0, "device." + key,
                       "unknown key (known: host, port, launch_command, connect_timeout_s, reply_timeout_s, "
                       "retries, retry_backoff_s, settle_time_s)");
    }
  }
  validate_impl(o, source);
  return o;
}

}  // namespace metrobot::dev
