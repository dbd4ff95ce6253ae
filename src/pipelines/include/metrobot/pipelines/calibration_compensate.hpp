#pragma once
// Compensation as a stage: target poses (or nominal joint commands) in, joint
// commands of the calibrated robot out, each on its seed's IK branch or
// refused with a reason. The summary is what `calibrate compensate` writes
// (csv() and, beside it, to_json()) and prints.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/calibration/integration.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/geometry.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::pipelines {

/// The rows of a targets table.
struct CompensationTargets {
  bool pose_mode = false;              ///< x,y,z,qx,qy,qz,qw rows (else q1..qN nominal commands)
  std::vector<Iso3> targets;           ///< T_base_tool, calibrated base frame
  std::vector<Eigen::VectorXd> seeds;  ///< q1..qN of every row when the table has them (else empty)
  std::vector<int> lines;              ///< source line of every row
};

/// True when `t` holds pose targets; InputError (path, line 1, "header") when
/// it has neither the pose columns nor q1..q`dof`.
bool compensation_pose_mode(const CsvTable& t, const std::string& path, int dof);
/// Reads every row (InputError naming path, line and column for a missing or
/// NaN value, a joint outside the limits of `calibrated` or a non-unit
/// quaternion). In nominal-command mode the targets are FK(`nominal`, q).
CompensationTargets read_compensation_targets(const CsvTable& t, const std::string& path,
                                              const KinematicChain& calibrated, const KinematicChain* nominal);

struct CompensateSummary {
  struct Failure {
    int row = 0, line = 0;
    std::string reason;
  };
  // Set by the caller:
  std::string metrobot, calibration, targets_file;
  unsigned long seed = 1;
  // Set by compensate_targets():
  bool pose_mode = false;
  int dof = 0;
  double max_joint_change_rad = 0;
  std::vector<calib::CompensationResult> commands;
  int reached = 0;
  double worst_position_error_m = 0, worst_joint_change_rad = 0;
  std::vector<Failure> failed;

  int targets() const { return static_cast<int>(commands.size()); }
  /// q1..qN (NaN when refused), position_error_mm, rotation_error_mrad, max_joint_change_rad, ok.
  std::string csv() const;
  nlohmann::json to_json() const;
  /// The line `calibrate compensate` prints, before its "wrote" part.
  std::string brief_report() const;
};

CompensateSummary compensate_targets(const KinematicChain& calibrated, const CompensationTargets& targets,
                                     const calib::CompensationOptions& options, Rng& rng);

}  // namespace metrobot::pipelines
