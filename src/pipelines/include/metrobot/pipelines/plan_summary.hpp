#pragma once
// A trajectory plan's typed summary (what `metrobot plan` writes as plan.json
// and prints) and its picture: top and side views of the cell with the
// reachable and unreachable waypoints.
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::pipelines {

struct PlanSummary {
  struct Waypoint {
    int id = 0;
    Vec3 position = Vec3::Zero(), axis = Vec3::UnitZ();  ///< sensor origin and z axis, base frame
    bool reachable = false;
    Eigen::VectorXd q;  ///< reachable only
    double clearance_m = 0, sigma_translation = 0;
    int path_points = 0;  ///< 0: no path planned to it
    double path_duration_s = 0;
    std::string reason;  ///< unreachable only
  };
  std::string robot, tool_link, cell, trajectory;
  unsigned long seed = 1;
  Eigen::VectorXd home;
  int reachable = 0;
  std::vector<Waypoint> waypoints;
  std::map<std::string, int> counts;  ///< "reachable" and each refusal kind (the reason up to ':')
  double median_ik_time_s = 0, median_planning_time_s = 0;
  int total() const { return static_cast<int>(waypoints.size()); }
  nlohmann::json to_json() const;  ///< plan.json
  std::string brief_report() const;
};

/// The summary of `plan` for `poses` (robot, cell and trajectory names are the caller's).
PlanSummary summarize_plan(const std::vector<plan::MeasurementPose>& poses, const plan::TrajectoryPlan& plan);

/// The leaf link with the longest chain from the root (the usual tool link);
/// InputError (the URDF, field "tool_link") when there is no movable chain.
std::string default_tool_link(const RobotModel& robot);

/// Default start configuration of a chain (a "ready" pose for the shipped
/// Panda and UR10e, otherwise zeros clamped to the limits).
Eigen::VectorXd default_home(const KinematicChain& chain);

/// What `metrobot tool create` wrote.
struct ToolSummary {
  std::string name, output;
  size_t triangles = 0;
  double safety_distance_m = 0;
  std::string urdf, flange_link;  ///< "" without a robot
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// Top and side views of the cell with reachable (green) and unreachable
/// (by reason) waypoints, as one SVG document.
std::string reachability_svg(const plan::Environment& env, const plan::TrajectoryPlan& plan);

}  // namespace metrobot::pipelines
