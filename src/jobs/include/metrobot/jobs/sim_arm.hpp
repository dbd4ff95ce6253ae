#pragma once
// The simulated arm under a believed model: the robot that really moves
// (simulation truth, e.g. `calibrate simulate`'s true.urdf) placed in the
// cell, for the simulated devices that need to know where the sensor really
// is (the microphone of an acoustic campaign). Estimators never see it: the
// software records the believed forward kinematics.
#include <memory>
#include <string>

#include <Eigen/Core>

#include "metrobot/core/geometry.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::jobs {

/// The true robot placed where it stands: base B and flange offset E with
/// B FK_true(q) = FK_believed(q) E best over the workspace (alternating rigid
/// fits on flange points at random configurations). Neither constant is the
/// arm's kinematics: the base is where the cell registration puts the robot,
/// and a tool offset is absorbed by the tool's own calibration; what is left,
/// the configuration-dependent error, is what a kinematic calibration removes.
struct TrueArm {
  std::shared_ptr<const RobotModel> model;
  std::shared_ptr<const KinematicChain> chain;
  Iso3 T_world_truebase = Iso3::Identity();             ///< B
  Iso3 T_believedflange_trueflange = Iso3::Identity();  ///< E
  double fit_rms_m = 0;                                 ///< residual of the placement fit
  std::string urdf;                                     ///< the true robot's file
  /// Where the believed tool frame really is at joint state q (world = the
  /// believed base frame of the cell): B FK_true(q) E^-1.
  Iso3 tool_pose(const Eigen::VectorXd& q) const;
};

/// Loads `true_urdf` (a file or shipped name) for the chain of `believed`
/// ending at `tool_link` and places it. InputError naming `field` when the
/// file is bad or its joints are not the believed arm's.
std::shared_ptr<const TrueArm> load_true_arm(const KinematicChain& believed, const std::string& true_urdf,
                                             const std::string& tool_link, unsigned long seed,
                                             const std::string& field = "robot.true_urdf");

}  // namespace metrobot::jobs
