#pragma once
// Plans a whole measurement trajectory: reachability of every pose (IK,
// limits, collisions, singularities), then a checked joint-space path from
// each reachable waypoint to the next, starting at `home`.
#include <vector>

#include "metrobot/planning/motion_planner.hpp"
#include "metrobot/planning/reachability.hpp"

namespace metrobot::plan {

struct TrajectoryPlanOptions {
  ReachabilityOptions reachability;
  PlannerOptions planner;
  bool plan_paths = true;
  unsigned long seed = 1;
};

struct TrajectoryPlan {
  std::vector<MeasurementPose> poses;
  std::vector<WaypointResult> waypoints;  ///< verdict per pose (planning failures become unreachable)
  std::vector<PlannedPath> paths;         ///< per pose: path from the previous reachable one (empty if unreachable)
  int reachable = 0;
  std::vector<double> ik_time_s, planning_time_s;  ///< per pose
};

TrajectoryPlan plan_trajectory(const KinematicChain& chain, const CollisionWorld& world,
                               const std::vector<MeasurementPose>& poses, const Eigen::VectorXd& home,
                               const TrajectoryPlanOptions& options);

}  // namespace metrobot::plan
