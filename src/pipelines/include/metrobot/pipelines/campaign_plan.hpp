#pragma once
// The campaign's plan stage: from the robot, the cell and the measurement
// poses (or joint targets) to planned waypoints (IK, collisions, paths),
// durable by chunks; and the plan as stored in campaign.json.
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/trajectories.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::pipelines {

struct PlannedWaypoint {
  int id = 0;
  bool reachable = false;
  std::string reason;  ///< why not reachable (IK, limits, collision, singularity)
  Eigen::VectorXd q;   ///< joint target (rad), when reachable
  Eigen::Isometry3d T_base_tool = Eigen::Isometry3d::Identity();  ///< sensor pose (base frame)
  std::vector<Eigen::VectorXd> path;  ///< joint path from the previous reachable waypoint (or home)
};

struct CampaignPlan {
  std::string robot_urdf, tool_link;
  std::string true_robot_urdf;  ///< the simulated robot that really moves ("" = the model)
  /// With a true robot: the believed model's stated error for the cell survey
  /// that places it, stored with the plan so that a resume places the arm identically.
  double model_error_m = -1, model_error_rad = -1;
  std::string model_error_source;
  int dof = 0;
  Eigen::VectorXd home;  ///< start configuration (rad)
  std::vector<PlannedWaypoint> waypoints;
  nlohmann::json summary = nlohmann::json::object();  ///< {trajectory, waypoints, reachable, seed[, acoustic_mesh]}
};

/// Durable planning of measurement trajectories: `done` holds the waypoints
/// an earlier, interrupted run planned (a prefix with the same pose ids, kept
/// as is); `save` is called with every waypoint planned so far after each
/// chunk of `chunk` poses (each chunk starts from the last reachable target,
/// seeded with seed + its first index).
struct PlanCheckpoint {
  std::vector<PlannedWaypoint> done;
  std::function<void(const std::vector<PlannedWaypoint>&)> save;
  int chunk = 8;
};

/// What a campaign's plan is made from.
struct PlanRequest {
  std::string robot_urdf, tool_link, true_robot_urdf;
  RobotModel model;                            ///< robot_urdf's model
  KinematicChain chain;                        ///< base to tool_link
  Eigen::VectorXd home;                        ///< start configuration (rad), within the limits
  plan::Environment cell;                      ///< the cell (empty: free space)
  unsigned long seed = 1;                      ///< IK restarts and OMPL
  std::string trajectory;                      ///< its type, for the summary ("joints", "rings", "acoustic_mesh", ...)
  std::vector<plan::MeasurementPose> poses;    ///< a measurement trajectory's sensor poses, or
  std::vector<Eigen::VectorXd> joint_targets;  ///< explicit joint targets (trajectory "joints")
  nlohmann::json trajectory_summary = nlohmann::json::object();  ///< summary["acoustic_mesh"] when not empty
  bool plan_paths = true;  ///< false: no IK nor paths, every waypoint unplanned (checking a file)
};

/// Plans every waypoint: measurement poses by reachability and paths
/// (planning/trajectory_plan.hpp), joint targets by the joint limits and a
/// collision-checked path from the previous one. InputError naming
/// "robot.home" when the start configuration collides.
CampaignPlan plan_campaign(const PlanRequest& request, PlanCheckpoint* checkpoint = nullptr);

/// Joint values that are not radians: not finite, or outside the limits in a
/// way that only degrees explain (beyond +-2 pi for a revolute joint, or
/// within the limits once read as degrees): InputError naming `field` (no
/// file: the caller adds it), "degrees given?". A target slightly outside the
/// limits in rad is left to the planner (a reachability verdict).
void check_joint_units(const KinematicChain& chain, const Eigen::VectorXd& q, const std::string& field);

/// The plan as stored in campaign.json (and plan.partial.json's waypoints).
nlohmann::json waypoint_to_json(const PlannedWaypoint& w);
/// json::exception or std::invalid_argument on a malformed entry.
PlannedWaypoint waypoint_from_json(const nlohmann::json& j);
nlohmann::json plan_to_json(const CampaignPlan& plan);
CampaignPlan plan_from_json(const nlohmann::json& j);

/// plan.partial.json (a checkpoint's saved waypoints): for the inputs
/// `inputs_hash`, with a checksum of the waypoints.
nlohmann::json partial_plan_to_json(const std::string& inputs_hash, const std::vector<PlannedWaypoint>& done);
/// Its waypoints; empty, with `why`, when it is for other inputs, corrupt or malformed.
std::vector<PlannedWaypoint> partial_plan_from_json(const nlohmann::json& j, const std::string& inputs_hash,
                                                    std::string& why);

}  // namespace metrobot::pipelines
