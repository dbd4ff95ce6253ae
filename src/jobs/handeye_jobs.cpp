#include "metrobot/jobs/handeye_jobs.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/handeye/pose_io.hpp"
#include "metrobot/jobs/common.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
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

json result_json(const handeye::HandEyeResult& r, const handeye::SolveOptions& o) {
  json j;
  j["metrobot"] = version_string();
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
    json cov = json::array();
    for (int i = 0; i < 12; ++i) {
      json row = json::array();
      for (int k = 0; k < 12; ++k) row.push_back(r.covariance(i, k));
      cov.push_back(row);
    }
    j["covariance"] = cov;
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
  j["options"] = {{"mode", handeye::mode_name(o.mode)},
                  {"method", o.method},
                  {"noise", noise_json(o.noise)},
                  {"loss", o.loss},
                  {"loss_scale", o.loss_scale},
                  {"max_iterations", o.max_iterations},
                  {"min_rotation_rad", o.min_rotation_rad},
                  {"min_axis_spread_rad", o.min_axis_spread_rad},
                  {"max_pair_angle_rad", o.max_pair_angle_rad},
                  {"max_rotation_mismatch_rad", o.max_rotation_mismatch_rad},
                  {"max_sigma0", o.max_sigma0}};
  return j;
}

// The CLI flag of an option field (errors name what the user typed, not our members).
std::string flag_of(const std::string& field) {
  static const std::map<std::string, std::string> flags = {
      {"latitudes_rad", "--latitudes"},
      {"azimuths", "--azimuths"},
      {"azimuth_offset_rad", "--azimuth-offset"},
      {"radius_m", "--radius"},
      {"rolls_rad", "--rolls"},
      {"tilt_rad", "--tilt"},
      {"camera_rotation_rad", "--sigma-camera-rotation"},
      {"camera_translation_m", "--sigma-camera-translation"},
      {"robot_rotation_rad", "--sigma-robot-rotation"},
      {"robot_translation_m", "--sigma-robot-translation"},
      {"method", "--method"},
      {"loss", "--loss"},
      {"loss_scale", "--loss-scale"},
      {"min_axis_spread_rad", "--min-axis-spread"},
      {"max_sigma0", "--max-sigma0"}};
  const auto it = flags.find(field);
  return it == flags.end() ? field : it->second;
}

template <class F>
void with_flag_names(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    throw InputError("", 0, flag_of(e.field()), e.message(), e.value());
  }
}

// Median, 95th percentile and maximum of a sample.
json distribution_json(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double x = p * double(v.size() - 1);
    const size_t i = size_t(std::floor(x));
    const double f = x - double(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v.back();
  };
  return {{"median", q(0.5)}, {"p95", q(0.95)}, {"max", v.back()}};
}

json error_json(const Iso3& est, const Iso3& truth) {
  const auto e = handeye::pose_error(est, truth);
  return {{"rotation_rad", e.rotation_rad}, {"translation_m", e.translation_m}};
}

}  // namespace

json run_handeye_solve(const HandeyeSolveJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output JSON path is required");
  std::error_code ec;
  if (fs::is_directory(job.output, ec)) throw InputError("", 0, "--output", "is a directory; give a JSON file", job.output);
  with_flag_names([&] { job.solve.validate(); });
  handeye::PoseData data = handeye::read_pose_data(job.robot_poses, job.camera_poses);
  const handeye::HandEyeResult r = handeye::solve_hand_eye(data, job.solve);
  json j = result_json(r, job.solve);
  j["robot_poses"] = fs::absolute(job.robot_poses).string();
  j["camera_poses"] = fs::absolute(job.camera_poses).string();
  j["brief_report"] = r.brief_report();
  write_file_atomic(job.output, j.dump(2) + "\n");
  return j;
}

json run_handeye_simulate(const HandeyeSimulateJob& job) {
  OutputSet out(job.output);
  with_flag_names([&] { job.simulation.validate(); });
  if (job.trials < 1 || job.trials > 100000)
    throw InputError("", 0, "--trials", "must be in [1, 100000]", std::to_string(job.trials));
  handeye::SolveOptions so = job.solve;
  so.mode = job.simulation.mode;
  if (job.evaluate) {
    // The evaluation weighs with the simulated noise (camera sigmas must be > 0).
    so.noise = job.simulation.noise;
    with_flag_names([&] { so.validate(); });
  }
  const std::string xn = handeye::x_name(job.simulation.mode), zn = handeye::z_name(job.simulation.mode);
  json eval = json::array();
  const char* methods[] = {"park", "daniilidis", "shah", "refined"};
  std::map<std::string, std::array<std::vector<double>, 4>> errors;  // method -> X t, X r, Z t, Z r
  for (int k = 0; k < job.trials; ++k) {
    const unsigned long seed = job.seed + static_cast<unsigned long>(k);
    Rng rng(seed);
    const handeye::SimulatedData s = handeye::simulate_half_sphere(job.simulation, rng);
    const std::string dir = job.trials == 1 ? "" : fmt::format("trial_{:03d}/", k);
    out.add(dir + "robot_poses.csv", handeye::format_pose_csv(s.measured.T_base_flange));
    out.add(dir + "camera_poses.csv", handeye::format_pose_csv(s.measured.T_camera_target));
    json t;
    t["metrobot"] = version_string();
    t["comment"] = "simulated half-sphere hand-eye data: robot_poses.csv holds T_base_flange, camera_poses.csv "
                   "T_camera_target (x,y,z m, quaternion qx,qy,qz,qw Hamilton, scalar last)";
    t["seed"] = seed;
    t["mode"] = handeye::mode_name(job.simulation.mode);
    t[xn] = to_rows(s.X);
    t[zn] = to_rows(s.Z);
    t["latitudes_rad"] = job.simulation.latitudes_rad;
    t["azimuths"] = job.simulation.azimuths;
    t["azimuth_offset_rad"] = job.simulation.azimuth_offset_rad;
    t["radius_m"] = job.simulation.radius_m;
    t["rolls_rad"] = job.simulation.rolls_rad;
    t["roll_mode"] = job.simulation.cycle_rolls ? "cycle" : "repeat";
    t["tilt_rad"] = job.simulation.tilt_rad;
    t["noise"] = noise_json(job.simulation.noise);
    t["poses"] = s.measured.T_base_flange.size();
    out.add(dir + "truth.json", t.dump(2) + "\n");
    if (!job.evaluate) continue;
    json e = {{"trial", k}, {"seed", seed}};
    for (const char* m : methods) {
      so.method = m;
      const auto t0 = std::chrono::steady_clock::now();
      const handeye::HandEyeResult r = handeye::solve_hand_eye(s.measured, so);
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      json mj = {{"X", error_json(r.X, s.X)}, {"Z", error_json(r.Z, s.Z)}, {"time_s", dt}};
      auto& es = errors[m];
      es[0].push_back(mj["X"]["translation_m"].get<double>());
      es[1].push_back(mj["X"]["rotation_rad"].get<double>());
      es[2].push_back(mj["Z"]["translation_m"].get<double>());
      es[3].push_back(mj["Z"]["rotation_rad"].get<double>());
      if (r.has_covariance) {
        mj["std_X"] = std_json(r.std_X);
        mj["std_Z"] = std_json(r.std_Z);
        mj["sigma0"] = r.sigma0;
        mj["motion_consistency"] = stats_json(r.motion_consistency);
      }
      e[m] = mj;
    }
    eval.push_back(e);
  }
  json summary = {{"metrobot", version_string()}, {"seed", job.seed},   {"trials", job.trials},
                  {"mode", handeye::mode_name(job.simulation.mode)},   {"output", job.output},
                  {"x_name", xn},                 {"z_name", zn}};
  if (job.evaluate) {
    json ej = summary;
    ej["note"] = "true errors of X and Z per trial and method: rotation angle (rad), translation distance (m)";
    json dist = json::object();
    for (const char* m : methods) {
      const auto& es = errors[m];
      dist[m] = {{"X", {{"translation_m", distribution_json(es[0])}, {"rotation_rad", distribution_json(es[1])}}},
                 {"Z", {{"translation_m", distribution_json(es[2])}, {"rotation_rad", distribution_json(es[3])}}}};
    }
    ej["summary"] = dist;
    ej["summary_note"] = "median, 95th percentile (linear interpolation) and maximum over the trials of the true errors";
    ej["results"] = eval;
    summary["error_summary"] = dist;
    out.add("evaluation.json", ej.dump(1) + "\n");
    summary["evaluation"] = out.path("evaluation.json");
  }
  out.commit();
  return summary;
}

}  // namespace metrobot::jobs
