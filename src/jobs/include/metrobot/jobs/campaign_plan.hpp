#pragma once
// From a campaign YAML to planned waypoints: robot, cell and trajectory
// sections (planning). The execution sections are read by campaign_jobs.
#include <functional>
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
  /// With a true robot: the believed model's stated error for the cell survey
  /// that places it (from calibration.json next to robot.urdf at `campaign
  /// run`), stored with the plan so that a resume places the arm identically.
  double model_error_m = -1, model_error_rad = -1;
  std::string model_error_source;
  int dof = 0;
  Eigen::VectorXd home;                     ///< start configuration
  std::vector<PlannedWaypoint> waypoints;
  nlohmann::json summary = nlohmann::json::object();
};

/// Reads `robot:`, `cell:` (optional) and `trajectory:` of a campaign YAML
/// and plans every waypoint. Trajectory types: joints (explicit joint
/// targets), and the measurement trajectories of the planning module.
/// InputError with file, line and key on bad input.
/// Durable planning of measurement trajectories: `done` holds the waypoints
/// an earlier, interrupted run planned (a prefix, kept as is: never planned
/// again); `save` is called with every waypoint planned so far after each
/// chunk of `chunk` poses (each chunk starts from the last reachable target,
/// seeded with campaign.seed + its first index).
struct PlanCheckpoint {
  std::vector<PlannedWaypoint> done;
  std::function<void(const std::vector<PlannedWaypoint>&)> save;
  int chunk = 8;
};
CampaignPlan plan_campaign(const std::string& config_path, PlanCheckpoint* checkpoint = nullptr);
/// The same reading and checks without IK or path planning: every waypoint
/// unplanned (joints: the targets; trajectories: the poses). For checking a
/// file quickly (tests, mutation runs).
CampaignPlan read_campaign_plan_inputs(const std::string& config_path);

/// A file the plan depends on: the campaign YAML ("campaign"), the cell YAML
/// ("cell"), the robot URDF ("robot"), a mesh of the cell or of the
/// trajectory ("mesh"). Paths as resolved by plan_campaign().
struct CampaignInput {
  std::string role, path;
};
/// The files plan_campaign(config_path) reads, found without planning (for
/// the inputs hash that decides whether a journal holds this campaign).
/// InputError with file, line and key on bad input.
std::vector<CampaignInput> campaign_input_files(const std::string& config_path);

}  // namespace metrobot::jobs
