#include "metrobot/pipelines/characterize_coverage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/parallel.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/report/svg.hpp"

namespace metrobot::pipelines {

TriMesh grown_mesh(const TriMesh& mesh, double distance_m) {
  MB_EXPECT(std::isfinite(distance_m) && distance_m >= 0, "grown_mesh: distance must be finite and >= 0");
  const size_t nv = mesh.vertices_m.size();
  std::vector<Vec3> normal(nv, Vec3::Zero());
  std::vector<std::vector<Vec3>> faces(nv);
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices_m[size_t(t[0])];
    const Vec3 n2 = (mesh.vertices_m[size_t(t[1])] - a).cross(mesh.vertices_m[size_t(t[2])] - a);  // 2 x area
    if (n2.norm() <= 0) continue;
    for (int c : t) {
      normal[size_t(c)] += n2;
      faces[size_t(c)].push_back(n2.normalized());
    }
  }
  TriMesh out = mesh;
  for (size_t v = 0; v < nv; ++v) {
    if (faces[v].empty() || normal[v].norm() <= 0) continue;
    const Vec3 n = normal[v].normalized();
    double cmin = 1;
    for (const Vec3& f : faces[v]) cmin = std::min(cmin, n.dot(f));
    const double len = cmin > 1.0 / 3.0 ? distance_m / cmin : 3 * distance_m;
    out.vertices_m[v] += len * n;
  }
  return out;
}

void CoverageRequest::validate() const {
  MB_EXPECT(robot != nullptr && chain != nullptr, "CoverageRequest: robot and chain are required");
  if (!(std::isfinite(safety_distance_m) && safety_distance_m >= 0))
    throw InputError("", 0, "safety_distance_m", "must be finite and >= 0 (m)", fmt::format("{}", safety_distance_m));
  if (candidate_angles_rad.empty()) throw InputError("", 0, "candidate_angles_rad", "at least one angle is needed");
  for (double a : candidate_angles_rad)
    if (!std::isfinite(a))
      throw InputError("", 0, "candidate_angles_rad", "must be finite (rad)", fmt::format("{}", a));
  if (poses.empty()) throw InputError("", 0, "poses", "no measurement point");
  if (object_base.triangles.empty()) throw InputError("", 0, "object_base", "the scanned object mesh is empty");
  turntable.validate();
  coverage.validate();
  reach.validate();
  collision.validate();
}

namespace {

/// The reachability of every pose turned to `angle` with the grown object turned with it.
std::vector<plan::WaypointResult> reach_at(const CoverageRequest& r, const TriMesh& grown, double angle,
                                           const Eigen::VectorXd& home, unsigned long seed) {
  const Iso3 T = r.turntable.rotation(angle);
  plan::Environment env = r.cell;
  plan::CellObject obj;
  obj.name = "scanned object";
  obj.type = plan::CellObject::Type::Mesh;
  obj.mesh = grown;
  for (Vec3& v : obj.mesh.vertices_m) v = T * v;
  env.objects.push_back(std::move(obj));
  const plan::CollisionWorld world(*r.robot, *r.chain, env, r.tool, r.collision);
  const plan::ReachabilityChecker checker(*r.chain, world, r.reach);
  // Every point from the same start, on its own seeded stream: its verdict
  // depends neither on the points before it nor on the threads.
  std::vector<plan::WaypointResult> out(r.poses.size());
  parallel_for(int(r.poses.size()), r.threads, [&](int i, int) {
    Rng rng(seed * 1000003ul + 7919ul * (size_t(i) + 1));
    plan::MeasurementPose p = r.poses[size_t(i)];
    p.T_base_sensor = T * p.T_base_sensor;
    out[size_t(i)] = checker.check(p, home, rng);
    out[size_t(i)].id = i;
  });
  return out;
}

}  // namespace

CoverageStage plan_measurement_coverage(const CoverageRequest& r) {
  r.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const TriMesh grown = grown_mesh(r.object_base, r.safety_distance_m);
  const Eigen::VectorXd home =
      r.home.size() == r.chain->dof() ? r.home : Eigen::VectorXd(0.5 * (r.chain->lower() + r.chain->upper()));
  int done = 0;
  const int n = int(r.poses.size());
  const plan::ReachAtAngle reach = [&](double angle) {
    const auto k = size_t(std::find(r.candidate_angles_rad.begin(), r.candidate_angles_rad.end(), angle) -
                          r.candidate_angles_rad.begin());
    auto res = reach_at(r, grown, angle, home, r.seed + 101 * k);
    const auto ok = std::count_if(res.begin(), res.end(),
                                  [](const plan::WaypointResult& w) { return w.verdict == plan::Verdict::Reachable; });
    spdlog::info("coverage: turntable at {:.0f} deg: {} of {} points reachable ({}/{} angles)", angle * 180 / M_PI, ok,
                 n, ++done, r.candidate_angles_rad.size());
    return res;
  };
  CoverageStage s;
  s.plan = plan::plan_coverage(n, r.candidate_angles_rad, reach, r.coverage, r.use_all);
  s.points = n;
  s.safety_distance_m = r.safety_distance_m;
  const size_t m = s.plan.setups.size();
  s.setup_points.resize(m);
  s.setup_poses.resize(m);
  s.setup_configurations.resize(m);
  for (int k : s.plan.setups) s.setup_angles_rad.push_back(r.candidate_angles_rad[size_t(k)]);
  for (int i = 0; i < n; ++i) {
    const int j = s.plan.setup_of_point[size_t(i)];
    if (j < 0) {
      s.unreachable.push_back(i);
      continue;
    }
    const int cand = s.plan.setups[size_t(j)];
    plan::MeasurementPose p = r.poses[size_t(i)];
    p.T_base_sensor = r.turntable.rotation(s.setup_angles_rad[size_t(j)]) * p.T_base_sensor;
    s.setup_points[size_t(j)].push_back(i);
    s.setup_poses[size_t(j)].push_back(p);
    s.setup_configurations[size_t(j)].push_back(s.plan.reach[size_t(cand)][size_t(i)].q);
  }
  s.time_s = seconds_since(t0);
  return s;
}

nlohmann::json CoverageStage::to_json() const {
  nlohmann::json setups = nlohmann::json::array();
  for (size_t j = 0; j < setup_angles_rad.size(); ++j)
    setups.push_back({{"angle_deg", setup_angles_rad[j] * 180 / M_PI}, {"points", setup_points[j].size()}});
  nlohmann::json cands = nlohmann::json::array();
  for (double a : plan.candidate_angles_rad) cands.push_back(a * 180 / M_PI);
  nlohmann::json un = nlohmann::json::array();
  for (int i : unreachable) un.push_back({{"point", i}, {"reason", plan.reason_unreachable[size_t(i)]}});
  return {{"points", points},
          {"covered", plan.covered},
          {"coverage", plan.coverage},
          {"coverable", plan.coverable},
          {"candidates_deg", cands},
          {"setups", setups},
          {"safety_distance_m", safety_distance_m},
          {"unreachable", un},
          {"time_s", time_s}};
}

std::string CoverageStage::brief_report() const {
  std::string s = fmt::format("coverage: {} of {} points ({:.1f} %) from {} set-up(s):", plan.covered, points,
                              100 * plan.coverage, setup_angles_rad.size());
  for (size_t j = 0; j < setup_angles_rad.size(); ++j)
    s += fmt::format(" {:.0f} deg {} points{}", setup_angles_rad[j] * 180 / M_PI, setup_points[j].size(),
                     j + 1 < setup_angles_rad.size() ? "," : "");
  if (plan.coverable > plan.covered)
    s += fmt::format("; all {} candidate angles would cover {}", plan.candidate_angles_rad.size(), plan.coverable);
  s += fmt::format("; {:.1f} s\n", time_s);
  return s;
}

namespace {

/// The object's vertices and the points by set-up (unreachable ones apart), in coordinates a and b.
std::vector<report::Series> view(const CoverageStage& st, const std::vector<plan::MeasurementPose>& poses,
                                 const TriMesh& object, int a, int b) {
  static const char* palette[] = {"#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#17becf", "#8c564b"};
  std::vector<report::Series> series;
  report::Series hull{"object (scanned)", {}, {}, "#bbbbbb", true, false};
  for (const Vec3& v : object.vertices_m) {
    hull.x.push_back(v[a]);
    hull.y.push_back(v[b]);
  }
  series.push_back(hull);
  for (size_t j = 0; j < st.setup_points.size(); ++j) {
    report::Series s{
        fmt::format("set-up {:.0f} deg ({})", st.setup_angles_rad[j] * 180 / M_PI, st.setup_points[j].size()),
        {},
        {},
        palette[j % 6],
        true,
        false};
    for (int i : st.setup_points[j]) {
      s.x.push_back(poses[size_t(i)].T_base_sensor.translation()[a]);
      s.y.push_back(poses[size_t(i)].T_base_sensor.translation()[b]);
    }
    series.push_back(s);
  }
  report::Series un{fmt::format("unreachable ({})", st.unreachable.size()), {}, {}, "#d62728", true, false};
  for (int i : st.unreachable) {
    un.x.push_back(poses[size_t(i)].T_base_sensor.translation()[a]);
    un.y.push_back(poses[size_t(i)].T_base_sensor.translation()[b]);
  }
  series.push_back(un);
  return series;
}

}  // namespace

std::string coverage_svg(const CoverageStage& stage, const std::vector<plan::MeasurementPose>& poses,
                         const TriMesh& object_base) {
  MB_EXPECT(poses.size() == size_t(stage.points), "coverage_svg: one pose per point of the stage");
  return report::top_and_side_views([&](int a, int b) { return view(stage, poses, object_base, a, b); },
                                    "base frame, turntable at 0");
}

}  // namespace metrobot::pipelines
