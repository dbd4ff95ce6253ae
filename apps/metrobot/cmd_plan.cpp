// `metrobot plan` (reachability of a measurement trajectory in a cell) and
// `metrobot tool` (tools from meshes).
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"

using namespace metrobot;

std::vector<CommandHook> add_plan_commands(CLI::App& app) {
  auto job = std::make_shared<jobs::PlanJob>();
  auto* cmd = app.add_subcommand("plan", "which waypoints of a measurement trajectory are reachable in a cell, and why not");
  cmd->add_option("--robot", job->robot, "URDF file (or shipped name: panda, ur10e)")->required();
  cmd->add_option("--tool-link", job->tool_link, "tip link (default: the longest chain's leaf)");
  cmd->add_option("--cell", job->cell, "cell YAML (objects, studied_object)");
  cmd->add_option("--tool", job->tool, "tool directory from `metrobot tool create` (collision mesh, TCP)");
  cmd->add_option("--trajectory", job->trajectory, "trajectory YAML (type: sphere|circle|line|rings|mesh)")->required();
  cmd->add_option("--home", job->home, "start configuration q1,...,qN (rad)");
  cmd->add_option("--seed", job->seed, "random seed (IK restarts, planner)")->capture_default_str();
  cmd->add_flag("!--no-paths", job->plan_paths, "only check the waypoints, do not plan paths between them");
  cmd->add_option("--output", job->output, "directory for plan.json and reachability.svg");
  CommandHook h;
  h.command = cmd;
  h.run = [job]() {
    auto j = jobs::run_plan(*job);
    std::printf("%s trajectory, %d waypoints: %d reachable (seed %lu)\n", j["trajectory"].get<std::string>().c_str(),
                j["total"].get<int>(), j["reachable"].get<int>(), j["seed"].get<unsigned long>());
    for (auto& [k, v] : j["counts"].items()) std::printf("  %-12s %d\n", k.c_str(), v.get<int>());
    std::printf("  median IK time per pose %.2f ms, median planning time per waypoint %.2f ms\n",
                1e3 * j["median_ik_time_s"].get<double>(), 1e3 * j["median_planning_time_s"].get<double>());
    int shown = 0;
    for (const auto& w : j["waypoints"])
      if (!w["reachable"].get<bool>() && shown++ < 10)
        std::printf("  waypoint %d: %s\n", w["id"].get<int>(), w["reason"].get<std::string>().c_str());
    if (!job->output.empty()) std::printf("wrote %s/{plan.json, reachability.svg}\n", job->output.c_str());
    return 0;
  };
  return {h};
}

std::vector<CommandHook> add_tool_commands(CLI::App& app) {
  auto job = std::make_shared<jobs::ToolCreateJob>();
  auto* tool = app.add_subcommand("tool", "tools made from meshes");
  tool->require_subcommand(1);
  auto* create = tool->add_subcommand("create", "tool description (inflated collision mesh, TCP) from an STL/OBJ mesh");
  create->add_option("--mesh", job->mesh, "tool mesh (STL/OBJ, flange frame, metres)")->required();
  create->add_option("--tcp", job->tcp, std::string("TCP pose in the flange frame: ") + jobs::kPoseArgHelp)->capture_default_str();
  create->add_option("--safety-distance", job->safety_distance_m, "collision mesh inflation, m")->capture_default_str();
  create->add_option("--mass", job->mass_kg, "tool mass, kg")->capture_default_str();
  create->add_option("--scale", job->scale, "mesh unit scale (0.001 for a mesh in mm)")->capture_default_str();
  create->add_option("--name", job->name, "tool name")->capture_default_str();
  create->add_option("--robot", job->robot, "also write a URDF of this robot with the tool attached");
  create->add_option("--flange-link", job->flange_link, "link the tool mounts on (default: the longest chain's leaf)");
  create->add_option("--output", job->output, "output directory")->required();
  CommandHook h;
  h.command = create;
  h.run = [job]() {
    auto j = jobs::run_tool_create(*job);
    std::printf("tool '%s': %zu triangles, collision mesh grown by %.4f m; wrote %s/{tool.yaml, visual.stl, "
                "collision.stl%s}\n",
                j["name"].get<std::string>().c_str(), j["triangles"].get<size_t>(), j["safety_distance_m"].get<double>(),
                job->output.c_str(), j.contains("urdf") ? (", " + j["urdf"].get<std::string>()).c_str() : "");
    return 0;
  };
  return {h};
}
