// solve_hand_eye(): option and data checks, the closed forms, the refinement.
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/handeye/handeye.hpp"

namespace metrobot::handeye {

void NoiseModel::validate() const {
  auto positive = [](double v, const char* field, const char* unit) {
    if (!(v > 0 && std::isfinite(v)))
      throw InputError("", 0, field, fmt::format("must be a positive standard deviation ({})", unit),
                       fmt::format("{}", v));
  };
  auto non_negative = [](double v, const char* field, const char* unit) {
    if (!(v >= 0 && std::isfinite(v)))
      throw InputError("", 0, field, fmt::format("must be a standard deviation >= 0 ({})", unit), fmt::format("{}", v));
  };
  positive(camera_rotation_rad, "camera_rotation_rad", "rad");
  positive(camera_translation_m, "camera_translation_m", "m");
  non_negative(robot_rotation_rad, "robot_rotation_rad", "rad");
  non_negative(robot_translation_m, "robot_translation_m", "m");
}

namespace {
constexpr std::pair<Method, const char*> kMethods[] = {
    {Method::Park, "park"}, {Method::Daniilidis, "daniilidis"}, {Method::Shah, "shah"}, {Method::Refined, "refined"}};
}  // namespace

const char* to_string(Method m) {
  for (const auto& [v, n] : kMethods)
    if (v == m) return n;
  return "unknown";
}

std::vector<std::string> method_names() {
  std::vector<std::string> out;
  for (const auto& [v, n] : kMethods) out.push_back(n);
  return out;
}

Method method_from_string(const std::string& name, const std::string& field) {
  for (const auto& [v, n] : kMethods)
    if (name == n) return v;
  throw InputError(
      "", 0, field,
      "unknown hand-eye method (expected park, daniilidis, shah or refined)" + did_you_mean(name, method_names()),
      name);
}

void SolveOptions::validate() const {
  if (!(loss_scale > 0 && std::isfinite(loss_scale)))
    throw InputError("", 0, "loss_scale", "must be > 0 (in sigmas)", fmt::format("{}", loss_scale));
  if (max_iterations < 1) throw InputError("", 0, "max_iterations", "must be >= 1", std::to_string(max_iterations));
  if (!(min_rotation_rad > 0 && min_rotation_rad < 1))
    throw InputError("", 0, "min_rotation_rad", "must be in (0, 1) rad", fmt::format("{}", min_rotation_rad));
  if (!(min_axis_spread_rad > 0 && min_axis_spread_rad < 0.5))
    throw InputError("", 0, "min_axis_spread_rad", "must be in (0, 0.5) rad", fmt::format("{}", min_axis_spread_rad));
  if (!(max_pair_angle_rad > min_rotation_rad && max_pair_angle_rad <= M_PI))
    throw InputError("", 0, "max_pair_angle_rad", "must be in (min_rotation_rad, pi]",
                     fmt::format("{}", max_pair_angle_rad));
  if (!(max_rotation_mismatch_rad > 0))
    throw InputError("", 0, "max_rotation_mismatch_rad", "must be > 0 rad",
                     fmt::format("{}", max_rotation_mismatch_rad));
  if (!(max_sigma0 == 0 || (max_sigma0 >= 1 && std::isfinite(max_sigma0))))
    throw InputError("", 0, "max_sigma0", "must be >= 1 (times the noise model) or 0 (no check)",
                     fmt::format("{}", max_sigma0));
  noise.validate();
}

namespace {

// The rotation of a pose whose quaternion was written w,x,y,z but read as
// x,y,z,w (the file's qx..qw columns held w, x, y, z).
Iso3 scalar_first_reread(const Iso3& T) {
  const Eigen::Quaterniond q_read(T.linear());
  Iso3 out = T;
  out.linear() = Eigen::Quaterniond(q_read.x(), q_read.y(), q_read.z(), q_read.w()).normalized().toRotationMatrix();
  return out;
}

// Residuals far beyond the noise model: try the mistakes a user makes most
// (the other frame convention, quaternions scalar first in either file) and
// name those that fit, then refuse.
[[noreturn]] void refuse_misfit(const PoseData& data, const SolveOptions& o, const HandEyeResult& res) {
  struct Variant {
    const char* what;
    bool flip_mode, robot_wxyz, camera_wxyz;
  };
  // In the order of how likely the mistake is (one export tool writes both
  // files, so both quaternion orders are wrong together); a symmetric pose set
  // can fit more than one variant: the first that fits is named as the cause.
  const Variant variants[] = {
      {"the other frame convention", true, false, false},
      {"both files' quaternions read as w,x,y,z", false, true, true},
      {"the robot file's quaternions read as w,x,y,z", false, true, false},
      {"the camera file's quaternions read as w,x,y,z", false, false, true},
      {"the other frame convention and both files' quaternions read as w,x,y,z", true, true, true},
      {"the other frame convention and the robot file's quaternions read as w,x,y,z", true, true, false},
      {"the other frame convention and the camera file's quaternions read as w,x,y,z", true, false, true}};
  std::string fits, also;
  for (const Variant& v : variants) {
    PoseData d = data;
    if (v.robot_wxyz)
      for (Iso3& T : d.T_base_flange) T = scalar_first_reread(T);
    if (v.camera_wxyz)
      for (Iso3& T : d.T_camera_target) T = scalar_first_reread(T);
    SolveOptions o2 = o;
    o2.max_sigma0 = 0;
    if (v.flip_mode) o2.mode = o.mode == Mode::EyeInHand ? Mode::EyeToHand : Mode::EyeInHand;
    try {
      const HandEyeResult r = solve_hand_eye(d, o2);
      if (r.dof > 0 && r.sigma0 <= o.max_sigma0 / 2 && !fits.empty()) {
        also += fmt::format("{}{} ({:.1f}x)", also.empty() ? "" : "; ", v.what, r.sigma0);
      } else if (r.dof > 0 && r.sigma0 <= o.max_sigma0 / 2) {
        std::string fix;
        if (v.flip_mode)
          fix = o.mode == Mode::EyeInHand ? "add --eye-to-hand (camera fixed in the cell, target on the flange)"
                                          : "drop --eye-to-hand (camera on the flange, target fixed in the cell)";
        if (v.robot_wxyz || v.camera_wxyz)
          fix += std::string(fix.empty() ? "" : " and ") + "write the quaternions of " +
                 (v.robot_wxyz && v.camera_wxyz ? "both files"
                  : v.robot_wxyz                ? data.robot_source
                                                : data.camera_source) +
                 " scalar last (x,y,z,qx,qy,qz,qw)";
        fits = fmt::format("with {} the residuals are {:.1f}x the noise model. Likely fix: {}", v.what, r.sigma0, fix);
      }
    } catch (const InputError&) {
      // This variant is degenerate or inconsistent too: not the cause.
    }
  }
  std::string msg = fmt::format(
      "residuals are {:.1f}x the noise model (sigma0, refused above {:g}): these poses do not fit one rigid "
      "hand-eye transform, so no result is written.",
      res.sigma0, o.max_sigma0);
  if (!fits.empty()) {
    msg += " Tried on your data: " + fits + ".";
    if (!also.empty()) msg += " (Equally consistent, less likely: " + also + ".)";
  } else
    msg += fmt::format(
        " Likely causes: the frame convention ({}; --eye-to-hand for a camera fixed in the cell; robot rows must be "
        "T_base_flange, camera rows T_camera_target, not their inverses), the quaternion order (both files need "
        "x,y,z,qx,qy,qz,qw, scalar last), the pose pairing (row i of both files must be the same station), or "
        "--sigma-* far smaller than the real noise.",
        mode_name(o.mode));
  throw InputError(data.robot_source, 0, "poses", msg);
}

// Whitened cost of a candidate on the absolute poses (to rank the closed forms).
double candidate_cost(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const ClosedFormResult& c,
                      const NoiseModel& n) {
  if (!c.ok) return std::numeric_limits<double>::infinity();
  const ResidualStats s = pose_residual_stats(P, C, c.X, c.Z);
  const double r = 1e-3 * s.rotation_rms_mrad / n.camera_rotation_rad;
  const double t = 1e-3 * s.translation_rms_mm / n.camera_translation_m;
  const double cost = r * r + t * t;
  return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
}

}  // namespace

HandEyeResult solve_hand_eye(const PoseData& data, const SolveOptions& o) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < data.T_base_flange.size(); ++i)
    if (!data.T_base_flange[i].matrix().allFinite())
      throw InputError(data.robot_source, i < data.robot_lines.size() ? data.robot_lines[i] : 0, "x,y,z,qx,qy,qz,qw",
                       "non-finite pose");
  for (size_t i = 0; i < data.T_camera_target.size(); ++i)
    if (!data.T_camera_target[i].matrix().allFinite())
      throw InputError(data.camera_source, i < data.camera_lines.size() ? data.camera_lines[i] : 0, "x,y,z,qx,qy,qz,qw",
                       "non-finite pose");
  const std::vector<Iso3> P = robot_side(data.T_base_flange, o.mode);
  const std::vector<Iso3>& C = data.T_camera_target;

  HandEyeResult res;
  res.mode = o.mode;
  res.method = to_string(o.method);
  res.conditioning = check_conditioning(P, C, o);
  if (!res.conditioning.ok) {
    // A count mismatch is the camera file's fault; everything else is about the robot motions.
    const bool mismatch = data.T_base_flange.size() != data.T_camera_target.size();
    const std::string& file = mismatch ? data.camera_source : data.robot_source;
    const std::vector<int>& lines = mismatch ? data.camera_lines : data.robot_lines;
    const bool count_problem = res.conditioning.n_poses < 3 || mismatch;
    const int line = count_problem && !lines.empty() ? lines.back() : 0;
    std::string where;
    if (!count_problem && lines.size() >= 2) where = fmt::format(" [rows at lines {}-{}]", lines.front(), lines.back());
    throw InputError(file, line, res.conditioning.field, res.conditioning.reason + where);
  }

  ClosedFormResult cf;
  if (o.method == Method::Park) cf = solve_park(P, C, o);
  if (o.method == Method::Daniilidis) cf = solve_daniilidis(P, C, o);
  if (o.method == Method::Shah) cf = solve_shah(P, C);
  if (o.method == Method::Refined) {
    const ClosedFormResult all[3] = {solve_shah(P, C), solve_park(P, C, o), solve_daniilidis(P, C, o)};
    const char* names[3] = {"shah", "park", "daniilidis"};
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      const double c = candidate_cost(P, C, all[k], o.noise);
      if (c < best) {
        best = c;
        cf = all[k];
        res.initial_method = names[k];
      }
    }
  }
  if (!cf.ok)
    throw InputError(data.robot_source, 0, "poses",
                     fmt::format("the {} closed form failed on these poses: {}", to_string(o.method), cf.message));
  const MotionPairs pairs = make_pairs(P, C, o.min_rotation_rad, o.max_pair_angle_rad);
  if (o.method == Method::Refined) {
    refine(P, C, cf.X, cf.Z, o, res);
  } else {
    res.X = cf.X;
    res.Z = cf.Z;
    res.pose_residuals = pose_residual_stats(P, C, res.X, res.Z);
    noise_model_fit(P, C, res.X, res.Z, o, res);
    res.termination = "closed form";
  }
  if (o.max_sigma0 > 0 && res.dof > 0 && !(res.sigma0 <= o.max_sigma0)) refuse_misfit(data, o, res);
  res.motion_consistency = motion_consistency_stats(pairs, res.X);
  res.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

std::string HandEyeResult::brief_report() const {
  const Vec3 tX = 1e3 * X.translation(), tZ = 1e3 * Z.translation();
  std::string s = fmt::format(
      "hand-eye ({}, method {}{}): {} poses, {} motion pairs, axis spread {:.3f} rad, largest rotation {:.3f} rad\n",
      mode_name(mode), method, initial_method.empty() ? "" : " from " + initial_method, conditioning.n_poses,
      conditioning.n_pairs, conditioning.axis_spread_rad, conditioning.max_rotation_rad);
  s += fmt::format("  {} translation [{:.3f}, {:.3f}, {:.3f}] mm, rotation {:.4f} rad\n", x_name(mode), tX.x(), tX.y(),
                   tX.z(), Eigen::AngleAxisd(X.linear()).angle());
  if (has_covariance)
    s += fmt::format(
        "    std{}: rotation [{:.3f}, {:.3f}, {:.3f}] mrad, translation [{:.3f}, {:.3f}, {:.3f}] mm\n",
        variance_factor > 1 ? fmt::format(" (scaled by the fitted noise, x{:.2f})", std::sqrt(variance_factor)) : "",
        1e3 * std_X[0], 1e3 * std_X[1], 1e3 * std_X[2], 1e3 * std_X[3], 1e3 * std_X[4], 1e3 * std_X[5]);
  s += fmt::format("  {} translation [{:.3f}, {:.3f}, {:.3f}] mm\n", z_name(mode), tZ.x(), tZ.y(), tZ.z());
  if (has_covariance)
    s += fmt::format("    std: rotation [{:.3f}, {:.3f}, {:.3f}] mrad, translation [{:.3f}, {:.3f}, {:.3f}] mm\n",
                     1e3 * std_Z[0], 1e3 * std_Z[1], 1e3 * std_Z[2], 1e3 * std_Z[3], 1e3 * std_Z[4], 1e3 * std_Z[5]);
  s += fmt::format(
      "  pose residuals (camera frame): rotation RMS {:.3f} mrad (max {:.3f}), translation RMS {:.3f} mm "
      "(max {:.3f})\n",
      pose_residuals.rotation_rms_mrad, pose_residuals.rotation_max_mrad, pose_residuals.translation_rms_mm,
      pose_residuals.translation_max_mm);
  if (dof > 0) s += fmt::format("  noise-model fit: chi2 {:.2f} on {} dof, sigma0 {:.3f}\n", chi2, dof, sigma0);
  s += fmt::format(
      "  motion-consistency residual (AX vs XB over pairs; NOT the calibration error): rotation RMS "
      "{:.3f} mrad, translation RMS {:.3f} mm\n",
      motion_consistency.rotation_rms_mrad, motion_consistency.translation_rms_mm);
  if (dof > 0 && sigma0 > 3)
    s += fmt::format(
        "  WARNING: residuals are {:.1f}x the noise model: check the sigmas, the pose conventions "
        "(T_base_flange, T_camera_target) and eye-in-hand vs --eye-to-hand\n",
        sigma0);
  s += fmt::format("  {} ({} iterations{}), {:.2f} ms\n", termination, iterations, converged ? "" : ", NOT converged",
                   1e3 * time_s);
  return s;
}

}  // namespace metrobot::handeye
