#pragma once
// The hardware a campaign runs on, from its configuration and its plan: the
// registry's driver (devices/registry.hpp) starting at the plan's home, and
// the device; with a true robot under the believed model, the simulated
// sensor measures where the true arm puts it.
#include <memory>
#include <string>

#include "metrobot/pipelines/campaign_run.hpp"

namespace metrobot::pipelines {

/// With a true robot (plan.true_robot_urdf): records in the plan the believed
/// model's stated error (model_error_of its URDF: its calibration.json, else
/// a nominal model's) at the mean distance of the waypoints from the base
/// (0.5 m without waypoints), once, for the survey. Without one: nothing.
void record_model_error(CampaignPlan& plan);

/// `urdf_text`: the believed robot's URDF (plan.robot_urdf names it; on
/// resume, the copy kept in campaign.json). With plan.true_robot_urdf set the
/// true arm is loaded (its text `true_urdf_text`, else the file) and placed
/// by the cell survey with the model error recorded in the plan, and the
/// device is given the arm's truth: InputError naming robot.true_urdf (in
/// `config_path`) when the device is not a simulated sensor on the arm.
Hardware make_campaign_hardware(const CampaignConfig& config, const CampaignPlan& plan, const std::string& urdf_text,
                                const std::string& config_path, std::unique_ptr<exec::MeasurementDevice> device,
                                const std::string& true_urdf_text);

}  // namespace metrobot::pipelines
