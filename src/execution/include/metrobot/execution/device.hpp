#pragma once
// Measurement device interface, synchronised with motion by the campaign
// runner: move -> settle -> measure -> record. Implementations live in
// src/devices/ and are made by dev::make_device() (devices/registry.hpp).
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace metrobot::exec {

struct MeasurementRequest {
  std::string campaign_id;
  int waypoint_id = -1;
  Eigen::Isometry3d T_base_tool = Eigen::Isometry3d::Identity();  ///< pose reached (m, base frame)
  Eigen::VectorXd q;                                              ///< joint state reached (rad)
  std::string data_dir;  ///< absolute directory where the device writes its files
  int attempt = 1;       ///< 1 for the first try, 2.. for retries
};

/// Lost: the device stopped answering altogether (a tracker that sends no
/// frames, a sound card whose stream died): after its retries the runner
/// pauses the campaign with the reason and the waypoint stays pending, so
/// the arm does not visit every other waypoint for nothing.
enum class MeasureStatus { Ok, Failed, Timeout, Lost };
const char* to_string(MeasureStatus s);

struct DataFile {
  std::string path;    ///< relative to MeasurementRequest::data_dir
  std::string sha256;  ///< lowercase hex of the file content (filled by the device or the runner)
};

struct MeasurementReply {
  MeasureStatus status = MeasureStatus::Failed;
  std::vector<DataFile> files;  ///< complete, durable files (written to a temp name, fsynced, renamed)
  nlohmann::json metadata = nlohmann::json::object();
  std::string message;  ///< detail for non-Ok outcomes
};

class MeasurementDevice {
 public:
  virtual ~MeasurementDevice() = default;
  virtual std::string name() const = 0;
  /// Time to wait after the robot stops before measuring, s.
  virtual double settle_time_s() const { return 0.0; }
  /// Takes one measurement. Never throws for device-side problems: returns
  /// Failed, Timeout or Lost with a message.
  virtual MeasurementReply measure(const MeasurementRequest& request) = 0;
  /// Checked before the robot's first motion: false, with `why` naming the
  /// device and its address, when the device cannot measure at all (a service
  /// that is not listening). A campaign that would fail every waypoint must
  /// not move the robot to each of them first. Default: ready.
  virtual bool check_ready(std::string* why) {
    (void)why;
    return true;
  }
};

}  // namespace metrobot::exec
