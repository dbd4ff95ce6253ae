#pragma once
// The simulated arm under a believed model: how good the believed model says
// it is (ModelError), the cell survey a lab makes to place the robot in its
// cell (CellSurvey, the robot-world hand-eye AX = ZB with the believed FK),
// and the robot that really moves (TrueArm: simulation truth, e.g.
// `calibrate simulate`'s true.urdf), for the simulated devices that need to
// know where the sensor really is. Estimators never see the truth: the
// software records the believed forward kinematics.
#include <memory>
#include <string>

#include <Eigen/Core>

#include "metrobot/core/geometry.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::calib {

/// The arm's repeatability at the flange, per axis: the default robot noise
/// of the simulated arm (scan frames, hand-eye and survey poses alike).
inline constexpr double kRobotRepeatabilityTranslation_m = 1e-4;
inline constexpr double kRobotRepeatabilityRotation_rad = 5e-4;
/// Positional error assumed for a believed model without a calibration
/// (a nominal URDF): an uncalibrated arm's absolute accuracy is millimetres.
inline constexpr double kUncalibratedModelError_m = 5e-3;

/// The believed model's own error at the flange: translation RMS (m) and the
/// rotation that gives it at `lever_m` (the work's distance from the base).
struct ModelError {
  double translation_m = 0, rotation_rad = 0;
  std::string source;  ///< where the figure comes from (for the report)
};

/// The cell survey a lab makes before measuring: a tracker (fixed in the
/// cell) measures a marker body on the flange at a few configurations; the
/// robot reports its believed FK at each. The robot-world hand-eye problem
/// (eye-to-hand form: T_flange_base_i X C_i = Z with X = T_base_tracker,
/// Z = T_flange_marker, C_i = T_tracker_marker_i; the handeye module's
/// closed forms, then its ML refinement) gives where the believed base frame
/// sits in the cell. The simulation's truths (where the tracker and the true
/// base are, the marker on the true flange) only make the measurements.
/// What follows for the simulated arm: B = T_believedbase_truebase =
/// X T_tracker_truebase (how the true robot sits in the frame the user works
/// in, survey noise and the believed model's fit error included) and E =
/// T_believedflange_trueflange = Z T_trueflange_marker^-1 (the constant tool
/// part). The fit is checked: residuals beyond the noise model (tracker
/// noise, robot noise and the believed model's stated error) mean the
/// believed model is worse than stated: InputError naming `source`'s robot.urdf.
struct CellSurvey {
  Iso3 T_believed_truebase = Iso3::Identity();          ///< B
  Iso3 T_believedflange_trueflange = Iso3::Identity();  ///< E
  int configurations = 0;
  double sigma0 = 0;  ///< residuals / noise model
  double residual_translation_rms_m = 0, residual_rotation_rms_rad = 0;
  std::string brief;
};
inline constexpr double kTrackerNoise_m = 0.2e-3;  ///< per axis and marker (the calibration module's tracker)
inline constexpr int kSurveyConfigurations = 16;
CellSurvey survey_cell(const KinematicChain& believed, const KinematicChain& truth, const ModelError& model,
                       double robot_sigma_t, double robot_sigma_r, const std::string& source, Rng& rng);

/// The true robot, placed in the cell by survey_cell().
struct TrueArm {
  std::shared_ptr<const RobotModel> model;
  std::shared_ptr<const KinematicChain> chain;
  CellSurvey survey;
  std::string urdf;  ///< the true robot's file
  /// Where the believed tool frame really is at joint state q (world = the
  /// believed base frame of the cell): B FK_true(q) E^-1, so that a perfect
  /// model leaves only the survey's error.
  Iso3 tool_pose(const Eigen::VectorXd& q) const;
};

}  // namespace metrobot::calib
