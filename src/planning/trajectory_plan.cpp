#include "metrobot/planning/trajectory_plan.hpp"

#include <chrono>

#include "metrobot/core/progress.hpp"

namespace metrobot::plan {

TrajectoryPlan plan_trajectory(const KinematicChain& chain, const CollisionWorld& world,
                               const std::vector<MeasurementPose>& poses, const Eigen::VectorXd& home,
                               const TrajectoryPlanOptions& o) {
  TrajectoryPlan tp;
  tp.poses = poses;
  Rng rng(o.seed);
  ReachabilityChecker reach(chain, world, o.reachability);
  PlannerOptions po = o.planner;
  po.seed = o.seed;
  MotionPlanner planner(chain, world, po);
  Eigen::VectorXd prev = home;
  Progress progress("planning waypoints", static_cast<long>(poses.size()));
  for (size_t i = 0; i < poses.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    WaypointResult w = reach.check(poses[i], prev, rng);
    const auto t1 = std::chrono::steady_clock::now();
    tp.ik_time_s.push_back(std::chrono::duration<double>(t1 - t0).count());
    PlannedPath path;
    if (w.verdict == Verdict::Reachable && o.plan_paths) {
      path = planner.plan(prev, w.q);
      tp.planning_time_s.push_back(path.planning_time_s);
      if (!path.ok) {
        w.verdict = Verdict::Collision;
        w.reason = path.reason;
      }
    }
    if (w.verdict == Verdict::Reachable) {
      prev = w.q;
      ++tp.reachable;
    } else {
      path = PlannedPath{};
    }
    tp.waypoints.push_back(std::move(w));
    tp.paths.push_back(std::move(path));
    progress.update(static_cast<long>(i + 1));
  }
  progress.finish();
  return tp;
}

}  // namespace metrobot::plan
