#include "metrobot/jobs/plan_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/planning/tool.hpp"

using nlohmann::json;

namespace metrobot::jobs {

namespace {

// "a,b,c" -> numbers; InputError naming `flag` on anything else.
std::vector<double> parse_numbers(const std::string& s, const std::string& flag, const std::string& expected) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      throw InputError("", 0, flag, "expected " + expected, s);
    }
    if (!std::isfinite(v.back()))
      throw InputError("", 0, flag, "values must be finite (no nan/inf): expected " + expected, s);
  }
  return v;
}

Eigen::VectorXd parse_home(const std::string& s, const KinematicChain& chain) {
  std::vector<double> v = parse_numbers(s, "--home", "comma-separated joint values (rad)");
  if (int(v.size()) != chain.dof())
    throw InputError("", 0, "--home", fmt::format("expected {} joint values", chain.dof()), s);
  Eigen::VectorXd q = Eigen::Map<Eigen::VectorXd>(v.data(), v.size());
  if (!chain.within_limits(q)) {
    // Degrees typed for radians: outside the limits, but inside them once read as degrees (or beyond 2 pi).
    const bool degrees = q.cwiseAbs().maxCoeff() > 2 * M_PI || chain.within_limits(q * (M_PI / 180.0));
    throw InputError(
        "", 0, "--home",
        degrees ? "outside the joint limits (joints are in rad; degrees given?)" : "outside the joint limits (rad)", s);
  }
  return q;
}

}  // namespace

pipelines::ToolSummary run_tool_create(const ToolCreateJob& job) {
  if (job.mesh.empty()) throw InputError("", 0, "--mesh", "a mesh file (STL/OBJ) is required");
  OutputSet out(job.output);
  const Iso3 tcp = parse_pose_arg(job.tcp, "--tcp");
  // The library names its parameters; the user gave them as flags.
  const FlagNames flags = {{"safety_distance_m", "--safety-distance"},
                           {"mass_kg", "--mass"},
                           {"scale", "--scale"},
                           {"mesh_path", "--mesh"},
                           {"flange_link", "--flange-link"}};
  const plan::ToolDescription tool = with_flag_names(
      [&] {
        return plan::ToolDescription::from_mesh(job.mesh, tcp, job.safety_distance_m, job.mass_kg, job.name, job.scale);
      },
      flags);
  out.add("tool.yaml", tool.yaml());
  out.add("visual.stl", plan::stl_text(tool.visual, job.name));
  out.add("collision.stl", plan::stl_text(tool.collision, job.name + "_collision"));
  pipelines::ToolSummary s{job.name, job.output, tool.visual.triangles.size(), job.safety_distance_m, "", ""};
  if (!job.robot.empty()) {
    RobotInputs in = load_robot(job.robot, job.flange_link, "");
    s.urdf = fmt::format("{}_with_{}.urdf", in.robot.name(), job.name);
    out.add(s.urdf,
            with_flag_names(
                [&] { return plan::robot_with_tool_urdf(in.robot, in.tool_link, tool, "visual.stl", "collision.stl"); },
                flags));
    s.flange_link = in.tool_link;
  }
  out.commit();
  return s;
}

pipelines::PlanSummary run_plan(const PlanJob& job) {
  RobotInputs in = load_robot(job.robot, job.tool_link, "");
  plan::Environment env = job.cell.empty() ? plan::Environment{} : plan::Environment::from_yaml_file(job.cell);
  if (job.trajectory.empty()) throw InputError("", 0, "--trajectory", "a trajectory YAML is required");
  plan::TrajectorySpec spec = plan::TrajectorySpec::from_yaml_file(job.trajectory);
  auto poses = plan::generate_trajectory(spec, env);
  Eigen::VectorXd home = job.home.empty() ? pipelines::default_home(in.chain) : parse_home(job.home, in.chain);
  std::optional<OutputSet> out;
  if (!job.output.empty()) out.emplace(job.output);
  plan::ToolGeometry tool_geom;
  plan::TrajectoryPlanOptions o = job.options;
  if (!job.tool.empty()) {
    plan::ToolDescription tool = plan::ToolDescription::load(job.tool);
    tool_geom = tool.geometry();
    o.reachability.T_tip_sensor = tool.T_flange_tcp;
  }
  plan::CollisionWorld world(in.robot, in.chain, env, tool_geom);
  {
    plan::Contact c;
    if (world.in_collision(home, &c))
      throw InputError(job.cell, 0, "--home", "the start configuration collides: " + c.describe());
  }
  o.plan_paths = job.plan_paths;
  o.seed = job.seed;
  spdlog::info("planning {} waypoints of a {} trajectory", poses.size(), spec.type);
  auto tp = plan::plan_trajectory(in.chain, world, poses, home, o);
  pipelines::PlanSummary s = pipelines::summarize_plan(poses, tp);
  s.robot = in.robot.name();
  s.tool_link = in.tool_link;
  s.cell = job.cell;
  s.trajectory = spec.type;
  s.seed = job.seed;
  s.home = home;
  if (out) {
    out->add("plan.json", s.to_json().dump(2) + "\n");
    out->add("reachability.svg", pipelines::reachability_svg(env, tp));
    out->commit();
  }
  return s;
}

}  // namespace metrobot::jobs
