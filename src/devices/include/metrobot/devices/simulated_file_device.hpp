#pragma once
// Simulated measurement device for campaigns: writes one small JSON data file
// per waypoint (pose, joints, a fake range reading), durably, and fails with a
// configured probability. Made by dev::make_device("simulated").
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

struct SimulatedDeviceOptions {
  double settle_time_s = 0.2;        ///< simulated settle time after the robot stops, >= 0
  double measure_time_s = 0.3;       ///< simulated time of one measurement, >= 0
  double failure_probability = 0.0;  ///< per attempt, [0, 1)
  double time_scale = 1.0;           ///< wall time / simulated time, > 0 (the campaign uses driver.time_scale)
  unsigned long seed = 1;
  void validate() const;  ///< InputError naming the field (device.*)
  /// The `device:` keys (settle_time_s, measure_time_s, failure_probability,
  /// seed; time_scale comes from the driver), once, for reading and writing
  /// (core/config_json.hpp; defined in simulated_file_device.cpp).
  template <class A>
  void serialize(A& a);
  static SimulatedDeviceOptions from_json(const nlohmann::json& section, const std::string& source);
  /// The keys serialize() declares, with "type": "simulated" (from_json reads them back).
  nlohmann::json config_json() const;
  /// The campaign's record: config_json() with "type": "simulated" and time_scale.
  nlohmann::json to_json() const;
};

/// Writes `wp_NNNNN.json` (campaign id, waypoint, attempt, pose, joints, a
/// fake reading) into request.data_dir atomically (write_file_atomic: temp
/// name in the same directory, write, fsync, rename, fsync directory) and
/// returns it with its SHA-256. Fails (without writing) with probability failure_probability.
class SimulatedFileDevice final : public exec::MeasurementDevice {
 public:
  explicit SimulatedFileDevice(SimulatedDeviceOptions options);
  std::string name() const override { return "simulated-file"; }
  double settle_time_s() const override { return opt_.settle_time_s * opt_.time_scale; }
  exec::MeasurementReply measure(const exec::MeasurementRequest& request) override;

  /// File name used for a waypoint: wp_00042.json.
  static std::string file_name(int waypoint_id);

 private:
  SimulatedDeviceOptions opt_;
  Rng rng_;
};

}  // namespace metrobot::dev
