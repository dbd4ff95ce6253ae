#include "metrobot/pipelines/campaign_plan.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/motion_planner.hpp"
#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/robot/kinematics.hpp"

using nlohmann::json;

namespace metrobot::pipelines {

namespace {

json vec_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Eigen::VectorXd vec_of(const json& j) {
  const auto v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), Eigen::Index(v.size()));
}

json summary_of(const PlanRequest& r, const CampaignPlan& plan, int reachable) {
  json s = {
      {"trajectory", r.trajectory}, {"waypoints", plan.waypoints.size()}, {"reachable", reachable}, {"seed", r.seed}};
  if (!r.trajectory_summary.empty()) s["acoustic_mesh"] = r.trajectory_summary;
  return s;
}

/// Measurement poses: reachability and paths chunk by chunk, each chunk from
/// the last reachable target, the prefix an earlier run planned kept.
void plan_poses(const PlanRequest& r, const plan::CollisionWorld& world, PlanCheckpoint* checkpoint,
                CampaignPlan& plan) {
  const auto& poses = r.poses;
  if (!r.plan_paths) {
    for (const auto& p : poses) {
      PlannedWaypoint w;
      w.id = p.id;
      w.T_base_tool = p.T_base_sensor;
      plan.waypoints.push_back(std::move(w));
    }
    return;
  }
  plan::TrajectoryPlanOptions po;
  po.seed = r.seed;
  po.planner.seed = r.seed;
  Eigen::VectorXd prev = r.home;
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
    po.seed = r.seed + b;  // the whole plan in one chunk: the campaign seed itself
    po.planner.seed = r.seed + b;
    const auto tp = plan::plan_trajectory(r.chain, world, sub, prev, po);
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
  plan.summary = summary_of(r, plan, reachable);
}

/// Joint targets: the limits, then a collision-checked path (straight when
/// valid, else OMPL) from the previous reachable target.
void plan_targets(const PlanRequest& r, const plan::CollisionWorld& world, CampaignPlan& plan) {
  plan::PlannerOptions options;
  options.seed = r.seed;
  plan::MotionPlanner planner(r.chain, world, options);
  Eigen::VectorXd prev = r.home;
  int reachable = 0;
  for (size_t i = 0; i < r.joint_targets.size(); ++i) {
    PlannedWaypoint w;
    w.id = static_cast<int>(i);
    w.q = r.joint_targets[i];
    w.T_base_tool = forward_kinematics(r.chain, w.q);
    if (!r.chain.within_limits(w.q)) {
      w.reason = "limits: joint target outside the joint limits";
    } else if (r.plan_paths) {
      const plan::PlannedPath p = planner.plan(prev, w.q);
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
  plan.summary = summary_of(r, plan, reachable);
  plan.summary.erase("acoustic_mesh");
}

}  // namespace

CampaignPlan plan_campaign(const PlanRequest& r, PlanCheckpoint* checkpoint) {
  MB_DEMAND(r.home.size() == r.chain.dof(), "plan_campaign: home has the chain's dof");
  CampaignPlan plan;
  plan.robot_urdf = r.robot_urdf;
  plan.tool_link = r.tool_link;
  plan.true_robot_urdf = r.true_robot_urdf;
  plan.dof = r.chain.dof();
  plan.home = r.home;
  const plan::CollisionWorld world(r.model, r.chain, r.cell);
  plan::Contact contact;
  if (world.in_collision(r.home, &contact))
    throw InputError("", 0, "robot.home", "the start configuration collides: " + contact.describe());
  if (r.trajectory == "joints")
    plan_targets(r, world, plan);
  else
    plan_poses(r, world, checkpoint, plan);
  return plan;
}

void check_joint_units(const KinematicChain& chain, const Eigen::VectorXd& q, const std::string& field) {
  const double tol = 0.01;
  bool outside = false, fits_as_degrees = true, beyond_turn = false;
  for (int i = 0; i < chain.dof(); ++i) {
    const double v = q[i];
    if (!std::isfinite(v))
      throw InputError("", 0, field, fmt::format("joint {} is not a finite number (rad)", i + 1), fmt::format("{}", v));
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
      throw InputError("", 0, field,
                       fmt::format("joint {} is outside the limits [{:.4f}, {:.4f}] of joint '{}' (joints are in "
                                   "rad; degrees given?)",
                                   i + 1, j.lower, j.upper, j.name),
                       fmt::format("{}", q[i]));
  }
}

json waypoint_to_json(const PlannedWaypoint& w) {
  json path = json::array();
  for (const auto& q : w.path) path.push_back(vec_json(q));
  const Eigen::Matrix4d T = w.T_base_tool.matrix();
  std::vector<double> t(16);
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) t[4 * r + k] = T(r, k);
  return {{"id", w.id},         {"reachable", w.reachable}, {"reason", w.reason},
          {"q", vec_json(w.q)}, {"T_base_tool", t},         {"path", path}};
}

PlannedWaypoint waypoint_from_json(const json& w) {
  PlannedWaypoint pw;
  pw.id = w.at("id").get<int>();
  pw.reachable = w.at("reachable").get<bool>();
  pw.reason = w.at("reason").get<std::string>();
  pw.q = vec_of(w.at("q"));
  const auto t = w.at("T_base_tool").get<std::vector<double>>();
  if (t.size() != 16) throw std::invalid_argument("T_base_tool must have 16 entries");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) T(r, k) = t[4 * r + k];
  pw.T_base_tool.matrix() = T;
  for (const auto& q : w.at("path")) pw.path.push_back(vec_of(q));
  return pw;
}

json plan_to_json(const CampaignPlan& p) {
  json wps = json::array();
  for (const auto& w : p.waypoints) wps.push_back(waypoint_to_json(w));
  json j = {{"robot_urdf", p.robot_urdf}, {"tool_link", p.tool_link}, {"dof", p.dof},
            {"home", vec_json(p.home)},   {"waypoints", wps},         {"summary", p.summary}};
  if (!p.true_robot_urdf.empty()) {
    j["true_robot_urdf"] = p.true_robot_urdf;
    j["model_error"] = {
        {"translation_m", p.model_error_m}, {"rotation_rad", p.model_error_rad}, {"source", p.model_error_source}};
  }
  return j;
}

CampaignPlan plan_from_json(const json& j) {
  CampaignPlan p;
  p.robot_urdf = j.at("robot_urdf").get<std::string>();
  p.tool_link = j.at("tool_link").get<std::string>();
  p.true_robot_urdf = j.value("true_robot_urdf", std::string());
  if (j.contains("model_error")) {
    p.model_error_m = j["model_error"].at("translation_m").get<double>();
    p.model_error_rad = j["model_error"].at("rotation_rad").get<double>();
    p.model_error_source = j["model_error"].at("source").get<std::string>();
  }
  p.dof = j.at("dof").get<int>();
  p.home = vec_of(j.at("home"));
  p.summary = j.at("summary");
  for (const auto& w : j.at("waypoints")) p.waypoints.push_back(waypoint_from_json(w));
  return p;
}

json partial_plan_to_json(const std::string& inputs_hash, const std::vector<PlannedWaypoint>& done) {
  json wps = json::array();
  for (const auto& w : done) wps.push_back(waypoint_to_json(w));
  return {{"inputs_hash", inputs_hash}, {"waypoints", wps}, {"sha256", sha256_hex(wps.dump())}};
}

std::vector<PlannedWaypoint> partial_plan_from_json(const json& j, const std::string& inputs_hash, std::string& why) {
  try {
    if (j.at("inputs_hash") != inputs_hash || sha256_hex(j.at("waypoints").dump()) != j.at("sha256")) {
      why = "for other inputs or corrupt";
      return {};
    }
    std::vector<PlannedWaypoint> out;
    for (const auto& w : j.at("waypoints")) out.push_back(waypoint_from_json(w));
    return out;
  } catch (const std::exception& e) {
    why = std::string("unreadable: ") + e.what();
    return {};
  }
}

}  // namespace metrobot::pipelines
