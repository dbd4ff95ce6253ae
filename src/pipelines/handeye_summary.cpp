#include "metrobot/pipelines/handeye_summary.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

namespace metrobot::pipelines {

using nlohmann::json;

namespace {

json stats_json(const handeye::ResidualStats& s) {
  return {{"count", s.count},
          {"rotation_rms_mrad", s.rotation_rms_mrad},
          {"rotation_max_mrad", s.rotation_max_mrad},
          {"translation_rms_mm", s.translation_rms_mm},
          {"translation_max_mm", s.translation_max_mm}};
}

json std_json(const handeye::Vec6& s) {
  return {{"rotation_rad", {s[0], s[1], s[2]}}, {"translation_m", {s[3], s[4], s[5]}}};
}

json noise_json(const handeye::NoiseModel& n) {
  return {{"camera_rotation_rad", n.camera_rotation_rad},
          {"camera_translation_m", n.camera_translation_m},
          {"robot_rotation_rad", n.robot_rotation_rad},
          {"robot_translation_m", n.robot_translation_m}};
}

json covariance_json(const handeye::Mat12& c) {
  json cov = json::array();
  for (int i = 0; i < 12; ++i) {
    json row = json::array();
    for (int k = 0; k < 12; ++k) row.push_back(c(i, k));
    cov.push_back(row);
  }
  return cov;
}

json options_json(const handeye::SolveOptions& o) {
  return {{"mode", handeye::mode_name(o.mode)},
          {"method", to_string(o.method)},
          {"noise", noise_json(o.noise)},
          {"loss", to_string(o.loss)},
          {"loss_scale", o.loss_scale},
          {"max_iterations", o.max_iterations},
          {"min_rotation_rad", o.min_rotation_rad},
          {"min_axis_spread_rad", o.min_axis_spread_rad},
          {"max_pair_angle_rad", o.max_pair_angle_rad},
          {"max_rotation_mismatch_rad", o.max_rotation_mismatch_rad},
          {"max_sigma0", o.max_sigma0}};
}

json distribution_json(const Distribution& d) {
  if (d.empty) return nullptr;
  return {{"median", d.median}, {"p95", d.p95}, {"max", d.max}};
}

json error_json(const handeye::PoseError& e) {
  return {{"rotation_rad", e.rotation_rad}, {"translation_m", e.translation_m}};
}

}  // namespace

json HandeyeSolveSummary::to_json() const {
  const handeye::HandEyeResult& r = result;
  json j;
  j["metrobot"] = metrobot;
  j["mode"] = handeye::mode_name(r.mode);
  j["method"] = r.method;
  if (!r.initial_method.empty()) j["initial_method"] = r.initial_method;
  const std::string xn = handeye::x_name(r.mode), zn = handeye::z_name(r.mode);
  j[xn] = to_rows(r.X);
  j[zn] = to_rows(r.Z);
  j["frames_note"] = "T_a_b maps frame-b coordinates to frame a; 4x4 row-major; metres";
  if (r.has_covariance) {
    j[xn + "_std"] = std_json(r.std_X);
    j[zn + "_std"] = std_json(r.std_Z);
    j["covariance"] = covariance_json(r.covariance);
    j["covariance_note"] = fmt::format(
        "order [dw, dt] of {} then of {}; the truth is (Exp(dw) R, t + dt), rad and m, parent-frame axes; "
        "from the noise model times variance_factor = max(1, sigma0^2) (the fitted noise)",
        xn, zn);
    j["variance_factor"] = r.variance_factor;
  } else {
    j[xn + "_std"] = nullptr;
    j["std_note"] = "standard deviations come with the refined method only";
  }
  j["residuals"] = stats_json(r.pose_residuals);
  j["residuals"]["note"] = "camera-frame residuals of every measured camera pose against X^-1 P_i^-1 Z";
  j["residuals"]["chi2"] = r.chi2;
  j["residuals"]["dof"] = r.dof;
  j["residuals"]["sigma0"] = r.sigma0;
  j["motion_consistency"] = stats_json(r.motion_consistency);
  j["motion_consistency"]["note"] =
      "the 'reprojection error' other tools print: A X vs X B over motion pairs; it is NOT the error of X";
  const auto& c = r.conditioning;
  j["conditioning"] = {{"n_poses", c.n_poses},
                       {"n_pairs", c.n_pairs},
                       {"max_rotation_rad", c.max_rotation_rad},
                       {"axis_spread_rad", c.axis_spread_rad},
                       {"rotation_mismatch_rad", c.rotation_mismatch_rad}};
  j["termination"] = r.termination;
  j["converged"] = r.converged;
  j["iterations"] = r.iterations;
  j["time_s"] = r.time_s;
  j["options"] = options_json(options);
  j["robot_poses"] = robot_poses;
  j["camera_poses"] = camera_poses;
  j["brief_report"] = r.brief_report();
  return j;
}

Distribution distribution_of(std::vector<double> v) {
  Distribution d;
  if (v.empty()) return d;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double x = p * double(v.size() - 1);
    const size_t i = size_t(std::floor(x));
    const double f = x - double(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v.back();
  };
  d.empty = false;
  d.median = q(0.5);
  d.p95 = q(0.95);
  d.max = v.back();
  return d;
}

json HandeyeTrial::evaluation_json() const {
  json e = {{"trial", index}, {"seed", seed}};
  for (const Solve& s : solves) {
    json mj = {{"X", error_json(s.X)}, {"Z", error_json(s.Z)}, {"time_s", s.time_s}};
    if (s.result.has_covariance) {
      mj["std_X"] = std_json(s.result.std_X);
      mj["std_Z"] = std_json(s.result.std_Z);
      mj["sigma0"] = s.result.sigma0;
      mj["motion_consistency"] = stats_json(s.result.motion_consistency);
    }
    e[to_string(s.method)] = mj;
  }
  return e;
}

HandeyeSimulateSummary simulate_handeye_trials(const handeye::SimulationOptions& simulation, int trials,
                                               unsigned long seed, bool evaluate, const handeye::SolveOptions& solve) {
  HandeyeSimulateSummary s;
  s.simulation = simulation;
  s.seed = seed;
  s.trials = trials;
  s.evaluated = evaluate;
  s.poses = static_cast<int>(handeye::half_sphere_stations(simulation).size());
  handeye::SolveOptions so = solve;
  so.mode = simulation.mode;
  so.noise = simulation.noise;  // the evaluation weighs with the simulated noise
  std::map<handeye::Method, std::array<std::vector<double>, 4>> errors;
  for (int k = 0; k < trials; ++k) {
    HandeyeTrial t;
    t.index = k;
    t.seed = seed + static_cast<unsigned long>(k);
    Rng rng(t.seed);
    t.data = handeye::simulate_half_sphere(simulation, rng);
    if (evaluate) {
      for (const std::string& name : handeye::method_names()) {
        HandeyeTrial::Solve sv;
        sv.method = so.method = handeye::method_from_string(name);
        const auto t0 = std::chrono::steady_clock::now();
        sv.result = handeye::solve_hand_eye(t.data.measured, so);
        sv.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        sv.X = handeye::pose_error(sv.result.X, t.data.X);
        sv.Z = handeye::pose_error(sv.result.Z, t.data.Z);
        auto& es = errors[sv.method];
        for (int i = 0; i < 4; ++i)
          es[i].push_back(i == 0   ? sv.X.translation_m
                          : i == 1 ? sv.X.rotation_rad
                          : i == 2 ? sv.Z.translation_m
                                   : sv.Z.rotation_rad);
        t.solves.push_back(sv);
      }
    }
    s.results.push_back(std::move(t));
  }
  for (const auto& [m, es] : errors)
    for (int i = 0; i < 4; ++i) s.errors[m][i] = distribution_of(es[i]);
  return s;
}

json HandeyeSimulateSummary::truth_json(int k) const {
  const HandeyeTrial& t = results.at(k);
  const handeye::SimulationOptions& o = simulation;
  json j;
  j["metrobot"] = metrobot;
  j["comment"] =
      "simulated half-sphere hand-eye data: robot_poses.csv holds T_base_flange, camera_poses.csv "
      "T_camera_target (x,y,z m, quaternion qx,qy,qz,qw Hamilton, scalar last)";
  j["seed"] = t.seed;
  j["mode"] = handeye::mode_name(o.mode);
  j[handeye::x_name(o.mode)] = to_rows(t.data.X);
  j[handeye::z_name(o.mode)] = to_rows(t.data.Z);
  j["latitudes_rad"] = o.latitudes_rad;
  j["azimuths"] = o.azimuths;
  j["azimuth_offset_rad"] = o.azimuth_offset_rad;
  j["radius_m"] = o.radius_m;
  j["rolls_rad"] = o.rolls_rad;
  j["roll_mode"] = o.cycle_rolls ? "cycle" : "repeat";
  j["tilt_rad"] = o.tilt_rad;
  j["noise"] = noise_json(o.noise);
  j["poses"] = t.data.measured.T_base_flange.size();
  return j;
}

namespace {
json header_json(const HandeyeSimulateSummary& s) {
  return {{"metrobot", s.metrobot},
          {"seed", s.seed},
          {"trials", s.trials},
          {"mode", handeye::mode_name(s.simulation.mode)},
          {"output", s.output},
          {"x_name", handeye::x_name(s.simulation.mode)},
          {"z_name", handeye::z_name(s.simulation.mode)}};
}
json error_summary_json(const HandeyeSimulateSummary& s) {
  json dist = json::object();
  for (const auto& [m, d] : s.errors)
    dist[to_string(m)] = {
        {"X", {{"translation_m", distribution_json(d[0])}, {"rotation_rad", distribution_json(d[1])}}},
        {"Z", {{"translation_m", distribution_json(d[2])}, {"rotation_rad", distribution_json(d[3])}}}};
  return dist;
}
}  // namespace

json HandeyeSimulateSummary::evaluation_json() const {
  json ej = header_json(*this);
  ej["note"] = "true errors of X and Z per trial and method: rotation angle (rad), translation distance (m)";
  ej["summary"] = error_summary_json(*this);
  ej["summary_note"] = "median, 95th percentile (linear interpolation) and maximum over the trials of the true errors";
  json eval = json::array();
  for (const HandeyeTrial& t : results) eval.push_back(t.evaluation_json());
  ej["results"] = eval;
  return ej;
}

json HandeyeSimulateSummary::to_json() const {
  json j = header_json(*this);
  if (evaluated) {
    j["error_summary"] = error_summary_json(*this);
    j["evaluation"] = evaluation_path;
  }
  return j;
}

std::string HandeyeSimulateSummary::brief_report() const {
  std::string o = fmt::format("simulated {} trial(s) of {} poses ({}, seed {}); wrote {}\n", trials, poses,
                              handeye::mode_name(simulation.mode), seed, output);
  if (!evaluated) return o;
  // True errors of X over the trials, per method (the truth is known here).
  o += fmt::format("true error of {} over {} trial(s): median / 95th percentile / max\n",
                   handeye::x_name(simulation.mode), trials);
  o += fmt::format("  {:<11} {:<26} {}\n", "method", "translation (mm)", "rotation (mrad)");
  auto three = [](const Distribution& d) {
    return fmt::format("{:.3f} / {:.3f} / {:.3f}", 1e3 * d.median, 1e3 * d.p95, 1e3 * d.max);
  };
  for (const std::string& m : handeye::method_names()) {
    const auto& d = errors.at(handeye::method_from_string(m));
    o += fmt::format("  {:<11} {:<26} {}\n", m, three(d[0]), three(d[1]));
  }
  return o;
}

}  // namespace metrobot::pipelines
