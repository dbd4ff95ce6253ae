#pragma once
// The campaign YAML read by the config archive (pipelines::CampaignConfig)
// into the plan stage's request (pipelines/campaign_plan.hpp).
#include <string>
#include <vector>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/pipelines/campaign_config.hpp"

namespace metrobot::jobs {

/// The sections, strictly (file:line:key), the id by default the file's stem; the reader knows the lines.
struct CampaignSections {
  pipelines::CampaignConfig config;
  config::YamlReader reader;
};
CampaignSections read_campaign_sections(const YAML::Node& root, const std::string& path);

/// Trajectory types: joints (`waypoints`), acoustic_mesh, the planning
/// module's; `plan_paths` false: every waypoint unplanned (file checks).
pipelines::PlanRequest read_plan_request(const std::string& config_path, bool plan_paths = true);
pipelines::CampaignPlan plan_campaign(const std::string& config_path, pipelines::PlanCheckpoint* checkpoint = nullptr);
pipelines::CampaignPlan read_campaign_plan_inputs(const std::string& config_path);

/// A file the campaign is made from ("campaign", "cell", "robot", "true_robot", "mesh").
struct CampaignInput {
  std::string role, path;
};
std::vector<CampaignInput> campaign_input_files(const std::string& config_path);

}  // namespace metrobot::jobs
