#include "metrobot/planning/motion_planner.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

#include <fmt/format.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace metrobot::plan {

void PlannerOptions::validate() const {
  if (planner != "RRTConnect" && planner != "RRT" && planner != "PRM")
    throw InputError("", 0, "planner", "must be RRTConnect, RRT or PRM", planner);
  if (!(time_limit_s > 0 && time_limit_s < 600)) throw InputError("", 0, "time_limit_s", "must be in (0, 600) s");
  if (attempts < 1) throw InputError("", 0, "attempts", "must be >= 1");
  if (max_iterations < 1) throw InputError("", 0, "max_iterations", "must be >= 1");
  if (simplify_iterations < 0) throw InputError("", 0, "simplify_iterations", "must be >= 0");
  if (!(resolution_rad > 1e-4 && resolution_rad < 0.5))
    throw InputError("", 0, "resolution_rad", "must be in (1e-4, 0.5)");
  if (!(velocity_scaling > 0 && velocity_scaling <= 1))
    throw InputError("", 0, "velocity_scaling", "must be in (0, 1]");
  if (!(acceleration_scaling > 0 && acceleration_scaling <= 1))
    throw InputError("", 0, "acceleration_scaling", "must be in (0, 1]");
}

double trapezoid_duration(double d, double v, double a) {
  d = std::abs(d);
  if (d <= 0) return 0;
  const double d_acc = v * v / a;  // distance to reach v and stop again
  if (d <= d_acc) return 2 * std::sqrt(d / a);
  return d / v + v / a;
}

std::vector<double> time_parameterize(const std::vector<Eigen::VectorXd>& pts, const Eigen::VectorXd& vmax,
                                      const Eigen::VectorXd& amax) {
  std::vector<double> t(pts.size(), 0.0);
  for (size_t i = 1; i < pts.size(); ++i) {
    double seg = 0;
    for (int j = 0; j < vmax.size(); ++j)
      seg = std::max(seg, trapezoid_duration(pts[i][j] - pts[i - 1][j], vmax[j], amax[j]));
    t[i] = t[i - 1] + seg;
  }
  return t;
}

MotionPlanner::MotionPlanner(const KinematicChain& chain, const CollisionWorld& world, const PlannerOptions& o)
    : chain_(chain), world_(world), o_(o) {
  o.validate();
  static std::once_flag once;
  std::call_once(once, [&] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(o.seed));
  });
}

bool MotionPlanner::path_valid(const std::vector<Eigen::VectorXd>& pts, std::string* why, double* min_sigma) const {
  double ms = INFINITY;
  for (size_t i = 0; i + 1 < pts.size() || (i == 0 && pts.size() == 1); ++i) {
    const Eigen::VectorXd& a = pts[i];
    const Eigen::VectorXd& b = pts.size() == 1 ? pts[0] : pts[i + 1];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / o_.resolution_rad)));
    for (int s = (i == 0 ? 0 : 1); s <= steps; ++s) {
      const Eigen::VectorXd q = a + (b - a) * (double(s) / steps);
      if (!chain_.within_limits(q, 1e-9)) {
        if (why) *why = "limits: path leaves the joint limits";
        return false;
      }
      Contact c;
      if (world_.in_collision(q, &c)) {
        if (why) *why = "collision along the path: " + c.describe();
        return false;
      }
      if (o_.min_sigma_translation > 0) {
        const double st = singularity_measures(chain_, q).sigma_min_translation;
        ms = std::min(ms, st);
        if (st < o_.min_sigma_translation) {
          if (why) *why = fmt::format("singularity along the path (sigma {:.4f})", st);
          return false;
        }
      }
    }
    if (pts.size() == 1) break;
  }
  if (min_sigma) *min_sigma = ms;
  return true;
}

PlannedPath MotionPlanner::plan(const Eigen::VectorXd& from, const Eigen::VectorXd& to) const {
  const auto t0 = std::chrono::steady_clock::now();
  PlannedPath out;
  auto finish = [&](PlannedPath& p) {
    p.planning_time_s = seconds_since(t0);
    if (p.ok) {
      Eigen::VectorXd v(chain_.dof()), a(chain_.dof());
      for (int j = 0; j < chain_.dof(); ++j) {
        const double vl = chain_.joints[chain_.active[j]].velocity;
        v[j] = (vl > 0 ? vl : 1.0) * o_.velocity_scaling;
        a[j] = o_.max_acceleration_rad_s2 * o_.acceleration_scaling;
      }
      p.times_s = time_parameterize(p.points, v, a);
      p.length_rad = 0;
      for (size_t i = 1; i < p.points.size(); ++i) p.length_rad += (p.points[i] - p.points[i - 1]).norm();
    }
    return p;
  };
  std::string why;
  if (!path_valid({from}, &why)) {
    out.reason = "start state invalid: " + why;
    return finish(out);
  }
  if (!path_valid({to}, &why)) {
    out.reason = "goal state invalid: " + why;
    return finish(out);
  }
  double ms = 0;
  if (path_valid({from, to}, &why, &ms)) {  // the straight segment is fine
    out.ok = true;
    out.points = {from, to};
    out.min_sigma_translation = ms;
    return finish(out);
  }
  const int n = chain_.dof();
  auto space = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int j = 0; j < n; ++j) {
    bounds.setLow(j, chain_.lower()[j]);
    bounds.setHigh(j, chain_.upper()[j]);
  }
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  ss.setStateValidityChecker([&](const ob::State* s) {
    const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
    Eigen::VectorXd q(n);
    for (int j = 0; j < n; ++j) q[j] = rv->values[j];
    // The final path is re-validated against singularities too: plan around them, not through them.
    if (o_.min_sigma_translation > 0 &&
        singularity_measures(chain_, q).sigma_min_translation < o_.min_sigma_translation)
      return false;
    return !world_.in_collision(q);
  });
  ss.getSpaceInformation()->setStateValidityCheckingResolution(o_.resolution_rad / space->getMaximumExtent());
  ob::ScopedState<> start(space), goal(space);
  for (int j = 0; j < n; ++j) {
    start[j] = from[j];
    goal[j] = to[j];
  }
  ss.setStartAndGoalStates(start, goal);
  if (o_.planner == "RRT")
    ss.setPlanner(std::make_shared<og::RRT>(ss.getSpaceInformation()));
  else if (o_.planner == "PRM")
    ss.setPlanner(std::make_shared<og::PRM>(ss.getSpaceInformation()));
  else
    ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  out.used_sampling_planner = true;
  for (int attempt = 0; attempt < o_.attempts; ++attempt) {
    ss.clear();
    // An iteration budget, not a time budget: the planner's result must not
    // depend on how loaded the machine is. The wall-clock cap is a safety net.
    std::atomic<long> iterations{0};  // PRM grows its roadmap in a second thread
    const auto t_attempt = std::chrono::steady_clock::now();
    bool timed_out = false;
    const ob::PlannerTerminationCondition ptc([&] {
      if (++iterations > o_.max_iterations) return true;
      if ((iterations & 63) == 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_attempt).count() > o_.time_limit_s)
        return timed_out = true;
      return false;
    });
    const ob::PlannerStatus st = ss.solve(ptc);
    out.planner_iterations += iterations;
    if (st != ob::PlannerStatus::EXACT_SOLUTION) {
      out.reason = timed_out ? fmt::format(
                                   "planning: no path found in {} attempt(s): the {:.1f} s safety cap was reached "
                                   "before the {} iterations ({})",
                                   attempt + 1, o_.time_limit_s, o_.max_iterations, st.asString())
                             : fmt::format("planning: no path found in {} attempt(s) of {} iterations ({})",
                                           attempt + 1, o_.max_iterations, st.asString());
      continue;
    }
    if (o_.simplify) {
      long simplify_calls = 0;
      ss.simplifySolution(ob::PlannerTerminationCondition([&] { return ++simplify_calls > o_.simplify_iterations; }));
    }
    const og::PathGeometric& path = ss.getSolutionPath();
    std::vector<Eigen::VectorXd> pts;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) {
      const auto* rv = path.getState(i)->as<ob::RealVectorStateSpace::StateType>();
      Eigen::VectorXd q(n);
      for (int j = 0; j < n; ++j) q[j] = rv->values[j];
      pts.push_back(q);
    }
    pts.front() = from;
    pts.back() = to;
    if (!path_valid(pts, &why, &ms)) {  // dense re-validation of the final path
      out.reason = "planned path failed dense re-validation: " + why;
      continue;
    }
    out.ok = true;
    out.reason.clear();
    out.points = std::move(pts);
    out.min_sigma_translation = ms;
    return finish(out);
  }
  return finish(out);
}

}  // namespace metrobot::plan
