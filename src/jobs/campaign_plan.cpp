#include "metrobot/jobs/campaign_plan.hpp"

#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {

CampaignPlan plan_campaign(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(read_text_file(path));
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  YAML::Node robot = root["robot"];
  if (!robot || !robot["urdf"]) throw InputError(path, 1, "robot.urdf", "missing");
  std::string urdf = robot["urdf"].as<std::string>();
  if (urdf.find('/') != std::string::npos && fs::path(urdf).is_relative())
    urdf = (fs::path(path).parent_path() / urdf).string();
  CampaignPlan plan;
  plan.robot_urdf = resolve_robot(urdf);
  RobotModel model = RobotModel::from_urdf_file(plan.robot_urdf);
  plan.tool_link = robot["tool_link"] ? robot["tool_link"].as<std::string>() : default_tool_link(model);
  KinematicChain chain = model.chain(plan.tool_link, "", "robot.tool_link");
  plan.dof = chain.dof();
  plan.home = Eigen::VectorXd::Zero(plan.dof).cwiseMax(chain.lower()).cwiseMin(chain.upper());
  YAML::Node traj = root["trajectory"];
  if (!traj || !traj["type"]) throw InputError(path, 1, "trajectory.type", "missing");
  const std::string type = traj["type"].as<std::string>();
  if (type != "joints")
    throw InputError(path, traj["type"].Mark().line + 1, "trajectory.type", "unknown trajectory type", type);
  YAML::Node wps = traj["waypoints"];
  if (!wps || !wps.IsSequence() || wps.size() == 0)
    throw InputError(path, traj.Mark().line + 1, "trajectory.waypoints", "expected a list of joint vectors");
  Eigen::VectorXd prev = plan.home;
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
    w.reachable = chain.within_limits(w.q);
    if (!w.reachable) {
      w.reason = "limits: joint target outside the joint limits";
    } else {
      w.path = {prev, w.q};
      prev = w.q;
    }
    plan.waypoints.push_back(std::move(w));
  }
  plan.summary = {{"trajectory", type}, {"waypoints", plan.waypoints.size()}};
  return plan;
}

}  // namespace metrobot::jobs
