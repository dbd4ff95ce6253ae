#pragma once
// The one registry of measurement devices and robot drivers: every command
// that runs a campaign (`campaign run`, `scan run`, `acoustic campaign`,
// `metrobot run`) makes its hardware here, from the type named in its
// configuration and that section's keys (docs/CONFIG.md).
//
// Device types: simulated (SimulatedFileDevice), service (the loopback
// measurement-service client, docs/PROTOCOL.md), microphone (simulated,
// acoustics), depth_camera (simulated, scan). Driver types: simulated, ur
// (Universal Robots over RTDE, URScript and the dashboard: ur_driver.hpp).
// A new sensor or robot: one class in src/devices/ implementing
// exec::MeasurementDevice or exec::RobotDriver, an enum value with its name
// below, and a case in make_device() / make_driver().
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/execution/device.hpp"
#include "metrobot/execution/driver.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::dev {

enum class DeviceType { Simulated, Service, Microphone, DepthCamera, SoundCard, NatNet, Tracker };
enum class DriverType { Simulated, Ur };

const char* to_string(DeviceType t);
const char* to_string(DriverType t);
/// The registered names, in declaration order.
std::vector<std::string> device_type_names();
std::vector<std::string> driver_type_names();
/// InputError naming `field` (line 0), listing the registered types with a
/// did-you-mean, for a name that is not registered.
DeviceType device_type_from_string(const std::string& name, const std::string& field = "device.type");
DriverType driver_type_from_string(const std::string& name, const std::string& field = "driver.type");

/// A `device:` section: its keys (without `type`) as JSON, the file errors
/// name, and what the simulated devices take from elsewhere.
struct DeviceConfig {
  nlohmann::json section = nlohmann::json::object();
  std::string source;       ///< configuration file (error messages, relative paths)
  double time_scale = 1.0;  ///< the driver's: simulated settle/measure times run at the robot's pace
  std::string bunny_path;   ///< data/objects/bunny.ply (depth camera object spec "bunny")
};

/// Reads and checks the section as make_device() would, without creating
/// anything (no process launched, no file read but the depth camera's object
/// spec check): InputError naming device.<key> (line 0).
void check_device_config(DeviceType type, const DeviceConfig& config);
/// Creates the device (a service device may launch its program).
std::unique_ptr<exec::MeasurementDevice> make_device(DeviceType type, const DeviceConfig& config);
std::unique_ptr<exec::MeasurementDevice> make_device(const std::string& type, const DeviceConfig& config);
/// make_device(), then check_ready(): a device that is not reachable (a
/// service that is not listening) is an InputError naming "device" (line 0)
/// with the reason, before anything moved or was written.
std::unique_ptr<exec::MeasurementDevice> make_ready_device(DeviceType type, const DeviceConfig& config);
/// The section as recorded in a campaign's definition: the simulated device's
/// every option (with time_scale); the other types' section as given, with type.
nlohmann::json device_record(DeviceType type, const DeviceConfig& config);
/// The section as the type's reader understood it (the effective
/// configuration): every key the type accepts, with its value (defaults filled
/// in), and `type`. Reading it back gives the same options.
nlohmann::json effective_device_config(DeviceType type, const DeviceConfig& config);

/// A file a device reads (its content is part of the campaign's identity).
struct DeviceFile {
  std::string role;  ///< "object": the depth camera's object mesh (the shipped bunny or a mesh file)
  std::string path;
};
/// The files make_device() would read, found without reading them.
std::vector<DeviceFile> device_input_files(DeviceType type, const DeviceConfig& config);

/// A `driver:` section and the robot's start state.
struct DriverConfig {
  nlohmann::json section = nlohmann::json::object();
  std::string source;
  Eigen::VectorXd q_start;  ///< rad, chain.dof() values (the simulated robot starts there)
};
void check_driver_config(DriverType type, const DriverConfig& config);
std::unique_ptr<exec::RobotDriver> make_driver(DriverType type, const DriverConfig& config,
                                               const KinematicChain& chain);
std::unique_ptr<exec::RobotDriver> make_driver(const std::string& type, const DriverConfig& config,
                                               const KinematicChain& chain);
/// Every option of the driver as recorded in a campaign's definition (with type).
nlohmann::json driver_record(DriverType type, const DriverConfig& config);
/// As effective_device_config(), for a driver.
nlohmann::json effective_driver_config(DriverType type, const DriverConfig& config);

}  // namespace metrobot::dev
