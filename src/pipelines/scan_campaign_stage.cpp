// Stage of `scan run`: one depth frame per station, on the campaign runner
// (durable, resumable through the campaign store) or by direct placement.
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/pipelines/scan_stages.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/trajectory_plan.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::pipelines {
namespace {

/// The depth camera's section for the registry (devices/depth_camera_device.hpp):
/// the camera, the object in the base frame and the hand-eye truth of the
/// configuration; the frames record the flange pose with the robot's noise.
dev::DeviceConfig depth_camera_config(const ScanRunConfig& cfg, const ScanWorld& world) {
  dev::DeviceConfig d;
  d.section = {{"camera", cfg.camera},
               {"min_range_m", cfg.min_range_m},
               {"max_range_m", cfg.max_range_m},
               {"noise", cfg.camera_noise},
               {"object", cfg.object},
               {"object_size_m", cfg.object_size_m},
               {"object_pose",
                {cfg.object_xyz.x(), cfg.object_xyz.y(), cfg.object_xyz.z(), cfg.object_rpy.x(), cfg.object_rpy.y(),
                 cfg.object_rpy.z()}},
               {"T_tool_camera",
                {cfg.handeye_xyz.x(), cfg.handeye_xyz.y(), cfg.handeye_xyz.z(), cfg.handeye_rpy.x(),
                 cfg.handeye_rpy.y(), cfg.handeye_rpy.z()}},
               {"sigma_translation_m", cfg.robot_sigma_translation_m},
               {"sigma_rotation_rad", cfg.robot_sigma_rotation_rad},
               {"seed", cfg.seed}};
  d.source = cfg.source;
  d.bunny_path = world.bunny_path;
  return d;
}

// IK and paths to every station, the robot aiming the camera it believes it
// carries; none reachable: InputError naming the views and why, before a
// journal or a frame exists.
std::vector<exec::CampaignWaypoint> plan_waypoints(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm& arm,
                                                   const Iso3& X_used, int& reachable) {
  std::vector<plan::MeasurementPose> poses;
  for (size_t k = 0; k < world.stations.size(); ++k) poses.push_back({int(k), world.stations[k]});
  plan::TrajectoryPlanOptions po;
  po.seed = cfg.seed;
  po.planner.seed = cfg.seed;
  po.reachability.T_tip_sensor = X_used;
  po.reachability.free_rotation = true;  // roll about the optical axis is free
  const plan::TrajectoryPlan tp = plan::plan_trajectory(*arm.believed, *arm.world, poses, arm.home, po);
  std::vector<exec::CampaignWaypoint> waypoints;
  for (size_t k = 0; k < poses.size(); ++k) {
    exec::CampaignWaypoint w;
    w.id = int(k);
    w.reachable = tp.waypoints[k].verdict == plan::Verdict::Reachable;
    w.reason = tp.waypoints[k].reason;
    w.T_base_tool = world.stations[k];
    if (w.reachable) {
      w.q = tp.waypoints[k].q;
      w.path = tp.paths[k].points;
    }
    waypoints.push_back(std::move(w));
  }
  reachable = tp.reachable;
  if (tp.reachable > 0) return waypoints;
  std::string why;
  for (const auto& w : waypoints)
    why += fmt::format("\n  view {} (camera at [{:.3f}, {:.3f}, {:.3f}] m): {}", w.id, w.T_base_tool.translation().x(),
                       w.T_base_tool.translation().y(), w.T_base_tool.translation().z(), w.reason);
  throw InputError(cfg.source, 0, "trajectory",
                   fmt::format("none of the {} views of the {} trajectory is reachable by {} (radius {} m around "
                               "the object at [{:.3f}, {:.3f}, {:.3f}] m); move the object (object.pose) or change "
                               "trajectory.radius / latitude:{}",
                               waypoints.size(), to_string(cfg.trajectory), arm.believed_urdf, cfg.radius_m,
                               world.centre.x(), world.centre.y(), world.centre.z(), why));
}

void run_on_runner(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm& arm,
                   const std::vector<exec::CampaignWaypoint>& waypoints, const ScanCampaignInput& in, ScanCampaign& c) {
  dev::DriverConfig dopt;
  dopt.section = {{"time_scale", cfg.time_scale}, {"seed", cfg.seed}};
  dopt.source = cfg.source;
  dopt.q_start = arm.home;
  const auto driver = dev::make_driver(dev::DriverType::Simulated, dopt, *arm.believed);
  const auto device = dev::make_device(dev::DeviceType::DepthCamera, depth_camera_config(cfg, world));
  dev::ArmTruth truth;  // the camera sees from the true flange; the frames record the believed FK
  truth.true_mount = [&arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm.true_flange(q)); };
  truth.reported_mount = [&arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm.believed_flange(q)); };
  dev::attach_arm_truth(*device, std::move(truth));
  // The campaign store decides: the same definition resumes (measured frames
  // are kept; every draw depends on the seed and the waypoint only, so the
  // result is the one an uninterrupted run gives), another is refused naming
  // what changed.
  exec::StoreOptions store;
  store.field = in.output_field;
  store.refusal_field = "config_hash";
  store.record = {{"kind", "scan"}};
  exec::OpenedCampaign opened = exec::open_campaign(c.dir, in.frames_definition, store);
  exec::Journal& journal = *opened.journal;
  // No event at all (a kill during the very first append): a fresh start.
  const bool resuming = opened.resuming && !journal.events().empty();
  int stale = 0;
  if (resuming) {
    stale = exec::remove_stale_temp_files((fs::path(c.dir) / "data").string());
    spdlog::info("scan {}: resuming the campaign in {} ({} partial file(s) removed)", cfg.id, c.dir, stale);
  }
  journal.append(resuming ? "resumed" : "started", -1,
                 {{"kind", "scan"},
                  {"driver", driver->name()},
                  {"device", device->name()},
                  {"seed", cfg.seed},
                  {"config_hash", exec::definition_hash(in.frames_definition)},
                  {"recovered_bytes", journal.recovered_bytes()},
                  {"removed_temp_files", stale}});
  std::vector<int> ids;
  for (const auto& w : waypoints) ids.push_back(w.id);
  const auto before = exec::replay(journal.events(), ids);
  exec::RunnerContext ctx;
  ctx.campaign_id = cfg.id;
  ctx.journal_dir = c.dir;
  ctx.stop_flag = in.stop;
  const exec::RunSummary sum = exec::run_waypoints(waypoints, *driver, *device, journal, exec::ExecutionOptions{}, ctx);
  const auto after = exec::replay(journal.events(), ids);
  c.measured = int(after.measured.size());
  if (sum.paused) {  // the frames measured so far are in the journal; the same command resumes
    c.paused = true;
    c.remaining = sum.remaining;
    return;
  }
  c.skipped = int(after.skipped.size());
  c.failed = int(after.failed.size());
  c.measured_this_run = sum.measured;
  if (resuming) c.resumed_with_measured = int(before.measured.size());
  for (const auto& w : waypoints)
    if (!w.reachable) c.unreachable.emplace_back(w.id, w.reason);
}

// The flange is put where the camera station needs it (T_base_flange =
// T_base_camera X_used^-1), no robot, no planning.
void run_direct(const ScanRunConfig& cfg, const ScanWorld& world, const Iso3& X_used, ScanCampaign& c) {
  const auto device = dev::make_device(dev::DeviceType::DepthCamera, depth_camera_config(cfg, world));
  const std::string data = (fs::path(c.dir) / "data").string();
  fs::create_directories(data);
  for (size_t k = 0; k < world.stations.size(); ++k) {
    exec::MeasurementRequest req;
    req.waypoint_id = int(k);
    req.T_base_tool = world.stations[k] * X_used.inverse();
    req.q = Eigen::VectorXd::Zero(0);
    req.data_dir = data;
    c.measured += device->measure(req).status == exec::MeasureStatus::Ok;
  }
}

}  // namespace

ScanCampaign run_scan_campaign_stage(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm,
                                     const Iso3& X_used, const ScanCampaignInput& in) {
  const auto t0 = std::chrono::steady_clock::now();
  ScanCampaign c;
  c.dir = (fs::path(in.output) / "campaign").string();
  c.placement = arm ? ScanPlacement::Runner : ScanPlacement::Direct;
  if (!arm && fs::exists(fs::path(c.dir) / "data") && !fs::is_empty(fs::path(c.dir) / "data"))
    throw InputError(in.output, 0, in.output_field,
                     "already holds scan frames (direct placement cannot resume); use a new directory");
  const bool output_existed = fs::exists(in.output);
  ensure_directory(in.output, in.output_field);
  if (arm) {
    std::vector<exec::CampaignWaypoint> waypoints;
    try {
      waypoints = plan_waypoints(cfg, world, *arm, X_used, c.reachable);
    } catch (const InputError&) {
      std::error_code ec;
      if (!output_existed && fs::is_empty(in.output, ec)) fs::remove(in.output, ec);  // nothing half-written
      throw;
    }
    run_on_runner(cfg, world, *arm, waypoints, in, c);
  } else {
    run_direct(cfg, world, X_used, c);
  }
  c.time_s = seconds_since(t0);
  return c;
}

}  // namespace metrobot::pipelines
