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

struct CompensationResult {
  Eigen::VectorXd q;                 ///< joint command
  bool ok = false;                   ///< reached within tolerance and joint limits
  double position_error_m = 0, rotation_error_rad = 0;  ///< FK(calibrated, q) vs target
};

/// Joint commands for target tool poses (T_base_tool, calibrated base frame).
/// `seeds` (optional, one per target) start the search; otherwise multi-start.
std::vector<CompensationResult> compensate(const KinematicChain& calibrated, const std::vector<Iso3>& targets,
                                           const std::vector<Eigen::VectorXd>& seeds, Rng& rng,
                                           const IkOptions& options = {});

}  // namespace metrobot::calib
