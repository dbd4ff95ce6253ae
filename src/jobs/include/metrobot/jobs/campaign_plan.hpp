#pragma once
// From a campaign YAML to planned waypoints: robot, cell and trajectory
// sections (planning). The execution sections are read by campaign_jobs.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace metrobot::jobs {

struct PlannedWaypoint {
  int id = 0;
  bool reachable = false;
  std::string reason;                       ///< why not reachable (IK, limits, collision, singularity)
  Eigen::VectorXd q;                        ///< joint target (rad), when reachable
  Eigen::Isometry3d T_base_tool = Eigen::Isometry3d::Identity();  ///< sensor pose (base frame)
  std::vector<Eigen::VectorXd> path;        ///< joint path from the previous reachable waypoint (or home)
};

struct CampaignPlan {
  std::string robot_urdf, tool_link;
  std::string true_robot_urdf;              ///< robot.true_urdf: the simulated robot that really moves ("" = the model)
  int dof = 0;
  Eigen::VectorXd home;                     ///< start configuration
  std::vector<PlannedWaypoint> waypoints;
  nlohmann::json summary = nlohmann::json::object();
};

/// Reads `robot:`, `cell:` (optional) and `trajectory:` of a campaign YAML
/// and plans every waypoint. Trajectory types: joints (explicit joint
/// targets), and the measurement trajectories of the planning module.
/// InputError with file, line and key on bad input.
CampaignPlan plan_campaign(const std::string& config_path);

}  // namespace metrobot::jobs
