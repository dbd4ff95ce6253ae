#include "metrobot/jobs/campaign_plan.hpp"

#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {
namespace {

/// A path given in the campaign YAML, relative to the YAML's directory.
std::string relative_to(const std::string& yaml_path, const std::string& p) {
  fs::path q = p;
  if (q.is_relative()) q = fs::path(yaml_path).parent_path() / q;
  return q.lexically_normal().string();
}
std::string robot_urdf(const std::string& path, const std::string& urdf) {
  return resolve_robot(urdf.find('/') != std::string::npos ? relative_to(path, urdf) : urdf);
}
/// robot.true_urdf: a shipped name, or a file relative to the campaign YAML.
std::string true_urdf_path(const std::string& yaml_path, const std::string& value) {
  if (value.find('/') == std::string::npos && value.find('.') == std::string::npos) return resolve_robot(value);
  return fs::absolute(relative_to(yaml_path, value)).lexically_normal().string();
}
/// A file-less InputError of `f` (a library's, naming the field) at path:line.
template <class F>
auto at_line(const std::string& path, int line, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    throw InputError(path, line, e.field(), e.message(), e.value());
  }
}
/// `n` as dof joint values (rad), checked for degrees.
Eigen::VectorXd joints(const YAML::Node& n, const KinematicChain& chain, const std::string& path,
                       const std::string& field) {
  if (!n.IsSequence() || int(n.size()) != chain.dof())
    throw InputError(path, n.Mark().line + 1, field, fmt::format("expected {} joint values (rad)", chain.dof()));
  Eigen::VectorXd q(chain.dof());
  for (int k = 0; k < chain.dof(); ++k) {
    try {
      q[k] = n[k].as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(path, n[k].Mark().line + 1, field, "not a number", n[k].Scalar());
    }
  }
  at_line(path, n.Mark().line + 1, [&] { pipelines::check_joint_units(chain, q, field); });
  return q;
}

void read_robot(const CampaignSections& cs, const std::string& path, pipelines::PlanRequest& r) {
  const auto& robot = cs.config.robot;
  const auto line = [&](const char* f) { return cs.reader.line_of(f); };
  r.robot_urdf = robot_urdf(path, robot.urdf);
  if (!robot.true_urdf.empty()) {
    r.true_robot_urdf = true_urdf_path(path, robot.true_urdf);
    if (!fs::exists(r.true_robot_urdf))
      throw InputError(path, line("robot.true_urdf"), "robot.true_urdf", "no such file", robot.true_urdf);
  }
  r.model = RobotModel::from_urdf_file(r.robot_urdf);
  r.tool_link = robot.tool_link.empty() ? pipelines::default_tool_link(r.model) : robot.tool_link;
  r.chain = at_line(path, line("robot.tool_link"), [&] { return r.model.chain(r.tool_link, "", "robot.tool_link"); });
  r.home = pipelines::default_home(r.chain);
  if (robot.home.empty()) return;
  if (int(robot.home.size()) != r.chain.dof())
    throw InputError(path, line("robot.home"), "robot.home",
                     fmt::format("expected {} joint values (rad)", r.chain.dof()));
  r.home = Eigen::Map<const Eigen::VectorXd>(robot.home.data(), r.chain.dof());
  at_line(path, line("robot.home"), [&] { pipelines::check_joint_units(r.chain, r.home, "robot.home"); });
  if (!r.chain.within_limits(r.home))
    throw InputError(path, line("robot.home"), "robot.home", "outside the joint limits");
}

void read_trajectory(const YAML::Node& traj, const std::string& path, pipelines::PlanRequest& r) {
  if (r.trajectory == "joints") {
    const YAML::Node wps = traj["waypoints"], file = traj["file"];
    if (file && wps)
      throw InputError(path, file.Mark().line + 1, "trajectory.file", "give either waypoints or a file, not both");
    if (file) {  // a CSV q1..qN (rad), e.g. what `calibrate select` wrote
      r.joint_targets = calib::read_configurations(relative_to(path, file.as<std::string>()), r.chain);
      return;
    }
    if (!wps || !wps.IsSequence() || wps.size() == 0)
      throw InputError(path, traj.Mark().line + 1, "trajectory.waypoints",
                       "expected a list of joint vectors (or file: a CSV q1..qN)");
    for (size_t i = 0; i < wps.size(); ++i)
      r.joint_targets.push_back(joints(wps[i], r.chain, path, fmt::format("trajectory.waypoints[{}]", i)));
  } else if (r.trajectory == "acoustic_mesh") {  // P0/P1 points, probe along the inward normal
    pipelines::AcousticTrajectory a = acoustic_trajectory(traj, path, r.cell);
    r.poses = std::move(a.poses);
    r.trajectory_summary = a.summary;
  } else {
    const auto spec =
        plan::TrajectorySpec::from_yaml_string(read_text_file(path), path, fs::path(path).parent_path().string());
    r.poses = plan::generate_trajectory(spec, r.cell);
  }
}

/// The request and the line of `robot:` (for the plan stage's errors).
std::pair<pipelines::PlanRequest, int> read_request(const YAML::Node& root, const std::string& path, bool plan_paths) {
  const CampaignSections cs = read_campaign_sections(root, path);
  pipelines::PlanRequest r;
  r.plan_paths = plan_paths;
  read_robot(cs, path, r);
  const YAML::Node traj = root["trajectory"];
  if (!traj || !traj["type"]) throw InputError(path, 1, "trajectory.type", "missing");
  r.trajectory = traj["type"].as<std::string>();
  if (!cs.config.cell.empty()) r.cell = plan::Environment::from_yaml_file(relative_to(path, cs.config.cell));
  r.seed = cs.config.seed;
  read_trajectory(traj, path, r);
  return {std::move(r), cs.reader.line_of("robot")};
}

pipelines::CampaignPlan plan_file(const std::string& path, bool plan_paths, pipelines::PlanCheckpoint* checkpoint) {
  const YAML::Node root = load_yaml_file(path);
  return read_yaml_checked(root, path, [&] {
    const auto [request, line] = read_request(root, path, plan_paths);
    return at_line(path, line, [&, &request = request] { return pipelines::plan_campaign(request, checkpoint); });
  });
}

}  // namespace

pipelines::PlanRequest read_plan_request(const std::string& path, bool plan_paths) {
  const YAML::Node root = load_yaml_file(path);
  return read_yaml_checked(root, path, [&] { return read_request(root, path, plan_paths).first; });
}

pipelines::CampaignPlan plan_campaign(const std::string& path, pipelines::PlanCheckpoint* checkpoint) {
  return plan_file(path, true, checkpoint);
}
pipelines::CampaignPlan read_campaign_plan_inputs(const std::string& path) { return plan_file(path, false, nullptr); }

CampaignSections read_campaign_sections(const YAML::Node& root, const std::string& path) {
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  CampaignSections cs{pipelines::CampaignConfig{}, config::YamlReader(root, path)};
  cs.config.id = fs::path(path).stem().string();
  read_yaml_checked(root, path, [&] {
    cs.config.serialize(cs.reader);
    cs.reader.finish();
  });
  return cs;
}

std::vector<CampaignInput> campaign_input_files(const std::string& path) {
  const pipelines::CampaignConfig c = read_campaign_sections(load_yaml_file(path), path).config;
  std::vector<CampaignInput> in = {{"campaign", path}, {"robot", robot_urdf(path, c.robot.urdf)}};
  if (!c.robot.true_urdf.empty()) in.push_back({"true_robot", true_urdf_path(path, c.robot.true_urdf)});
  if (!c.cell.empty()) {
    const std::string cell = relative_to(path, c.cell);
    in.push_back({"cell", cell});
    for (const auto& o : plan::Environment::from_yaml_file(cell).objects)
      if (!o.file.empty()) in.push_back({"mesh", o.file});
  }
  for (const char* key : {"file", "mesh"})
    if (c.trajectory.contains(key) && c.trajectory[key].is_string())
      in.push_back({"mesh", relative_to(path, c.trajectory[key].get<std::string>())});
  return in;
}

}  // namespace metrobot::jobs
