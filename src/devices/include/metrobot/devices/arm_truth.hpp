#pragma once
// Simulation truth for simulated sensors carried by the arm: where the robot
// really puts the sensor's mount (the tool link) at joint state q, and where
// the robot reports it (its believed forward kinematics, with its noise).
// Estimators never see the truth: the simulated devices only use it to make
// their readings (see pipelines/calibration_sim_arm.hpp for the true arm of a campaign).
#include <functional>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

using JointPoseFn = std::function<Eigen::Isometry3d(const Eigen::VectorXd& q_rad)>;

struct ArmTruth {
  JointPoseFn true_mount;      ///< unset: the request's T_base_tool (the believed model is exact)
  JointPoseFn reported_mount;  ///< unset: the request's T_base_tool
  /// The true robot's own forward kinematics (its base frame, not the
  /// cell's): what a tracker whose pose is known relative to the true base
  /// sees (tracker_device.hpp). Unset: the request's T_base_tool.
  JointPoseFn true_flange;
};

/// Implemented by the simulated devices that need the arm's truth.
class UsesArmTruth {
 public:
  virtual ~UsesArmTruth() = default;
  virtual void set_arm_truth(ArmTruth truth) = 0;
};

/// Gives `device` the arm's truth; false (nothing done) when it is not a
/// simulated device that uses it.
inline bool attach_arm_truth(exec::MeasurementDevice& device, ArmTruth truth) {
  auto* d = dynamic_cast<UsesArmTruth*>(&device);
  if (d) d->set_arm_truth(std::move(truth));
  return d != nullptr;
}

}  // namespace metrobot::dev
