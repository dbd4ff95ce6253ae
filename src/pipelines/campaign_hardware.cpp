#include "metrobot/pipelines/campaign_hardware.hpp"

#include "metrobot/core/error.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/pipelines/calibration_sim_arm.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::pipelines {

void record_model_error(CampaignPlan& plan) {
  if (plan.true_robot_urdf.empty()) return;
  double lever = 0;
  for (const auto& w : plan.waypoints) lever += w.T_base_tool.translation().norm();
  const calib::ModelError me =
      model_error_of(plan.robot_urdf, plan.waypoints.empty() ? 0.5 : lever / plan.waypoints.size());
  plan.model_error_m = me.translation_m;
  plan.model_error_rad = me.rotation_rad;
  plan.model_error_source = me.source;
}

Hardware make_campaign_hardware(const CampaignConfig& cfg, const CampaignPlan& plan, const std::string& urdf_text,
                                const std::string& config_path, std::unique_ptr<exec::MeasurementDevice> device,
                                const std::string& true_urdf_text) {
  const RobotModel model = RobotModel::from_urdf_string(urdf_text, plan.robot_urdf);
  const KinematicChain chain = model.chain(plan.tool_link, "", "robot.tool_link");
  dev::DriverConfig driver = cfg.driver;
  driver.q_start = plan.home;
  Hardware h{dev::make_driver(cfg.driver_type, driver, chain), std::move(device)};
  if (plan.true_robot_urdf.empty()) return h;
  const calib::ModelError me{plan.model_error_m, plan.model_error_rad, plan.model_error_source};
  MB_DEMAND(me.translation_m >= 0, "true robot without a recorded model error");
  const auto arm =
      load_true_arm(chain, plan.true_robot_urdf, plan.tool_link, me, calib::kRobotRepeatabilityTranslation_m,
                    calib::kRobotRepeatabilityRotation_rad, cfg.seed, config_path, "robot.true_urdf", true_urdf_text);
  dev::ArmTruth truth;
  truth.true_mount = [arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm->tool_pose(q)); };
  truth.true_flange = [arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(forward_kinematics(*arm->chain, q)); };
  if (!dev::attach_arm_truth(*h.device, std::move(truth)))
    throw InputError(config_path, 0, "robot.true_urdf",
                     std::string("a simulation setting for the simulated sensors on the arm (device types "
                                 "microphone, depth_camera, tracker); this device is ") +
                         dev::to_string(cfg.device_type));
  return h;
}

}  // namespace metrobot::pipelines
