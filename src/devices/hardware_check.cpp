// `metrobot hardware check` per driver and device type (hardware_check.hpp):
// connect, read, never move or play.
#include "metrobot/devices/hardware_check.hpp"
#include "metrobot/devices/natnet_device.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/devices/service_device.hpp"
#include "metrobot/devices/sound_card.hpp"
#include "metrobot/devices/sound_card_device.hpp"
#include "metrobot/devices/ur_driver.hpp"

namespace metrobot::dev {

using json = nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// The RTDE guide's values the check asks for.
constexpr int kRobotRunning = 7, kSafetyNormal = 1;
constexpr unsigned kRuntimeStopped = 1;
/// A stream delivering less than this fraction of the configured rate is not healthy.
constexpr double kMinRateFraction = 0.5;
/// The stream stopped: no package for this many periods (and at least kStallMinS).
constexpr double kStallPeriods = 10, kStallMinS = 0.05;
/// A sound card's stream must call back within this long after it started.
constexpr double kStreamAliveS = 1.0;

HardwareStatus status_of(const char* role, const char* type, std::string name) {
  HardwareStatus s;
  s.role = role;
  s.type = type;
  s.name = std::move(name);
  return s;
}

HardwareStatus simulated(const char* role, const char* type) {
  HardwareStatus s = status_of(role, type, "(simulated)");
  s.ready = true;
  s.verdict = "simulated: nothing to connect";
  return s;
}

/// "PROTECTIVE_STOP" -> "protective stop".
std::string spoken(const char* name) {
  std::string s = lower(name);
  for (char& c : s)
    if (c == '_') c = ' ';
  return s;
}

/// The controller family by its software's major version (3.x CB3, 5.x e-Series, 10.x PolyScope X).
std::string controller_family(const std::string& version) {
  const int major = std::atoi(version.c_str());
  return major == 3 ? "CB3" : major == 5 ? "e-Series" : major >= 10 ? "PolyScope X" : "UR";
}

json joints_json(const Eigen::Matrix<double, 6, 1>& q) {
  json a = json::array();
  for (int j = 0; j < 6; ++j) a.push_back(q[j]);
  return a;
}

/// The RTDE stream as the check saw it over its window.
struct RtdeRate {
  double rate_hz = 0;                   ///< packages per second between the first and the last arrival seen
  double mean_rate_hz = 0;              ///< packages over the whole window per its length
  long packages = 0;                    ///< received during the window
  double window_s = 0, last_age_s = 0;  ///< the window's length; how old the last package was at its end
  UrState last;                         ///< the state at the end
};

/// Polls the driver's state every millisecond for `window_s`.
RtdeRate measure_rtde(const UrDriver& driver, double window_s) {
  RtdeRate r;
  const Clock::time_point t0 = Clock::now();
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(window_s));
  const long n0 = driver.state().packages;
  long seen = n0, n_first = -1, n_last = -1;
  Clock::time_point t_first = t0, t_last = t0;
  while (Clock::now() < end) {
    const long n = driver.state().packages;
    if (n != seen) {
      const auto t = Clock::now();
      if (n_first < 0) {
        n_first = n;
        t_first = t;
      }
      n_last = seen = n;
      t_last = t;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const auto t1 = Clock::now();
  const auto secs = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
  r.last = driver.state();
  r.packages = r.last.packages - n0;
  r.window_s = secs(t1 - t0);
  r.mean_rate_hz = double(r.packages) / r.window_s;
  if (n_last - n_first >= 2) r.rate_hz = double(n_last - n_first) / secs(t_last - t_first);
  r.last_age_s = secs(t1 - (n_last < 0 ? t0 : t_last));
  return r;
}

/// What keeps a UR arm from running a campaign, "" when nothing does.
std::string ur_problems(const RtdeRate& rtde, double asked_hz) {
  const UrState& s = rtde.last;
  std::vector<std::string> why;
  if (s.safety_mode != kSafetyNormal)
    why.push_back(fmt::format("{} (safety mode {})", spoken(ur_safety_mode_name(s.safety_mode)), s.safety_mode));
  if (s.robot_mode != kRobotRunning)
    why.push_back(fmt::format("robot {} (robot mode {}): power the arm on and release its brakes on the teach pendant",
                              spoken(ur_robot_mode_name(s.robot_mode)), s.robot_mode));
  if (s.runtime_state != kRuntimeStopped)
    why.push_back(fmt::format("a program is {} on the controller (runtime state {})",
                              spoken(ur_runtime_state_name(s.runtime_state)), s.runtime_state));
  if (rtde.mean_rate_hz < kMinRateFraction * asked_hz)
    why.push_back(fmt::format("RTDE delivers {:.0f} Hz of the {:g} Hz asked", rtde.mean_rate_hz, asked_hz));
  if (rtde.last_age_s > std::max(kStallPeriods / asked_hz, kStallMinS))
    why.push_back(fmt::format("no RTDE package for the last {:.2f} s: the stream stopped", rtde.last_age_s));
  std::string out;
  for (const auto& w : why) out += (out.empty() ? "" : "; ") + w;
  return out;
}

HardwareStatus check_ur(const DriverConfig& c, const KinematicChain& chain, double window_s) {
  const UrDriverOptions o = UrDriverOptions::from_json(c.section, c.source);
  HardwareStatus st = status_of("driver", "ur", o.host);
  st.details = {{"host", o.host},
                {"rtde_port", o.rtde_port},
                {"script_port", o.script_port},
                {"dashboard_port", o.dashboard_port},
                {"rtde_frequency_hz", o.rtde_frequency_hz}};
  std::unique_ptr<UrDriver> driver;
  try {
    driver = std::make_unique<UrDriver>(chain, o);
  } catch (const InputError& e) {
    if (e.field() != "driver") throw;  // the configuration's (driver.type: not a 6-joint chain), not the peer's
    st.verdict = "not ready: " + e.message();
    st.details["error"] = e.message();
    return st;
  }
  const RtdeRate rtde = measure_rtde(*driver, window_s);
  const UrState& s = rtde.last;
  const std::string& version = driver->controller_version();
  st.details.update({{"controller_version", version},
                     {"controller", controller_family(version)},
                     {"rtde_protocol_version", driver->protocol_version()},
                     {"robot_mode", s.robot_mode},
                     {"robot_mode_name", ur_robot_mode_name(s.robot_mode)},
                     {"safety_mode", s.safety_mode},
                     {"safety_mode_name", ur_safety_mode_name(s.safety_mode)},
                     {"runtime_state", s.runtime_state},
                     {"runtime_state_name", ur_runtime_state_name(s.runtime_state)},
                     {"q_rad", joints_json(s.q)},
                     {"rtde_rate_hz", rtde.rate_hz},
                     {"rtde_mean_rate_hz", rtde.mean_rate_hz},
                     {"rtde_packages", rtde.packages},
                     {"rtde_last_package_age_s", rtde.last_age_s},
                     {"rate_window_s", rtde.window_s}});
  const std::string problems = ur_problems(rtde, o.rtde_frequency_hz);
  st.ready = problems.empty();
  st.verdict = st.ready ? fmt::format("ready: {} controller {}, robot {}, safety {}, RTDE {:.0f} Hz",
                                      controller_family(version), version, spoken(ur_robot_mode_name(s.robot_mode)),
                                      spoken(ur_safety_mode_name(s.safety_mode)), rtde.rate_hz)
                        : "not ready: " + problems;
  return st;
}

HardwareStatus check_service(const DeviceConfig& c) {
  const ServiceDeviceOptions o = ServiceDeviceOptions::from_json(c.section, c.source);
  HardwareStatus st =
      status_of("device", "service", o.port ? fmt::format("{}:{}", o.host, o.port) : o.host + ":(launched)");
  st.details = {{"host", o.host}, {"port", o.port}, {"launch_command", o.launch_command}};
  std::unique_ptr<exec::MeasurementDevice> device;
  std::string why;
  try {
    device = make_service_device(o);
  } catch (const InputError& e) {  // the launched program did not start or announce its port
    why = e.message();
  }
  if (device && device->check_ready(&why)) {
    st.ready = true;
    st.details.update({{"device_name", device->name()}, {"settle_time_s", device->settle_time_s()}});
    st.verdict = fmt::format("ready: '{}' answers, settle time {:g} s", device->name(), device->settle_time_s());
    return st;
  }
  st.details["error"] = why;
  st.verdict = "not ready: " + why;
  return st;
}

/// The devices PortAudio sees, or why it does not start.
json portaudio_devices(const std::string& jack_client_name) {
  try {
    return sound_card_devices(jack_client_name);
  } catch (const InputError& e) {
    return json::array({e.message()});
  }
}

HardwareStatus check_sound_card(const DeviceConfig& c) {
  const SoundCardOptions o = SoundCardDeviceOptions::from_json(c.section, c.source).card;
  HardwareStatus st =
      status_of("device", "soundcard", fmt::format("{} ({})", o.device.empty() ? "default" : o.device, o.host_api));
  st.details = {{"host_api", o.host_api},
                {"device", o.device},
                {"sample_rate_hz", o.sample_rate_hz},
                {"output_channel", o.output_channel},
                {"microphone_channel", o.microphone_channel},
                {"reference_channel", o.reference_channel}};
  std::unique_ptr<SoundCard> card;
  try {
    card = std::make_unique<SoundCard>(o, c.source);
  } catch (const InputError& e) {  // not there, lacks the channels or the rate, does not start
    st.details["error"] = e.message();
    st.details["portaudio_devices"] = portaudio_devices(o.jack_client_name);
    st.verdict = fmt::format("not ready: {}: {}", e.field(), e.message());
    return st;
  }
  const SoundCardInfo& info = card->info();
  st.name = fmt::format("{} ({})", info.device, info.host_api);
  st.details["card"] = info.to_json();
  st.details["portaudio_devices"] = portaudio_devices(o.jack_client_name);
  const long p0 = card->periods();
  const auto deadline = Clock::now() + std::chrono::duration<double>(kStreamAliveS);
  while (card->periods() <= p0 + 1 && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  st.details["periods"] = card->periods() - p0;
  st.ready = card->periods() > p0 + 1;
  st.verdict = st.ready
                   ? fmt::format("ready: {} ({}), {} in / {} out, {:g} Hz, latency in {:.1f} ms / out {:.1f} ms",
                                 info.device, info.host_api, info.max_input_channels, info.max_output_channels,
                                 o.sample_rate_hz, 1e3 * info.input_latency_s, 1e3 * info.output_latency_s)
                   : fmt::format("not ready: {} ({}): the stream opened but its callback did not run within {:g} s",
                                 info.device, info.host_api, kStreamAliveS);
  return st;
}

HardwareStatus check_natnet(const DeviceConfig& c) {
  const NatNetDeviceOptions o = NatNetDeviceOptions::from_json(c.section, c.source);
  HardwareStatus st =
      status_of("device", "natnet", fmt::format("{}:{}", o.tracker.server_address, o.tracker.command_port));
  std::unique_ptr<NatNetClient> client;
  try {
    client = std::make_unique<NatNetClient>(o.tracker);
  } catch (const InputError& e) {  // no reply, a refused version
    st.details["error"] = e.message();
    st.verdict = "not ready: " + e.message();
    return st;
  }
  const NatNetServerInfo& info = client->server_info();
  const NatNetModels models = client->models();
  json bodies = json::array();
  for (const auto& b : models.rigid_bodies)
    bodies.push_back({{"id", b.id}, {"name", b.name}, {"markers", b.markers.size()}});
  st.details = {{"application", info.application},
                {"application_version", info.application_version.text()},
                {"natnet_version", info.natnet_version.text()},
                {"rigid_bodies", bodies}};
  const long f0 = client->status().frames;
  std::this_thread::sleep_for(std::chrono::duration<double>(kStreamAliveS));
  const NatNetLinkStatus link = client->status();
  const double rate = double(link.frames - f0) / kStreamAliveS;
  st.details.update({{"frame_rate_hz", rate}, {"bad_packets", link.bad_packets}});
  std::vector<int> map;
  std::string field, why;
  if (link.frames == f0) {
    why = link.error.empty() ? fmt::format("{}: no frames in {:g} s", client->where(), kStreamAliveS) : link.error;
  } else if (o.rigid_body > 0 && !natnet_body_correspondence(models, o, client->where(), map, field, why)) {
    why = field + ": " + why;
  }
  st.ready = why.empty();
  st.verdict = st.ready ? fmt::format("ready: {} {}, NatNet {}, {:.0f} frames/s{}", info.application,
                                      info.application_version.text(), info.natnet_version.text(), rate,
                                      o.rigid_body > 0 ? fmt::format(", rigid body {} matches the layout", o.rigid_body)
                                                       : std::string())
                        : "not ready: " + why;
  return st;
}

}  // namespace

json HardwareStatus::to_json() const {
  return {{"role", role}, {"type", type}, {"name", name}, {"ready", ready}, {"verdict", verdict}, {"details", details}};
}

HardwareStatus check_driver_hardware(DriverType type, const DriverConfig& config, const KinematicChain& chain,
                                     double rate_window_s) {
  check_driver_config(type, config);
  switch (type) {
    case DriverType::Simulated:
      return simulated("driver", to_string(type));
    case DriverType::Ur:
      try {
        return check_ur(config, chain, rate_window_s);
      } catch (const InputError& e) {
        if (!e.file().empty()) throw;
        throw InputError(config.source, e.line(), e.field(), e.message(), e.value());
      }
  }
  MB_DEMAND(false, "unhandled driver type");
  return {};
}

HardwareStatus check_device_hardware(DeviceType type, const DeviceConfig& config) {
  check_device_config(type, config);
  switch (type) {
    case DeviceType::Simulated:
    case DeviceType::Microphone:
    case DeviceType::DepthCamera:
    case DeviceType::Tracker:
      return simulated("device", to_string(type));
    case DeviceType::Service:
      return check_service(config);
    case DeviceType::SoundCard:
      return check_sound_card(config);
    case DeviceType::NatNet:
      return check_natnet(config);
  }
  MB_DEMAND(false, "unhandled device type");
  return {};
}

}  // namespace metrobot::dev
