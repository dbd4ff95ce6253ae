#pragma once
// `metrobot plan`: reachability of a measurement trajectory in a robot cell.
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/plan_summary.hpp"

namespace metrobot::jobs {

struct PlanJob {
  std::string robot, tool_link, cell, trajectory, output;  ///< output: directory (optional)
  std::string tool;  ///< tool directory (metrobot tool create): collision mesh + TCP on the tip link
  std::string home;  ///< "q1,q2,..." (rad); default: robot.home of the shipped robots or zeros
  bool plan_paths = true;
  unsigned long seed = 1;
  plan::TrajectoryPlanOptions options;
};

/// Plans; writes DIR/plan.json and DIR/reachability.svg when `output` is set.
pipelines::PlanSummary run_plan(const PlanJob& job);

struct ToolCreateJob {
  std::string mesh, tcp = "0,0,0,0,0,0", name = "tool", output;
  double safety_distance_m = 0.01, mass_kg = 0.0, scale = 1.0;
  std::string robot, flange_link;  ///< optional: also write a URDF of robot + tool
};
/// Writes DIR/tool.yaml, visual.stl, collision.stl (and DIR/<robot>_with_<tool>.urdf).
pipelines::ToolSummary run_tool_create(const ToolCreateJob& job);

}  // namespace metrobot::jobs
