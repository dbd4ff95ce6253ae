#pragma once
// `metrobot hardware check` (issue 13.4): connect to one configured driver or
// device, read what it reports (versions, modes, rates, the sound card's host
// API and latencies) and say in one line whether a campaign could start on it.
// Nothing moves and nothing is played:
//  - ur: the UrDriver is constructed (RTDE handshake and stream, the
//    dashboard's `is in remote control`, the script socket opened; no program
//    is sent), its controller version and RTDE state are read and the RTDE
//    package rate is measured over `rate_window_s`. Ready when the robot mode
//    is RUNNING (7), the safety mode NORMAL (1) (REDUCED slows every move
//    past its timeout), no program is running (runtime_state STOPPED), the
//    stream delivers at least half the configured rtde_frequency_hz and its
//    last package is no older than 10 periods (50 ms at least);
//  - service: the client is made (a configured launch_command is started and
//    stopped again) and asked check_ready(): the protocol's hello;
//  - soundcard: the card is opened as a campaign opens it (its full-duplex
//    stream runs silent) and its info() reported; ready when the stream's
//    callback runs;
//  - simulated driver, simulated / microphone / depth_camera devices: ready,
//    nothing to connect.
// A peer that cannot be reached, refuses or is in the wrong mode is not an
// exception: ready is false and the verdict says what it said. A section that
// does not parse is the registry's InputError (device.<key> / driver.<key>).
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/devices/registry.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::dev {

struct HardwareStatus {
  std::string role;  ///< "driver" or "device"
  std::string type;  ///< the registry's type name (to_string)
  std::string name;  ///< the address (host, host:port) or the device's name
  bool ready = false;
  std::string verdict;  ///< one line: "ready: ..." or "not ready: ..."
  nlohmann::json details = nlohmann::json::object();
  /// {"role", "type", "name", "ready", "verdict", "details"}.
  nlohmann::json to_json() const;
};

/// The driver of a `driver:` section (the UR driver needs the robot's chain
/// for its velocity limits; a chain that is not 6 joints is an InputError
/// naming driver.type).
HardwareStatus check_driver_hardware(DriverType type, const DriverConfig& config, const KinematicChain& chain,
                                     double rate_window_s = 0.5);
/// The device of a `device:` section.
HardwareStatus check_device_hardware(DeviceType type, const DeviceConfig& config);

}  // namespace metrobot::dev
