// `metrobot tool create`: tools (collision mesh, TCP) made from meshes.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"

using namespace metrobot;

void add_tool_verb(CLI::App& app, Commands& commands) {
  auto job = std::make_shared<jobs::ToolCreateJob>();
  auto* tool = app.add_subcommand("tool", "tools made from meshes");
  tool->require_subcommand(1);
  auto* create = tool->add_subcommand("create", "tool description (inflated collision mesh, TCP) from an STL/OBJ mesh");
  create->add_option("--mesh", job->mesh, "tool mesh (STL/OBJ, flange frame, metres)")->required();
  create->add_option("--tcp", job->tcp, std::string("TCP pose in the flange frame: ") + jobs::kPoseArgHelp)
      ->capture_default_str();
  create->add_option("--safety-distance", job->safety_distance_m, "collision mesh inflation, m")->capture_default_str();
  create->add_option("--mass", job->mass_kg, "tool mass, kg")->capture_default_str();
  create->add_option("--scale", job->scale, "mesh unit scale (0.001 for a mesh in mm)")->capture_default_str();
  create->add_option("--name", job->name, "tool name")->capture_default_str();
  create->add_option("--robot", job->robot, "also write a URDF of this robot with the tool attached");
  create->add_option("--flange-link", job->flange_link, "link the tool mounts on (default: the longest chain's leaf)");
  create->add_option("--output", job->output, "output directory")->required();
  commands.on(create, [job]() {
    std::printf("%s", jobs::run_tool_create(*job).brief_report().c_str());
    return 0;
  });
}
