#pragma once
// The simulated arm of the scan and the acoustic campaign, from the user's
// files: the believed model's stated error (from its calibration.json) and
// the true robot placed by the cell survey (calibration/cell_survey.hpp).
#include <memory>
#include <string>

#include "metrobot/calibration/cell_survey.hpp"

namespace metrobot::jobs {

using calib::CellSurvey;
using calib::kRobotRepeatabilityRotation_rad;
using calib::kRobotRepeatabilityTranslation_m;
using calib::kSurveyConfigurations;
using calib::kTrackerNoise_m;
using calib::kUncalibratedModelError_m;
using calib::ModelError;
using calib::survey_cell;
using calib::TrueArm;

/// From calibration.json in the believed URDF's folder: validation.after.rms_mm
/// (it includes the tracker noise: conservative), else its calibration RMS;
/// else kUncalibratedModelError_m (a nominal URDF).
ModelError model_error_of(const std::string& believed_urdf, double lever_m);

/// Loads `true_urdf` (a file or shipped name; or, when `urdf_text` is given,
/// that text, e.g. the copy a campaign journal keeps) for the chain of
/// `believed` ending at `tool_link` and places it with a simulated cell survey
/// (robot noise `robot_sigma_*` per axis, seeded: the same inputs place it
/// identically). InputError naming `field` when the file is bad or its joints
/// are not the believed arm's.
std::shared_ptr<const TrueArm> load_true_arm(const KinematicChain& believed, const std::string& true_urdf,
                                             const std::string& tool_link, const ModelError& model_error,
                                             double robot_sigma_t, double robot_sigma_r, unsigned long seed,
                                             const std::string& source, const std::string& field = "robot.true_urdf",
                                             const std::string& urdf_text = "");

}  // namespace metrobot::jobs
