#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"

#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/planning/motion_planner.hpp"
#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {

CampaignPlan plan_campaign(const std::string& path) {
  YAML::Node root = load_yaml_file(path);
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  YAML::Node robot = root["robot"];
  if (!robot || !robot["urdf"]) throw InputError(path, 1, "robot.urdf", "missing");
  std::string urdf = robot["urdf"].as<std::string>();
  if (urdf.find('/') != std::string::npos && fs::path(urdf).is_relative())
    urdf = (fs::path(path).parent_path() / urdf).string();
  CampaignPlan plan;
  plan.robot_urdf = resolve_robot(urdf);
  if (YAML::Node t = robot["true_urdf"]) {
    if (!t.IsScalar()) throw InputError(path, t.Mark().line + 1, "robot.true_urdf", "expected a file name or shipped robot");
    std::string tu = t.as<std::string>();
    if (tu.find('/') != std::string::npos && fs::path(tu).is_relative()) tu = (fs::path(path).parent_path() / tu).string();
    plan.true_robot_urdf = resolve_robot(tu);
    if (!fs::exists(plan.true_robot_urdf))
      throw InputError(path, t.Mark().line + 1, "robot.true_urdf", "no such file", tu);
  }
  RobotModel model = RobotModel::from_urdf_file(plan.robot_urdf);
  plan.tool_link = robot["tool_link"] ? robot["tool_link"].as<std::string>() : default_tool_link(model);
  KinematicChain chain = model.chain(plan.tool_link, "", "robot.tool_link");
  plan.dof = chain.dof();
  plan.home = default_home(chain);
  if (YAML::Node h = robot["home"]) {
    if (!h.IsSequence() || int(h.size()) != plan.dof)
      throw InputError(path, h.Mark().line + 1, "robot.home", fmt::format("expected {} joint values (rad)", plan.dof));
    for (int k = 0; k < plan.dof; ++k) {
      try {
        plan.home[k] = h[k].as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(path, h[k].Mark().line + 1, "robot.home", "not a number", h[k].Scalar());
      }
    }
    if (!chain.within_limits(plan.home)) throw InputError(path, h.Mark().line + 1, "robot.home", "outside the joint limits");
  }
  YAML::Node traj = root["trajectory"];
  if (!traj || !traj["type"]) throw InputError(path, 1, "trajectory.type", "missing");
  const std::string type = traj["type"].as<std::string>();
  // The cell (optional) and the collision world serve both kinds of trajectory.
  plan::Environment env;
  if (YAML::Node c = root["cell"]) {
    fs::path cp = c.as<std::string>();
    if (cp.is_relative()) cp = fs::path(path).parent_path() / cp;
    env = plan::Environment::from_yaml_file(cp.string());
  }
  plan::CollisionWorld world(model, chain, env);
  {
    plan::Contact contact;
    if (world.in_collision(plan.home, &contact))
      throw InputError(path, robot.Mark().line + 1, "robot.home", "the start configuration collides: " + contact.describe());
  }
  unsigned long seed = 1;
  if (root["campaign"] && root["campaign"]["seed"]) seed = root["campaign"]["seed"].as<unsigned long>();
  plan::PlannerOptions planner_options;
  planner_options.seed = seed;
  if (type != "joints") {
    // Measurement trajectory in a cell: reachability and paths by the planning module.
    std::vector<plan::MeasurementPose> poses;
    nlohmann::json extra = nlohmann::json::object();
    if (type == "acoustic_mesh") {
      // Acoustic measurement mesh (P0/P1 points, probe along the inward normal).
      AcousticTrajectory a = acoustic_trajectory(traj, path, env);
      poses = std::move(a.poses);
      extra = a.summary;
    } else {
      const std::string text = read_text_file(path);
      auto spec = plan::TrajectorySpec::from_yaml_string(text, path, fs::path(path).parent_path().string());
      poses = plan::generate_trajectory(spec, env);
    }
    plan::TrajectoryPlanOptions po;
    po.seed = seed;
    po.planner = planner_options;
    auto tp = plan::plan_trajectory(chain, world, poses, plan.home, po);
    for (size_t i = 0; i < poses.size(); ++i) {
      PlannedWaypoint w;
      w.id = poses[i].id;
      w.T_base_tool = poses[i].T_base_sensor;
      w.reachable = tp.waypoints[i].verdict == plan::Verdict::Reachable;
      w.reason = tp.waypoints[i].reason;
      if (w.reachable) {
        w.q = tp.waypoints[i].q;
        w.path = tp.paths[i].points;
      }
      plan.waypoints.push_back(std::move(w));
    }
    plan.summary = {{"trajectory", type}, {"waypoints", plan.waypoints.size()}, {"reachable", tp.reachable},
                    {"seed", seed}};
    if (!extra.empty()) plan.summary["acoustic_mesh"] = extra;
    return plan;
  }
  YAML::Node wps = traj["waypoints"];
  if (!wps || !wps.IsSequence() || wps.size() == 0)
    throw InputError(path, traj.Mark().line + 1, "trajectory.waypoints", "expected a list of joint vectors");
  Eigen::VectorXd prev = plan.home;
  plan::MotionPlanner planner(chain, world, planner_options);
  int reachable = 0;
  for (size_t i = 0; i < wps.size(); ++i) {
    const std::string field = fmt::format("trajectory.waypoints[{}]", i);
    if (!wps[i].IsSequence() || int(wps[i].size()) != plan.dof)
      throw InputError(path, wps[i].Mark().line + 1, field, fmt::format("expected {} joint values (rad)", plan.dof));
    PlannedWaypoint w;
    w.id = static_cast<int>(i);
    w.q.resize(plan.dof);
    for (int k = 0; k < plan.dof; ++k) {
      try {
        w.q[k] = wps[i][k].as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(path, wps[i][k].Mark().line + 1, field, "not a number", wps[i][k].Scalar());
      }
    }
    w.T_base_tool = forward_kinematics(chain, w.q);
    if (!chain.within_limits(w.q)) {
      w.reason = "limits: joint target outside the joint limits";
    } else {
      // Collision-checked path (straight when valid, else OMPL) from the previous target.
      plan::PlannedPath p = planner.plan(prev, w.q);
      w.reachable = p.ok;
      if (p.ok) {
        w.path = p.points;
        prev = w.q;
        ++reachable;
      } else {
        w.reason = p.reason;
      }
    }
    plan.waypoints.push_back(std::move(w));
  }
  plan.summary = {{"trajectory", type}, {"waypoints", plan.waypoints.size()}, {"reachable", reachable}, {"seed", seed}};
  return plan;
}

}  // namespace metrobot::jobs
