// Stages of `scan run`: the simulated world and the hand-eye calibration.
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"
#include "metrobot/pipelines/scan_stages.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/reachability.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/scan_campaign.hpp"

namespace metrobot::pipelines {

Iso3 ScanArm::true_flange(const Eigen::VectorXd& q) const {
  return truth ? Iso3(T_world_truebase * forward_kinematics(*truth, q)) : forward_kinematics(*believed, q);
}
Iso3 ScanArm::believed_flange(const Eigen::VectorXd& q) const { return forward_kinematics(*believed, q); }

ScanWorld make_scan_world(const ScanRunConfig& cfg, const std::string& bunny_path) {
  ScanWorld w;
  w.bunny_path = bunny_path;
  w.object = scan::reference_object(cfg.object, "object.mesh", bunny_path);
  if (cfg.object_size_m > 0) w.object = scan::scaled_to_size(w.object, cfg.object_size_m);
  w.T_base_object = make_transform(cfg.object_xyz, cfg.object_rpy);
  w.object_base = scan::transformed(w.object, w.T_base_object);
  w.scene = std::make_shared<const scan::MeshBvh>(w.object_base);
  w.camera = scan::DepthCameraModel::preset(cfg.camera, "camera.model");
  w.camera.intrinsics.min_range_m = cfg.min_range_m;
  if (cfg.max_range_m > 0) w.camera.intrinsics.max_range_m = cfg.max_range_m;
  w.camera.noise = cfg.camera_noise;
  w.camera.validate();
  w.X_true = make_transform(cfg.handeye_xyz, cfg.handeye_rpy);
  Rng rng_error(cfg.seed * 7 + 1);
  w.X_initial =
      scan::hand_eye_with_error(w.X_true, cfg.handeye_error_translation_m, cfg.handeye_error_rotation_rad, rng_error);
  // The object's centre in the base frame (the trajectory and the calibration target aim at it).
  const scan::MeshStats st = scan::mesh_stats(w.object);
  w.centre = w.T_base_object * (0.5 * (st.lo + st.hi));
  w.stations = cfg.trajectory == ScanTrajectory::Ring
                   ? scan::ring_camera_poses(w.centre, cfg.latitude_rad, cfg.radius_m, cfg.count)
                   : scan::half_sphere_camera_poses(w.centre, cfg.latitudes_rad, cfg.radius_m, cfg.count);
  return w;
}

namespace {

handeye::SimulationOptions calibration_design(const ScanRunConfig& cfg, const Iso3& X_true) {
  handeye::SimulationOptions so;
  so.X = X_true;
  // One robot noise model for the whole scan: the calibration poses get the
  // same repeatability as the scan frames (camera noise: the module's model).
  so.noise.robot_translation_m = cfg.robot_sigma_translation_m;
  so.noise.robot_rotation_rad = cfg.robot_sigma_rotation_rad;
  so.azimuths = cfg.calibration_azimuths;
  so.latitudes_rad = cfg.calibration_latitudes_rad;
  so.rolls_rad = cfg.calibration_rolls_rad;
  so.cycle_rolls = false;  // every station at every roll
  so.tilt_rad = cfg.calibration_tilt_rad;
  so.radius_m = cfg.calibration_radius_m;
  return so;
}

// The robot carries the camera to the stations around a target placed where
// the object will be (before the object is): IK on the believed model aiming
// the camera it believes it has; the camera sees the target from where the
// true robot really is; the robot reports its believed FK. Both with the
// noise model's noise. The target stands where the user believes it is (Z:
// at the object's place); where it really is differs by a placement error
// (3 mm / 10 mrad per axis, seeded) that only the camera sees.
handeye::PoseData measure_on_robot(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm& arm,
                                   const handeye::SimulationOptions& so, HandEyeCalibration& cal, Iso3& Z_true) {
  const Iso3 Z = make_transform(world.centre, Vec3(0, 0, 0.3));  // T_base_target as placed (believed)
  Rng rng_target(cfg.seed * 7 + 5);
  Z_true = handeye::perturb_pose(Z, 0.01, 0.003, rng_target);
  plan::ReachabilityOptions ro;
  ro.T_tip_sensor = world.X_initial;
  ro.free_rotation = false;  // the station's roll is part of the design
  plan::ReachabilityChecker checker(*arm.believed, *arm.world, ro);
  Eigen::VectorXd q_prev = arm.home;
  const std::vector<Iso3> st = handeye::half_sphere_stations(so);
  handeye::PoseData measured;
  for (size_t k = 0; k < st.size(); ++k) {
    // The design's roll first; if the arm cannot take it, the nearest roll
    // about the optical axis it can (the station's view is unchanged). One
    // stream per station for IK and for noise: station k's draws do not
    // depend on which earlier stations were reachable.
    Rng rng_ik(cfg.seed * 7 + 4 + 1000003ul * (k + 1));
    Rng rng_noise(cfg.seed * 7 + 2 + 1000003ul * (k + 1));
    plan::WaypointResult w;
    for (double d : {0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 2.5, -2.5, M_PI}) {
      const Iso3 T = Z * st[k] * Iso3(Eigen::AngleAxisd(d, Vec3::UnitZ()));
      w = checker.check({int(k), T}, q_prev, rng_ik);
      if (w.verdict == plan::Verdict::Reachable) {
        cal.rerolled += d != 0.0;
        break;
      }
    }
    if (w.verdict != plan::Verdict::Reachable) {
      cal.unreachable.emplace_back(int(k), w.reason);
      continue;
    }
    q_prev = w.q;
    const Iso3 C_true = (arm.true_flange(w.q) * world.X_true).inverse() * Z_true;
    measured.T_camera_target.push_back(
        handeye::perturb_pose(C_true, so.noise.camera_rotation_rad, so.noise.camera_translation_m, rng_noise));
    measured.T_base_flange.push_back(handeye::perturb_pose(arm.believed_flange(w.q), so.noise.robot_rotation_rad,
                                                           so.noise.robot_translation_m, rng_noise));
  }
  measured.robot_source = "simulated robot (believed FK at the reached joints)";
  measured.camera_source = "simulated camera (true robot pose, target at the object's place)";
  cal.on_robot = true;
  cal.stations = int(st.size());
  cal.T_base_target_believed = Z;
  if (measured.T_base_flange.size() < 6)
    throw InputError(cfg.source, 0, "handeye.calibration_radius_m",
                     fmt::format("only {} of {} calibration stations are reachable (need >= 6)",
                                 measured.T_base_flange.size(), st.size()));
  return measured;
}

}  // namespace

HandEyeStage calibrate_hand_eye(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm) {
  HandEyeStage s;
  s.X_used = world.X_initial;
  // Hand-eye uncertainty: the configured error until a calibration gives its std.
  s.std_translation_m = cfg.handeye_error_translation_m;
  s.std_rotation_rad = cfg.handeye_error_rotation_rad;
  if (!cfg.calibrate) return s;
  const auto t0 = std::chrono::steady_clock::now();
  const handeye::SimulationOptions so = calibration_design(cfg, world.X_true);
  HandEyeCalibration cal;
  Iso3 Z_true = Iso3::Identity();
  handeye::PoseData measured;
  if (arm) {
    measured = measure_on_robot(cfg, world, *arm, so, cal, Z_true);
  } else {
    Rng rng_cal(cfg.seed * 7 + 2);
    measured = handeye::simulate_half_sphere(so, rng_cal).measured;
  }
  handeye::SolveOptions sol;
  sol.method = cfg.handeye_method;
  sol.noise = so.noise;  // the same model the poses were drawn with (robot noise: robot.sigma_*)
  const handeye::HandEyeResult he = handeye::solve_hand_eye(measured, sol);
  s.X_used = he.X;
  if (he.has_covariance) {
    const auto& sd = he.std_X;
    s.std_rotation_rad = std::sqrt((sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2]) / 3);
    s.std_translation_m = std::sqrt((sd[3] * sd[3] + sd[4] * sd[4] + sd[5] * sd[5]) / 3);
  }
  cal.poses = int(measured.T_base_flange.size());
  cal.method = he.method;
  cal.X = he.X;
  if (arm) {
    // Where the calibration found the target, against where the user placed
    // it (they differ by the simulated placement error) and, for scoring
    // only, where it really stood.
    cal.T_base_target_estimated = he.Z;
    cal.target_offset_from_believed_m = (he.Z.translation() - cal.T_base_target_believed.translation()).norm();
    cal.target_error_vs_truth_m = (he.Z.translation() - Z_true.translation()).norm();
  }
  cal.error = handeye::pose_error(he.X, world.X_true);
  cal.brief_report = he.brief_report();
  cal.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.calibration = cal;
  return s;
}

}  // namespace metrobot::pipelines
