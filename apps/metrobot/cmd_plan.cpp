// `metrobot plan`: reachability of a measurement trajectory in a cell.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"

using namespace metrobot;

void add_plan_verb(CLI::App& app, Commands& commands) {
  auto job = std::make_shared<jobs::PlanJob>();
  auto* cmd =
      app.add_subcommand("plan", "which waypoints of a measurement trajectory are reachable in a cell, and why not");
  cmd->add_option("--robot", job->robot, "URDF file (or shipped name: panda, ur10e)")->required();
  cmd->add_option("--tool-link", job->tool_link, "tip link (default: the longest chain's leaf)");
  cmd->add_option("--cell", job->cell, "cell YAML (objects, studied_object)");
  cmd->add_option("--tool", job->tool, "tool directory from `metrobot tool create` (collision mesh, TCP)");
  cmd->add_option("--trajectory", job->trajectory, "trajectory YAML (type: sphere|circle|line|rings|mesh)")->required();
  cmd->add_option("--home", job->home, "start configuration q1,...,qN (rad)");
  cmd->add_option("--seed", job->seed, "random seed (IK restarts, planner)")->capture_default_str();
  cmd->add_flag("!--no-paths", job->plan_paths, "only check the waypoints, do not plan paths between them");
  cmd->add_option("--output", job->output, "directory for plan.json and reachability.svg");
  commands.on(cmd, [job]() {
    std::printf("%s", jobs::run_plan(*job).brief_report().c_str());
    if (!job->output.empty()) std::printf("wrote %s/{plan.json, reachability.svg}\n", job->output.c_str());
    return 0;
  });
}
