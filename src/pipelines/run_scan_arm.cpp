#include "metrobot/pipelines/run_scan_arm.hpp"

#include <algorithm>

#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/calibration_sim_arm.hpp"
#include "metrobot/pipelines/plan_summary.hpp"

namespace metrobot::pipelines {

calib::ModelError believed_model_error(const ScanRunConfig& cfg, const std::string& believed_urdf, double lever_m) {
  calib::ModelError m;
  const double lever = std::max(lever_m, 0.3);
  if (cfg.model_error_m >= 0) {
    m.translation_m = cfg.model_error_m;
    m.source = "robot.model_error_m";
  } else if (cfg.placement == ScanPlacement::Direct) {
    m.source = "direct placement (no kinematic model)";
  } else {
    m = model_error_of(believed_urdf, lever_m);
  }
  m.rotation_rad = m.translation_m / lever;
  return m;
}

RegistrationPriors registration_priors(const ScanRunConfig& cfg, const calib::ModelError& m, double he_t, double he_r) {
  return registration_priors(cfg, m.translation_m, m.rotation_rad, m.source, he_t, he_r);
}

void add_hand_eye(ScanRunSummary& s, const ScanWorld& world, const HandEyeStage& he, const ScanArm* arm) {
  s.X_true = world.X_true;
  s.X_initial = world.X_initial;
  s.initial_error = handeye::pose_error(world.X_initial, world.X_true);
  s.X_used = he.X_used;
  s.calibration = he.calibration;
  if (he.calibration) s.handeye_s = he.calibration->time_s;
  s.handeye_std_translation_m = he.std_translation_m;
  s.handeye_std_rotation_rad = he.std_rotation_rad;
  s.used_error = handeye::pose_error(he.X_used, world.X_true);
  if (arm && arm->truth) {
    s.has_model_equivalent = true;
    s.used_error_vs_model_equivalent = handeye::pose_error(he.X_used, arm->T_tool * world.X_true);
    s.initial_error_vs_model_equivalent = handeye::pose_error(world.X_initial, arm->T_tool * world.X_true);
  }
}

void add_evaluation(ScanRunSummary& s, const ScanEvaluation& ev) {
  s.evaluation = ev;
  s.evaluation_s = ev.time_s;
  if (!s.kinematics) return;
  s.kinematics->has_view_error = ev.has_view_error;
  s.kinematics->view_error_rms_m = ev.view_error_rms_m;
  s.kinematics->view_error_max_m = ev.view_error_max_m;
}

std::unique_ptr<ScanRobot> make_scan_robot(const ScanRunConfig& cfg, RobotModel believed,
                                           const std::string& believed_path, const std::string& tool_link,
                                           std::unique_ptr<RobotModel> truth, const std::string& true_path,
                                           const calib::ModelError& model_error) {
  auto r = std::make_unique<ScanRobot>();
  r->model = std::make_unique<RobotModel>(std::move(believed));
  r->chain = std::make_unique<KinematicChain>(r->model->chain(tool_link, "", "robot.urdf"));
  r->world = std::make_unique<plan::CollisionWorld>(*r->model, *r->chain, r->free_space);
  r->arm = {r->chain.get(),   nullptr,       r->world.get(),         Iso3::Identity(),
            Iso3::Identity(), believed_path, default_home(*r->chain)};
  r->kin.believed_urdf = believed_path;
  r->kin.tool_link = tool_link;
  r->kin.model_error_translation_m = model_error.translation_m;
  r->kin.model_error_rotation_rad = model_error.rotation_rad;
  r->kin.model_error_source = model_error.source;
  if (!truth) return r;
  r->true_model = std::move(truth);
  r->true_chain = std::make_unique<KinematicChain>(r->true_model->chain(tool_link, "", "robot.true_urdf"));
  if (r->true_chain->active_joint_names() != r->chain->active_joint_names())
    throw InputError(true_path, 0, "robot.true_urdf", "its joints differ from robot.urdf's (not the same arm)");
  Rng rng_base(cfg.seed * 7 + 3);
  const calib::CellSurvey s = calib::survey_cell(*r->chain, *r->true_chain, model_error, cfg.robot_sigma_translation_m,
                                                 cfg.robot_sigma_rotation_rad, cfg.source, rng_base);
  r->arm.truth = r->true_chain.get();
  r->arm.T_world_truebase = s.T_believed_truebase;
  r->arm.T_tool = s.T_believedflange_trueflange;
  auto& k = r->kin;
  k.true_urdf = true_path;
  k.T_believed_truebase = s.T_believed_truebase;
  k.T_believedflange_trueflange = s.T_believedflange_trueflange;
  k.configurations = s.configurations;
  k.tracker_noise_m = calib::kTrackerNoise_m;
  k.rms_residual_m = s.residual_translation_rms_m;
  k.rms_residual_rad = s.residual_rotation_rms_rad;
  k.sigma0 = s.sigma0;
  k.survey_brief = s.brief;
  return r;
}

}  // namespace metrobot::pipelines
