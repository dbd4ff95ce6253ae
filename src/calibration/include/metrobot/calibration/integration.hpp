#pragma once
// Integration of a calibration (seed, section 2): correction (a calibrated
// URDF) and compensation (joint commands that bring the calibrated robot to
// target tool poses).
#include <string>
#include <vector>

#include "metrobot/calibration/model.hpp"
#include "metrobot/robot/ik.hpp"

namespace metrobot::calib {

/// The input URDF with the chain's joint origins replaced by the calibrated
/// ones (joint offsets folded in); link and joint names, limits and every
/// other element unchanged. The first joint keeps its nominal origin: its
/// axis error lives in the calibrated base frame (see base_correction()).
std::string calibrated_urdf(const RobotModel& nominal, const CalibrationModel& model, const Eigen::VectorXd& values,
                            const std::string& note);

/// The input URDF with the origins of `chain`'s joints (movable ones, and the
/// fixed ones too when `fixed_joints`) replaced by the chain's; everything
/// else unchanged. calibrated_urdf() is this with the calibrated chain; the
/// simulation's true robot is written with it as well (simulation/true.urdf).
std::string urdf_with_chain_origins(const RobotModel& nominal, const KinematicChain& chain, const std::string& note,
                                    bool fixed_joints);

/// The calibrated chain (same as parsing calibrated_urdf()).
KinematicChain calibrated_chain(const CalibrationModel& model, const Eigen::VectorXd& values);

struct CompensationOptions {
  /// A compensated command may differ from its taught (seed) command by at
  /// most this much on any joint, rad. Calibration corrections are a few
  /// mrad; a change of IK branch (elbow up/down, wrist flip, shoulder) takes
  /// joint changes of order 1 rad. Beyond the bound the target is refused.
  double max_joint_change_rad = 0.1;
  IkOptions ik;  ///< tolerances; restarts and centering only for targets without a seed
  void validate() const;
};

struct CompensationResult {
  Eigen::VectorXd q;                                    ///< joint command
  bool ok = false;                                      ///< reached, within the joint limits and on the seed's branch
  double position_error_m = 0, rotation_error_rad = 0;  ///< FK(calibrated, q) vs target
  /// max_i |q_i - seed_i| (NaN without a seed).
  double max_joint_change_rad = 0;
  std::string reason;  ///< why ok is false (empty when ok)
};

/// Joint commands for target tool poses (T_base_tool, calibrated base frame).
/// With a seed (one per target: the taught or nominal command) the search
/// starts from it and stays on its IK branch: damped least squares on the
/// calibrated chain whose null-space term pulls towards the seed, so the
/// command changes as little as the correction needs (a few mrad on a
/// well-calibrated arm). The target is refused (ok = false, reason) when it
/// needs a joint change above options.max_joint_change_rad, or, on 6-joint
/// arms, a Jacobian determinant of the other sign than the seed's (the
/// solution lies on another branch, beyond a singularity). Without seeds:
/// multi-start IK (solve_ik), any branch.
std::vector<CompensationResult> compensate(const KinematicChain& calibrated, const std::vector<Iso3>& targets,
                                           const std::vector<Eigen::VectorXd>& seeds, Rng& rng,
                                           const CompensationOptions& options = {});

}  // namespace metrobot::calib
