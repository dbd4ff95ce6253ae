#include "metrobot/jobs/plan_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/planning/tool.hpp"
#include "metrobot/report/svg.hpp"

using nlohmann::json;

namespace metrobot::jobs {

Eigen::VectorXd default_home(const KinematicChain& chain) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(chain.dof());
  const auto names = chain.active_joint_names();
  if (chain.dof() == 7 && names[0] == "panda_joint1") q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  if (chain.dof() == 6 && names[0] == "shoulder_pan_joint") q << 0, -1.571, 1.571, -1.571, -1.571, 0;
  return q.cwiseMax(chain.lower()).cwiseMin(chain.upper());
}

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
    if (!std::isfinite(v.back())) throw InputError("", 0, flag, "values must be finite (no nan/inf): expected " + expected, s);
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
    throw InputError("", 0, "--home",
                     degrees ? "outside the joint limits (joints are in rad; degrees given?)" : "outside the joint limits (rad)", s);
  }
  return q;
}

// Outline of an object projected on plane (a, b) of the base frame.
std::vector<std::pair<std::vector<double>, std::vector<double>>> outline(const plan::CellObject& o, int a, int b) {
  std::vector<Vec3> pts;
  auto box = [&](const Vec3& lo, const Vec3& hi) {
    for (int i = 0; i < 8; ++i)
      pts.push_back(o.pose * Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()));
  };
  switch (o.type) {
    case plan::CellObject::Type::Box: box(-o.size / 2, o.size / 2); break;
    case plan::CellObject::Type::Sphere: box(Vec3::Constant(-o.size.x()), Vec3::Constant(o.size.x())); break;
    case plan::CellObject::Type::Cylinder:
      box(Vec3(-o.size.x(), -o.size.x(), -o.size.y() / 2), Vec3(o.size.x(), o.size.x(), o.size.y() / 2));
      break;
    case plan::CellObject::Type::Mesh: box(mesh_min(o.mesh), mesh_max(o.mesh)); break;
    case plan::CellObject::Type::Border: box(Vec3(-1.5, -1.5, 0), Vec3(1.5, 1.5, 0)); break;
  }
  double a0 = INFINITY, a1 = -INFINITY, b0 = INFINITY, b1 = -INFINITY;
  for (const auto& p : pts) {
    a0 = std::min(a0, p[a]);
    a1 = std::max(a1, p[a]);
    b0 = std::min(b0, p[b]);
    b1 = std::max(b1, p[b]);
  }
  return {{{a0, a1, a1, a0, a0}, {b0, b0, b1, b1, b0}}};
}

std::string view(const plan::Environment& env, const plan::TrajectoryPlan& tp, int a, int b, const std::string& title) {
  const char* axes = "xyz";
  std::vector<report::Series> series;
  for (const auto& o : env.objects)
    for (auto& [xs, ys] : outline(o, a, b)) {
      report::Series s{"", xs, ys, o.collision ? "#777777" : "#bbbbbb", false, true};
      series.push_back(s);
    }
  std::map<std::string, report::Series> by;
  const std::map<std::string, std::string> colors = {{"reachable", "#2ca02c"},   {"ik", "#d62728"},
                                                     {"limits", "#ff7f0e"},      {"collision", "#9467bd"},
                                                     {"singularity", "#8c564b"}, {"planning", "#17becf"}};
  for (size_t i = 0; i < tp.poses.size(); ++i) {
    const auto& w = tp.waypoints[i];
    std::string k = w.verdict == plan::Verdict::Reachable ? "reachable" : w.reason.substr(0, w.reason.find(':'));
    if (!colors.count(k)) k = "planning";
    auto& s = by[k];
    s.color = colors.at(k);
    s.line = false;
    s.x.push_back(tp.poses[i].T_base_sensor.translation()[a]);
    s.y.push_back(tp.poses[i].T_base_sensor.translation()[b]);
  }
  for (auto& [k, s] : by) {
    s.name = fmt::format("{} ({})", k, s.x.size());
    series.push_back(s);
  }
  series.push_back({"robot base", {0.0}, {0.0}, "#000000", true, false});
  report::ChartOptions co;
  co.title = title;
  co.x_label = std::string(1, axes[a]) + " (m, base frame)";
  co.y_label = std::string(1, axes[b]) + " (m)";
  co.y_from_zero = false;
  co.width = 560;
  co.height = 460;
  return report::line_chart(series, co);
}

}  // namespace

std::string reachability_svg(const plan::Environment& env, const plan::TrajectoryPlan& tp) {
  std::string top = view(env, tp, 0, 1, "Top view");
  std::string side = view(env, tp, 0, 2, "Side view");
  // Two charts side by side in one document.
  auto strip = [](std::string s) {
    auto b = s.find('>');
    return s.substr(b + 1, s.rfind("</svg>") - b - 1);
  };
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1120\" height=\"460\" viewBox=\"0 0 1120 460\">\n"
         "<svg x=\"0\" y=\"0\" width=\"560\" height=\"460\">" + strip(top) +
         "</svg>\n<svg x=\"560\" y=\"0\" width=\"560\" height=\"460\">" + strip(side) + "</svg>\n</svg>\n";
}

json run_tool_create(const ToolCreateJob& job) {
  if (job.mesh.empty()) throw InputError("", 0, "--mesh", "a mesh file (STL/OBJ) is required");
  OutputSet out(job.output);
  const Iso3 tcp = parse_pose_arg(job.tcp, "--tcp");
  // The library names its parameters; the user gave them as flags.
  const auto as_flag = [](const InputError& e) {
    static const std::map<std::string, std::string> flags = {{"safety_distance_m", "--safety-distance"},
        {"mass_kg", "--mass"}, {"scale", "--scale"}, {"mesh_path", "--mesh"}, {"flange_link", "--flange-link"}};
    const auto f = flags.find(e.field());
    return f == flags.end() ? e : InputError(e.file(), e.line(), f->second, e.message(), e.value());
  };
  plan::ToolDescription tool;
  try {
    tool = plan::ToolDescription::from_mesh(job.mesh, tcp, job.safety_distance_m, job.mass_kg, job.name, job.scale);
  } catch (const InputError& e) {
    throw as_flag(e);
  }
  out.add("tool.yaml", tool.yaml());
  out.add("visual.stl", plan::stl_text(tool.visual, job.name));
  out.add("collision.stl", plan::stl_text(tool.collision, job.name + "_collision"));
  json j = {{"name", job.name}, {"triangles", tool.visual.triangles.size()}, {"safety_distance_m", job.safety_distance_m},
            {"output", job.output}};
  if (!job.robot.empty()) {
    RobotInputs in = load_robot(job.robot, job.flange_link, "");
    const std::string urdf_name = fmt::format("{}_with_{}.urdf", in.robot.name(), job.name);
    try {
      out.add(urdf_name, plan::robot_with_tool_urdf(in.robot, in.tool_link, tool, "visual.stl", "collision.stl"));
    } catch (const InputError& e) {
      throw as_flag(e);
    }
    j["urdf"] = urdf_name;
    j["flange_link"] = in.tool_link;
  }
  out.commit();
  return j;
}

json run_plan(const PlanJob& job) {
  RobotInputs in = load_robot(job.robot, job.tool_link, "");
  plan::Environment env = job.cell.empty() ? plan::Environment{} : plan::Environment::from_yaml_file(job.cell);
  if (job.trajectory.empty()) throw InputError("", 0, "--trajectory", "a trajectory YAML is required");
  plan::TrajectorySpec spec = plan::TrajectorySpec::from_yaml_file(job.trajectory);
  auto poses = plan::generate_trajectory(spec, env);
  Eigen::VectorXd home = job.home.empty() ? default_home(in.chain) : parse_home(job.home, in.chain);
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
  json j;
  j["robot"] = in.robot.name();
  j["tool_link"] = in.tool_link;
  j["cell"] = job.cell;
  j["trajectory"] = spec.type;
  j["seed"] = job.seed;
  j["home"] = std::vector<double>(home.data(), home.data() + home.size());
  j["total"] = poses.size();
  j["reachable"] = tp.reachable;
  std::map<std::string, int> counts;
  j["waypoints"] = json::array();
  for (size_t i = 0; i < poses.size(); ++i) {
    const auto& w = tp.waypoints[i];
    const Vec3 p = poses[i].T_base_sensor.translation();
    const Vec3 z = poses[i].T_base_sensor.linear().col(2);
    json e = {{"id", w.id},
              {"position", {p.x(), p.y(), p.z()}},
              {"axis", {z.x(), z.y(), z.z()}},
              {"reachable", w.verdict == plan::Verdict::Reachable}};
    if (w.verdict == plan::Verdict::Reachable) {
      e["q"] = std::vector<double>(w.q.data(), w.q.data() + w.q.size());
      e["clearance_m"] = w.clearance_m;
      e["sigma_translation"] = w.sigma_translation;
      if (!tp.paths[i].points.empty()) {
        e["path_points"] = tp.paths[i].points.size();
        e["path_duration_s"] = tp.paths[i].times_s.empty() ? 0.0 : tp.paths[i].times_s.back();
      }
      counts["reachable"]++;
    } else {
      e["reason"] = w.reason;
      counts[w.reason.substr(0, w.reason.find(':'))]++;
    }
    j["waypoints"].push_back(e);
  }
  j["counts"] = counts;
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  j["median_ik_time_s"] = median(tp.ik_time_s);
  j["median_planning_time_s"] = median(tp.planning_time_s);
  if (out) {
    out->add("plan.json", j.dump(2) + "\n");
    out->add("reachability.svg", reachability_svg(env, tp));
    out->commit();
  }
  return j;
}

}  // namespace metrobot::jobs
