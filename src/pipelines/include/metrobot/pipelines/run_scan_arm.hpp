#pragma once
// The arm of a runner scan (`scan run`, the main job's scan): the believed
// model and, if given, the true robot under it, placed by a simulated cell
// survey (calibration/cell_survey.hpp); and the believed model's stated
// error that the pose-graph priors use.
#include <memory>
#include <string>

#include "metrobot/calibration/cell_survey.hpp"
#include "metrobot/pipelines/scan_stages.hpp"
#include "metrobot/pipelines/scan_summary.hpp"
#include "metrobot/planning/collision_world.hpp"

namespace metrobot::pipelines {

/// robot.model_error_m when set (>= 0); direct placement: 0 (no kinematics);
/// else model_error_of(believed_urdf) (calibration.json beside it, else a
/// nominal model's). The rotation is the translation over max(lever_m, 0.3 m).
calib::ModelError believed_model_error(const ScanRunConfig& cfg, const std::string& believed_urdf, double lever_m);
/// registration_priors() with the believed model's error.
RegistrationPriors registration_priors(const ScanRunConfig& cfg, const calib::ModelError& model, double he_t,
                                       double he_r);

/// The models, chains and collision world a ScanArm points into, and what
/// report.json says of them.
struct ScanRobot {
  std::unique_ptr<RobotModel> model, true_model;
  std::unique_ptr<KinematicChain> chain, true_chain;
  plan::Environment free_space;  ///< the scan has no cell: free space around the object
  std::unique_ptr<plan::CollisionWorld> world;
  ScanArm arm;
  ScanKinematics kin;
};
/// `believed`: robot.urdf's model (read from `believed_path`), its chain
/// ending at `tool_link`; `truth` (may be null): robot.true_urdf's (read from
/// `true_path`), surveyed with the seed cfg.seed * 7 + 3 and the robot noise
/// of `cfg`. InputError naming robot.true_urdf when its joints are not the
/// believed arm's.
std::unique_ptr<ScanRobot> make_scan_robot(const ScanRunConfig& cfg, RobotModel believed,
                                           const std::string& believed_path, const std::string& tool_link,
                                           std::unique_ptr<RobotModel> truth, const std::string& true_path,
                                           const calib::ModelError& model_error);

/// Into the summary: the world's hand-eye truth and start (X_true,
/// X_initial, initial_error), the hand-eye stage's transform, calibration and
/// std, its error against the truth and, with a true robot under the model,
/// both errors against E X_true (the estimate also absorbs the constant tool
/// error E: the truth the believed model can hold).
void add_hand_eye(ScanRunSummary& summary, const ScanWorld& world, const HandEyeStage& hand_eye, const ScanArm* arm);
/// Into the summary: the evaluation, its time and the believed model's error
/// at the views (in `kinematics`, when set).
void add_evaluation(ScanRunSummary& summary, const ScanEvaluation& evaluation);

}  // namespace metrobot::pipelines
