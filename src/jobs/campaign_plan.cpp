#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/planning/motion_planner.hpp"
#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {
namespace {

/// Joint values that are not radians: not finite, or outside the limits in a
/// way that only degrees explain (beyond +-2 pi for a revolute joint, or
/// within the limits once read as degrees). Refused with the message the CSV
/// readers give (calibration/measurements.cpp), naming file, line and key.
/// A target slightly outside the limits in rad stays a reachability verdict.
void check_joint_units(const KinematicChain& chain, const Eigen::VectorXd& q, const std::string& path, int line,
                       const std::string& field) {
  const double tol = 0.01;
  bool outside = false, fits_as_degrees = true, beyond_turn = false;
  for (int i = 0; i < chain.dof(); ++i) {
    const double v = q[i];
    if (!std::isfinite(v))
      throw InputError(path, line, field, fmt::format("joint {} is not a finite number (rad)", i + 1),
                       fmt::format("{}", v));
    const Joint& j = chain.joints[chain.active[i]];
    const bool revolute = j.type == JointType::Revolute || j.type == JointType::Continuous;
    outside |= v < j.lower - tol || v > j.upper + tol;
    beyond_turn |= revolute && std::abs(v) > 2 * M_PI + tol;
    const double as_rad = revolute ? v * M_PI / 180.0 : v;
    fits_as_degrees &= as_rad >= j.lower - tol && as_rad <= j.upper + tol;
  }
  if (!outside || !(beyond_turn || fits_as_degrees)) return;
  for (int i = 0; i < chain.dof(); ++i) {
    const Joint& j = chain.joints[chain.active[i]];
    if (q[i] < j.lower - tol || q[i] > j.upper + tol)
      throw InputError(path, line, field,
                       fmt::format("joint {} is outside the limits [{:.4f}, {:.4f}] of joint '{}' (joints are in "
                                   "rad; degrees given?)",
                                   i + 1, j.lower, j.upper, j.name),
                       fmt::format("{}", q[i]));
  }
}

}  // namespace

namespace {
CampaignPlan plan_campaign_yaml(YAML::Node root, const std::string& path, bool plan_paths,
                                PlanCheckpoint* checkpoint);

/// A path given in the campaign YAML, relative to the YAML's directory.
std::string relative_to(const std::string& yaml_path, const std::string& p) {
  fs::path q = p;
  if (q.is_relative()) q = fs::path(yaml_path).parent_path() / q;
  return q.lexically_normal().string();
}
/// robot.true_urdf: a shipped name, or a file relative to the campaign YAML (as `cell`), absolute.
std::string true_urdf_path(const std::string& yaml_path, const std::string& value) {
  if (value.find('/') == std::string::npos && value.find('.') == std::string::npos) return resolve_robot(value);
  return fs::absolute(relative_to(yaml_path, value)).lexically_normal().string();
}
}  // namespace

std::vector<CampaignInput> campaign_input_files(const std::string& path) {
  const YAML::Node root = load_yaml_file(path);
  return read_yaml_checked(root, path, [&] {
    std::vector<CampaignInput> in = {{"campaign", path}};
    if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
    const YAML::Node robot = root["robot"];
    if (!robot || !robot["urdf"]) throw InputError(path, 1, "robot.urdf", "missing");
    std::string urdf = robot["urdf"].as<std::string>();
    if (urdf.find('/') != std::string::npos && fs::path(urdf).is_relative())
      urdf = (fs::path(path).parent_path() / urdf).string();
    in.push_back({"robot", resolve_robot(urdf)});
    if (const YAML::Node t = robot["true_urdf"]; t && t.IsScalar()) in.push_back({"true_robot", true_urdf_path(path, t.as<std::string>())});
    if (const YAML::Node c = root["cell"]) {
      const std::string cell = relative_to(path, c.as<std::string>());
      in.push_back({"cell", cell});
      for (const auto& o : plan::Environment::from_yaml_file(cell).objects)
        if (!o.file.empty()) in.push_back({"mesh", o.file});
    }
    if (const YAML::Node t = root["trajectory"]) {
      for (const char* key : {"file", "mesh"})
        if (t.IsMap() && t[key]) in.push_back({"mesh", relative_to(path, t[key].as<std::string>())});
    }
    return in;
  });
}

CampaignPlan plan_campaign(const std::string& path, PlanCheckpoint* checkpoint) {
  const YAML::Node root = load_yaml_file(path);
  return read_yaml_checked(root, path, [&] { return plan_campaign_yaml(root, path, true, checkpoint); });
}

CampaignPlan read_campaign_plan_inputs(const std::string& path) {
  const YAML::Node root = load_yaml_file(path);
  return read_yaml_checked(root, path, [&] { return plan_campaign_yaml(root, path, false, nullptr); });
}

namespace {
CampaignPlan plan_campaign_yaml(YAML::Node root, const std::string& path, bool plan_paths,
                                PlanCheckpoint* checkpoint) {
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  YAML::Node robot = root["robot"];
  if (!robot || !robot["urdf"]) throw InputError(path, 1, "robot.urdf", "missing");
  std::string urdf = robot["urdf"].as<std::string>();
  if (urdf.find('/') != std::string::npos && fs::path(urdf).is_relative())
    urdf = (fs::path(path).parent_path() / urdf).string();
  CampaignPlan plan;
  plan.robot_urdf = resolve_robot(urdf);
  if (robot.IsMap())
    for (auto it = robot.begin(); it != robot.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (k != "urdf" && k != "true_urdf" && k != "tool_link" && k != "home")
        throw InputError(path, it->first.Mark().line + 1, "robot." + k,
                         "unknown key (robot: urdf, true_urdf, tool_link, home)" + did_you_mean(k, {"urdf", "true_urdf", "tool_link", "home"}));
    }
  if (YAML::Node t = robot["true_urdf"]) {
    if (!t.IsScalar()) throw InputError(path, t.Mark().line + 1, "robot.true_urdf", "expected a file name or shipped robot");
    plan.true_robot_urdf = true_urdf_path(path, t.as<std::string>());
    if (!fs::exists(plan.true_robot_urdf))
      throw InputError(path, t.Mark().line + 1, "robot.true_urdf", "no such file", t.as<std::string>());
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
    check_joint_units(chain, plan.home, path, h.Mark().line + 1, "robot.home");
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
    if (!plan_paths) {
      for (const auto& p : poses) {
        PlannedWaypoint w;
        w.id = p.id;
        w.T_base_tool = p.T_base_sensor;
        plan.waypoints.push_back(std::move(w));
      }
      return plan;
    }
    plan::TrajectoryPlanOptions po;
    po.seed = seed;
    po.planner = planner_options;
    // Waypoints planned by an earlier, interrupted run (a prefix with the same
    // pose ids) are kept as they are; planning goes on from the last reachable one.
    Eigen::VectorXd prev = plan.home;
    int reachable = 0;
    size_t start = 0;
    if (checkpoint && checkpoint->done.size() <= poses.size()) {
      bool same = true;
      for (size_t i = 0; i < checkpoint->done.size(); ++i) same &= checkpoint->done[i].id == poses[i].id;
      if (same) {
        for (const auto& w : checkpoint->done) {
          if (w.reachable) prev = w.q, ++reachable;
          plan.waypoints.push_back(w);
        }
        start = checkpoint->done.size();
        if (start > 0)
          spdlog::info("planning: {} of {} waypoints planned by an earlier run kept, planning the rest", start,
                       poses.size());
      }
    }
    const size_t chunk = checkpoint ? size_t(std::max(1, checkpoint->chunk)) : poses.size();
    for (size_t b = start; b < poses.size(); b += chunk) {
      const size_t e = std::min(poses.size(), b + chunk);
      const std::vector<plan::MeasurementPose> sub(poses.begin() + long(b), poses.begin() + long(e));
      po.seed = seed + b;  // the whole plan in one chunk: the campaign seed itself
      po.planner.seed = seed + b;
      auto tp = plan::plan_trajectory(chain, world, sub, prev, po);
      for (size_t i = 0; i < sub.size(); ++i) {
        PlannedWaypoint w;
        w.id = sub[i].id;
        w.T_base_tool = sub[i].T_base_sensor;
        w.reachable = tp.waypoints[i].verdict == plan::Verdict::Reachable;
        w.reason = tp.waypoints[i].reason;
        if (w.reachable) {
          w.q = tp.waypoints[i].q;
          w.path = tp.paths[i].points;
          prev = w.q;
          ++reachable;
        }
        plan.waypoints.push_back(std::move(w));
      }
      if (checkpoint && checkpoint->save && e < poses.size()) checkpoint->save(plan.waypoints);
    }
    plan.summary = {{"trajectory", type}, {"waypoints", plan.waypoints.size()}, {"reachable", reachable},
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
    check_joint_units(chain, w.q, path, wps[i].Mark().line + 1, field);
    w.T_base_tool = forward_kinematics(chain, w.q);
    if (!chain.within_limits(w.q)) {
      w.reason = "limits: joint target outside the joint limits";
    } else if (plan_paths) {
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

}  // namespace

}  // namespace metrobot::jobs
