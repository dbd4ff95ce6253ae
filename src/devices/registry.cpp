#include "metrobot/devices/registry.hpp"

#include <array>
#include <utility>

#include "metrobot/core/error.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/devices/depth_camera_device.hpp"
#include "metrobot/devices/microphone_device.hpp"
#include "metrobot/devices/natnet_device.hpp"
#include "metrobot/devices/service_device.hpp"
#include "metrobot/devices/simulated_driver.hpp"
#include "metrobot/devices/simulated_file_device.hpp"
#include "metrobot/devices/sound_card_device.hpp"
#include "metrobot/devices/tracker_device.hpp"
#include "metrobot/devices/ur_driver.hpp"

namespace metrobot::dev {

using json = nlohmann::json;

namespace {

constexpr std::array<std::pair<DeviceType, const char*>, 7> kDevices = {{{DeviceType::Simulated, "simulated"},
                                                                         {DeviceType::Service, "service"},
                                                                         {DeviceType::Microphone, "microphone"},
                                                                         {DeviceType::DepthCamera, "depth_camera"},
                                                                         {DeviceType::SoundCard, "soundcard"},
                                                                         {DeviceType::NatNet, "natnet"},
                                                                         {DeviceType::Tracker, "tracker"}}};
constexpr std::array<std::pair<DriverType, const char*>, 2> kDrivers = {
    {{DriverType::Simulated, "simulated"}, {DriverType::Ur, "ur"}}};

template <class Table>
std::vector<std::string> names_of(const Table& t) {
  std::vector<std::string> out;
  for (const auto& [v, n] : t) out.push_back(n);
  return out;
}

template <class Table>
auto from_string(const Table& t, const std::string& name, const std::string& field, const char* what) {
  for (const auto& [v, n] : t)
    if (name == n) return v;
  const auto names = names_of(t);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InputError("", 0, field,
                   std::string("unknown ") + what + " type (registered: " + list + ")" + did_you_mean(name, names),
                   name);
}

SimulatedDeviceOptions simulated_device_options(const DeviceConfig& c) {
  SimulatedDeviceOptions o = SimulatedDeviceOptions::from_json(c.section, c.source);
  o.time_scale = c.time_scale;
  o.validate();
  return o;
}

MicrophoneDeviceOptions microphone_options(const DeviceConfig& c) {
  MicrophoneDeviceOptions o = MicrophoneDeviceOptions::from_json(c.section, c.source);
  o.time_scale = c.time_scale;
  return o;
}

TrackerDeviceOptions tracker_options(const DeviceConfig& c) {
  TrackerDeviceOptions o = TrackerDeviceOptions::from_json(c.section, c.source);
  o.time_scale = c.time_scale;
  return o;
}

DepthCameraDeviceOptions depth_camera_options(const DeviceConfig& c) {
  DepthCameraDeviceOptions o = DepthCameraDeviceOptions::from_json(c.section, c.source);
  o.time_scale = c.time_scale;
  o.bunny_path = c.bunny_path;
  return o;
}

SimulatedDriverOptions simulated_driver_options(const DriverConfig& c) {
  SimulatedDriverOptions o = SimulatedDriverOptions::from_json(c.section, c.source);
  o.validate();
  return o;
}

}  // namespace

const char* to_string(DeviceType t) {
  for (const auto& [v, n] : kDevices)
    if (v == t) return n;
  return "unknown";
}

const char* to_string(DriverType t) {
  for (const auto& [v, n] : kDrivers)
    if (v == t) return n;
  return "unknown";
}

std::vector<std::string> device_type_names() { return names_of(kDevices); }
std::vector<std::string> driver_type_names() { return names_of(kDrivers); }

DeviceType device_type_from_string(const std::string& name, const std::string& field) {
  return from_string(kDevices, name, field, "device");
}

DriverType driver_type_from_string(const std::string& name, const std::string& field) {
  return from_string(kDrivers, name, field, "driver");
}

void check_device_config(DeviceType type, const DeviceConfig& c) {
  switch (type) {
    case DeviceType::Simulated:
      (void)simulated_device_options(c);
      return;
    case DeviceType::Service:
      ServiceDeviceOptions::from_json(c.section, c.source).validate();
      return;
    case DeviceType::Microphone:
      (void)microphone_options(c);
      return;
    case DeviceType::DepthCamera:
      (void)depth_camera_options(c).camera_model();
      return;
    case DeviceType::SoundCard:  // the options only: the card is opened when the campaign starts
      (void)SoundCardDeviceOptions::from_json(c.section, c.source);
      return;
    case DeviceType::NatNet:  // the options and the layout file: the tracker is asked when the campaign starts
      (void)NatNetDeviceOptions::from_json(c.section, c.source);
      return;
    case DeviceType::Tracker:  // the options and the truth file
      (void)tracker_options(c);
      return;
  }
}

std::unique_ptr<exec::MeasurementDevice> make_device(DeviceType type, const DeviceConfig& c) {
  switch (type) {
    case DeviceType::Simulated:
      return std::make_unique<SimulatedFileDevice>(simulated_device_options(c));
    case DeviceType::Service:
      return make_service_device(ServiceDeviceOptions::from_json(c.section, c.source));
    case DeviceType::Microphone:
      return make_microphone_device(microphone_options(c));
    case DeviceType::DepthCamera:
      return make_depth_camera_device(depth_camera_options(c));
    case DeviceType::SoundCard:
      return make_sound_card_device(SoundCardDeviceOptions::from_json(c.section, c.source), c.source);
    case DeviceType::NatNet:  // connects: no tracker, or no such rigid body, is an InputError before anything moved
      try {
        return make_natnet_device(NatNetDeviceOptions::from_json(c.section, c.source));
      } catch (const InputError& e) {
        if (!e.file().empty()) throw;
        throw InputError(c.source, e.line(), e.field(), e.message(), e.value());
      }
    case DeviceType::Tracker:
      return make_tracker_device(tracker_options(c));
  }
  MB_DEMAND(false, "unhandled device type");
  return nullptr;
}

std::unique_ptr<exec::MeasurementDevice> make_device(const std::string& type, const DeviceConfig& c) {
  return make_device(device_type_from_string(type), c);
}

std::unique_ptr<exec::MeasurementDevice> make_ready_device(DeviceType type, const DeviceConfig& c) {
  auto device = make_device(type, c);
  std::string why;
  if (!device->check_ready(&why))
    throw InputError(c.source, 0, "device",
                     why + "; start the device (or set device.launch_command): nothing was moved or written");
  return device;
}

json device_record(DeviceType type, const DeviceConfig& c) {
  if (type == DeviceType::Simulated) return simulated_device_options(c).to_json();
  json j = c.section;
  j["type"] = to_string(type);
  return j;
}

json effective_device_config(DeviceType type, const DeviceConfig& c) {
  json j;
  switch (type) {
    case DeviceType::Simulated:
      j = simulated_device_options(c).config_json();
      break;
    case DeviceType::Service:
      j = ServiceDeviceOptions::from_json(c.section, c.source).to_json();
      break;
    case DeviceType::Microphone:
      j = microphone_options(c).to_json();
      break;
    case DeviceType::DepthCamera:
      j = depth_camera_options(c).to_json();
      break;
    case DeviceType::SoundCard:
      j = SoundCardDeviceOptions::from_json(c.section, c.source).to_json();
      break;
    case DeviceType::NatNet:
      j = NatNetDeviceOptions::from_json(c.section, c.source).to_json();
      break;
    case DeviceType::Tracker:
      j = tracker_options(c).to_json();
      break;
  }
  j["type"] = to_string(type);
  return j;
}

std::vector<DeviceFile> device_input_files(DeviceType type, const DeviceConfig& c) {
  if (type == DeviceType::NatNet)
    return {{"markers", NatNetDeviceOptions::from_json(c.section, c.source).markers_path}};
  if (type == DeviceType::Tracker) return {{"truth", tracker_options(c).truth_path}};
  if (type != DeviceType::DepthCamera) return {};
  const DepthCameraDeviceOptions o = depth_camera_options(c);
  if (o.object == "bunny") return {{"object", c.bunny_path}};
  const std::string name = o.object.substr(0, o.object.find(':'));
  for (const char* shape : {"box", "cylinder", "sphere", "composite"})
    if (name == shape) return {};  // made, not read
  return {{"object", o.object}};
}

void check_driver_config(DriverType type, const DriverConfig& c) {
  switch (type) {
    case DriverType::Simulated:
      (void)simulated_driver_options(c);
      return;
    case DriverType::Ur:
      (void)UrDriverOptions::from_json(c.section, c.source);
      return;
  }
}

std::unique_ptr<exec::RobotDriver> make_driver(DriverType type, const DriverConfig& c, const KinematicChain& chain) {
  switch (type) {
    case DriverType::Simulated: {
      if (c.q_start.size() != chain.dof())
        throw InputError(c.source, 0, "robot.home", "expected " + std::to_string(chain.dof()) + " joint values (rad)");
      return std::make_unique<SimulatedDriver>(chain, c.q_start, simulated_driver_options(c));
    }
    case DriverType::Ur:  // connects: an unreachable or wrong controller is an InputError before anything moved
      try {
        return std::make_unique<UrDriver>(chain, UrDriverOptions::from_json(c.section, c.source));
      } catch (const InputError& e) {
        if (!e.file().empty()) throw;
        throw InputError(c.source, e.line(), e.field(), e.message(), e.value());
      }
  }
  MB_DEMAND(false, "unhandled driver type");
  return nullptr;
}

std::unique_ptr<exec::RobotDriver> make_driver(const std::string& type, const DriverConfig& c,
                                               const KinematicChain& chain) {
  return make_driver(driver_type_from_string(type), c, chain);
}

json driver_record(DriverType type, const DriverConfig& c) {
  switch (type) {
    case DriverType::Simulated:
      return simulated_driver_options(c).to_json();
    case DriverType::Ur:
      return UrDriverOptions::from_json(c.section, c.source).to_json();
  }
  return json::object();
}

json effective_driver_config(DriverType type, const DriverConfig& c) {
  switch (type) {
    case DriverType::Simulated:
      return simulated_driver_options(c).to_json();
    case DriverType::Ur:
      return UrDriverOptions::from_json(c.section, c.source).to_json();
  }
  return json::object();
}

}  // namespace metrobot::dev
