#pragma once
// The simulated arm of the scan and the acoustic campaign: the believed
// model's stated error (from the calibration.json `calibrate identify` wrote
// beside it) and the true robot placed by the cell survey
// (calibration/cell_survey.hpp).
#include <memory>
#include <string>

#include "metrobot/calibration/cell_survey.hpp"

namespace metrobot::pipelines {

/// From calibration.json in the believed URDF's folder: validation.after.rms_mm
/// (it includes the tracker noise: conservative), else its calibration RMS;
/// else calib::kUncalibratedModelError_m (a nominal URDF). The rotation is
/// the translation over the lever max(lever_m, 0.3 m). InputError naming the
/// file when it is not valid JSON.
calib::ModelError model_error_of(const std::string& believed_urdf, double lever_m);

/// Loads the URDF file `true_urdf` (or, when `urdf_text` is given, that text,
/// e.g. the copy a campaign journal keeps, `true_urdf` naming it) for the
/// chain of `believed` ending at `tool_link` and places it with a simulated
/// cell survey (robot noise `robot_sigma_*` per axis, seeded: the same inputs
/// place it identically). InputError naming `field` when the file is bad or
/// its joints are not the believed arm's.
std::shared_ptr<const calib::TrueArm> load_true_arm(const KinematicChain& believed, const std::string& true_urdf,
                                                    const std::string& tool_link, const calib::ModelError& model_error,
                                                    double robot_sigma_t, double robot_sigma_r, unsigned long seed,
                                                    const std::string& source,
                                                    const std::string& field = "robot.true_urdf",
                                                    const std::string& urdf_text = "");

}  // namespace metrobot::pipelines
