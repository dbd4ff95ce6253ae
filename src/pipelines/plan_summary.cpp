#include "metrobot/pipelines/plan_summary.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/report/svg.hpp"

namespace metrobot::pipelines {

using nlohmann::json;

PlanSummary summarize_plan(const std::vector<plan::MeasurementPose>& poses, const plan::TrajectoryPlan& tp) {
  PlanSummary s;
  s.reachable = tp.reachable;
  for (size_t i = 0; i < poses.size(); ++i) {
    const auto& w = tp.waypoints[i];
    PlanSummary::Waypoint e;
    e.id = w.id;
    e.position = poses[i].T_base_sensor.translation();
    e.axis = poses[i].T_base_sensor.linear().col(2);
    e.reachable = w.verdict == plan::Verdict::Reachable;
    if (e.reachable) {
      e.q = w.q;
      e.clearance_m = w.clearance_m;
      e.sigma_translation = w.sigma_translation;
      e.path_points = static_cast<int>(tp.paths[i].points.size());
      e.path_duration_s = tp.paths[i].times_s.empty() ? 0.0 : tp.paths[i].times_s.back();
      s.counts["reachable"]++;
    } else {
      e.reason = w.reason;
      s.counts[w.reason.substr(0, w.reason.find(':'))]++;
    }
    s.waypoints.push_back(e);
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  s.median_ik_time_s = median(tp.ik_time_s);
  s.median_planning_time_s = median(tp.planning_time_s);
  return s;
}

json PlanSummary::to_json() const {
  auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  json j = {{"robot", robot},
            {"tool_link", tool_link},
            {"cell", cell},
            {"trajectory", trajectory},
            {"seed", seed},
            {"home", vec(home)},
            {"total", waypoints.size()},
            {"reachable", reachable},
            {"counts", counts},
            {"median_ik_time_s", median_ik_time_s},
            {"median_planning_time_s", median_planning_time_s}};
  j["waypoints"] = json::array();
  for (const auto& w : waypoints) {
    json e = {{"id", w.id},
              {"position", {w.position.x(), w.position.y(), w.position.z()}},
              {"axis", {w.axis.x(), w.axis.y(), w.axis.z()}},
              {"reachable", w.reachable}};
    if (w.reachable) {
      e["q"] = vec(w.q);
      e["clearance_m"] = w.clearance_m;
      e["sigma_translation"] = w.sigma_translation;
      if (w.path_points > 0) {
        e["path_points"] = w.path_points;
        e["path_duration_s"] = w.path_duration_s;
      }
    } else {
      e["reason"] = w.reason;
    }
    j["waypoints"].push_back(e);
  }
  return j;
}

std::string PlanSummary::brief_report() const {
  std::string o =
      fmt::format("{} trajectory, {} waypoints: {} reachable (seed {})\n", trajectory, total(), reachable, seed);
  for (const auto& [k, v] : counts) o += fmt::format("  {:<12} {}\n", k, v);
  o += fmt::format("  median IK time per pose {:.2f} ms, median planning time per waypoint {:.2f} ms\n",
                   1e3 * median_ik_time_s, 1e3 * median_planning_time_s);
  int shown = 0;
  for (const auto& w : waypoints)
    if (!w.reachable && shown++ < 10) o += fmt::format("  waypoint {}: {}\n", w.id, w.reason);
  return o;
}

namespace {

// Outline of an object projected on plane (a, b) of the base frame.
std::vector<std::pair<std::vector<double>, std::vector<double>>> outline(const plan::CellObject& o, int a, int b) {
  std::vector<Vec3> pts;
  auto box = [&](const Vec3& lo, const Vec3& hi) {
    for (int i = 0; i < 8; ++i)
      pts.push_back(o.pose * Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()));
  };
  switch (o.type) {
    case plan::CellObject::Type::Box:
      box(-o.size / 2, o.size / 2);
      break;
    case plan::CellObject::Type::Sphere:
      box(Vec3::Constant(-o.size.x()), Vec3::Constant(o.size.x()));
      break;
    case plan::CellObject::Type::Cylinder:
      box(Vec3(-o.size.x(), -o.size.x(), -o.size.y() / 2), Vec3(o.size.x(), o.size.x(), o.size.y() / 2));
      break;
    case plan::CellObject::Type::Mesh:
      box(mesh_min(o.mesh), mesh_max(o.mesh));
      break;
    case plan::CellObject::Type::Border:
      box(Vec3(-1.5, -1.5, 0), Vec3(1.5, 1.5, 0));
      break;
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

/// The cell's outlines and the waypoints by verdict, in coordinates a and b.
std::vector<report::Series> view(const plan::Environment& env, const plan::TrajectoryPlan& tp, int a, int b) {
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
  return series;
}

}  // namespace

std::string reachability_svg(const plan::Environment& env, const plan::TrajectoryPlan& tp) {
  return report::top_and_side_views([&](int a, int b) { return view(env, tp, a, b); }, "base frame");
}

std::string default_tool_link(const RobotModel& robot) {
  std::string best;
  int best_dof = -1;
  for (const auto& link : robot.links()) {
    bool leaf = true;
    for (const auto& j : robot.joints())
      if (j.parent_link == link) leaf = false;
    if (!leaf || link == robot.root_link()) continue;
    int dof = 0;
    try {
      dof = robot.chain(link).dof();
    } catch (const InputError&) {
      continue;
    }
    if (dof > best_dof || (dof == best_dof && link < best)) {
      best = link;
      best_dof = dof;
    }
  }
  if (best.empty()) throw InputError(robot.source(), 0, "tool_link", "the URDF has no movable chain");
  return best;
}

Eigen::VectorXd default_home(const KinematicChain& chain) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(chain.dof());
  const auto names = chain.active_joint_names();
  if (chain.dof() == 7 && names[0] == "panda_joint1") q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  if (chain.dof() == 6 && names[0] == "shoulder_pan_joint") q << 0, -1.571, 1.571, -1.571, -1.571, 0;
  return q.cwiseMax(chain.lower()).cwiseMin(chain.upper());
}

nlohmann::json ToolSummary::to_json() const {
  nlohmann::json j = {
      {"name", name}, {"triangles", triangles}, {"safety_distance_m", safety_distance_m}, {"output", output}};
  if (!urdf.empty()) {
    j["urdf"] = urdf;
    j["flange_link"] = flange_link;
  }
  return j;
}

std::string ToolSummary::brief_report() const {
  return fmt::format(
      "tool '{}': {} triangles, collision mesh grown by {:.4f} m; wrote {}/{{tool.yaml, visual.stl, "
      "collision.stl{}}}\n",
      name, triangles, safety_distance_m, output, urdf.empty() ? "" : ", " + urdf);
}

}  // namespace metrobot::pipelines
