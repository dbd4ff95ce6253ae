// The turntable scan (turntable_scan.hpp): the simulated world and the stage.
#include "metrobot/pipelines/turntable_scan.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <random>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/scan_campaign.hpp"

namespace fs = std::filesystem;

namespace metrobot::pipelines {
namespace {

void require(bool ok, const std::string& source, const std::string& field, const std::string& what,
             const std::string& value = {}) {
  if (!ok) throw InputError(source, 0, field, what, value);
}

/// Runs a sub-struct's validate(), naming its fields under `prefix`.
template <class F>
void validate_under(const std::string& source, const std::string& prefix, F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    throw InputError(source, 0, prefix + e.field(), e.message(), e.value());
  }
}

/// The closed-surface options with the support plane and the region's centre on the table's top.
scan::ClosedSurfaceOptions surface_options(const TurntableScanConfig& cfg) {
  scan::ClosedSurfaceOptions o = cfg.surface;
  o.support_point_m = cfg.turntable.axis_point_m;
  o.support_normal = cfg.turntable.axis;
  o.region_center_m = cfg.turntable.axis_point_m;
  return o;
}

/// The views of one set-up: per ring latitude, `count` azimuths over the
/// sector facing the robot's base (full rings at 2 pi), aimed at `aim`.
std::vector<Iso3> turntable_views(const TurntableScanConfig& cfg, const Vec3& aim) {
  const ScanRunConfig& s = cfg.scan;
  const std::vector<double> latitudes =
      s.trajectory == ScanTrajectory::Ring ? std::vector<double>{s.latitude_rad} : s.latitudes_rad;
  const double centre = std::atan2(-aim.y(), -aim.x());
  const bool full = cfg.view_sector_rad >= 2 * M_PI - 1e-9;
  std::vector<Iso3> views;
  for (double lat : latitudes)
    for (int k = 0; k < s.count; ++k) {
      const double a =
          full ? centre + 2 * M_PI * k / s.count : centre + cfg.view_sector_rad * ((k + 0.5) / s.count - 0.5);
      views.push_back(scan::ring_camera_poses(aim, lat, s.radius_m, 1, a).front());
    }
  return views;
}

}  // namespace

void TurntableRegistrationOptions::validate() const {
  icp.validate();  // names registration.icp.<field>
  require(std::isfinite(voxel_m) && voxel_m > 0, "", "registration.voxel_m", "must be positive (m)",
          fmt::format("{}", voxel_m));
  require(rounds >= 1, "", "registration.rounds", "must be at least 1", fmt::format("{}", rounds));
  require(std::isfinite(min_fitness) && min_fitness >= 0 && min_fitness <= 1, "", "registration.min_fitness",
          "must be in [0, 1]", fmt::format("{}", min_fitness));
  require(std::isfinite(max_correction_rad) && max_correction_rad > 0, "", "registration.max_correction_rad",
          "must be positive (rad)", fmt::format("{}", max_correction_rad));
  require(std::isfinite(max_correction_m) && max_correction_m > 0, "", "registration.max_correction_m",
          "must be positive (m)", fmt::format("{}", max_correction_m));
}

void TurntableScanConfig::validate() const {
  const std::string& src = scan.source;
  validate_under(src, "turntable.", [&] { turntable.validate(); });
  require(!angles_rad.empty(), src, "angles_rad", "needs at least one angle");
  require(angles_rad.front() == 0.0, src, "angles_rad",
          "must start at 0 (the set-up the object was placed in defines angle 0)",
          fmt::format("{}", angles_rad.front()));
  for (size_t k = 0; k < angles_rad.size(); ++k) {
    require(std::isfinite(angles_rad[k]), src, "angles_rad", fmt::format("angle {} is not finite", k));
    for (size_t j = 0; j < k; ++j)
      require(std::abs(std::remainder(angles_rad[k] - angles_rad[j], 2 * M_PI)) > 1e-9, src, "angles_rad",
              fmt::format("angles {} and {} are the same set-up", j, k), fmt::format("{}", angles_rad[k]));
  }
  require(std::isfinite(angle_sigma_rad) && angle_sigma_rad >= 0, src, "angle_sigma_rad", "must be non-negative (rad)",
          fmt::format("{}", angle_sigma_rad));
  require(std::isfinite(aim_height_m), src, "aim_height_m", "must be finite (m)");
  require(std::isfinite(view_sector_rad) && view_sector_rad > 0 && view_sector_rad <= 2 * M_PI + 1e-9, src,
          "view_sector_rad", "must be in (0, 2 pi] (rad)", fmt::format("{}", view_sector_rad));
  validate_under(src, "", [&] { scan.validate(); });  // the scan's own keys (trajectory.count, camera.*, ...)
  validate_under(src, "", [&] { registration.validate(); });
  validate_under(src, "surface.", [&] { surface_options(*this).validate(); });
  validate_under(src, "decimate.", [&] { decimate.validate(); });
}

TurntableScanConfig turntable_example_config(const std::string& object_path) {
  TurntableScanConfig c;
  c.turntable.axis_point_m = Vec3(0.55, 0.0, 0.10);
  c.turntable.axis = Vec3::UnitZ();
  ScanRunConfig& s = c.scan;
  s.id = "turntable";
  s.object = object_path;
  s.object_size_m = 0;  // the file's metres
  s.object_xyz = c.turntable.axis_point_m;
  s.object_rpy = Vec3(0, 0, 0.3);
  s.placement = ScanPlacement::Direct;
  s.trajectory = ScanTrajectory::HalfSphere;
  s.latitudes_rad = {20 * M_PI / 180, 50 * M_PI / 180};
  s.radius_m = 0.40;
  s.count = 4;
  auto& reg = s.reconstruction.registration;
  reg.preprocess.voxel_m = 0.003;
  reg.preprocess.normal_radius_m = 0.009;
  reg.icp.max_correspondence_m = 0.004;
  return c;
}

TurntableWorld make_turntable_world(const TurntableScanConfig& cfg, const std::string& bunny_path) {
  cfg.validate();
  TurntableWorld w;
  w.aim_m = cfg.turntable.axis_point_m + cfg.aim_height_m * cfg.turntable.axis;
  const std::vector<Iso3> views = turntable_views(cfg, w.aim_m);
  // One stream for the turns: angle k's error does not depend on the others' count.
  Rng rng(cfg.scan.seed * 7 + 13);
  std::normal_distribution<double> turn_error(0.0, 1.0);
  Iso3 T0 = Iso3::Identity();
  for (size_t k = 0; k < cfg.angles_rad.size(); ++k) {
    const double e = cfg.angle_sigma_rad * turn_error(rng);
    const double truth = cfg.angles_rad[k] + (cfg.angles_rad[k] == 0.0 ? 0.0 : e);
    ScanRunConfig ck = cfg.scan;
    if (k > 0) {  // where the object really is at this angle; its own noise stream
      const Iso3 Tk = cfg.turntable.rotation(truth) * T0;
      ck.object_xyz = Tk.translation();
      ck.object_rpy = matrix_to_rpy(Tk.linear());
      ck.seed = cfg.scan.seed + 7919 * k;
    }
    ScanWorld wk = make_scan_world(ck, bunny_path);
    if (k == 0) {
      if (!is_closed_oriented(wk.object))
        throw InputError(cfg.scan.source, 0, "object.mesh",
                         "is not a closed, consistently oriented surface (every edge shared by two triangles in "
                         "opposite directions): the simulated object must be a solid",
                         cfg.scan.object);
      if (const auto x = find_self_intersection(wk.object))
        throw InputError(
            cfg.scan.source, 0, "object.mesh",
            fmt::format("intersects itself (triangle {} crosses triangle {} at ({:.4f}, {:.4f}, {:.4f}) m "
                        "in the object frame): the simulated object must be a solid",
                        x->edge_triangle, x->pierced_triangle, x->point_m.x(), x->point_m.y(), x->point_m.z()),
            cfg.scan.object);
      T0 = wk.T_base_object;
      w.object_base = wk.object_base;
    }
    wk.stations = views;
    wk.centre = w.aim_m;
    w.at_angle.push_back(std::move(wk));
    w.config_at_angle.push_back(std::move(ck));
    w.true_angles_rad.push_back(truth);
  }
  return w;
}

namespace {

/// One set's frames registered by its own pose graph, in the angle-0 frame
/// by the inverse commanded rotation. False when stopped.
bool register_set(const TurntableScanConfig& cfg, const Iso3& X_used, const RegistrationPriors& priors,
                  const std::atomic<bool>* stop, std::vector<scan::DepthFrame>& frames, TurntableAngleSet& set) {
  frames = scan::read_frames((fs::path(set.campaign.dir) / "data").string());
  set.frames = int(frames.size());
  scan::RegistrationOptions ro = cfg.scan.reconstruction.registration;
  ro.prior_sigma_translation_m = priors.translation_m;
  ro.prior_sigma_rotation_rad = priors.rotation_rad;
  ro.stop = stop;
  std::vector<Iso3> prior;
  set.clouds.clear();
  for (const auto& f : frames) {
    set.clouds.push_back(scan::preprocess_cloud(scan::back_project(f), ro.preprocess));
    prior.push_back(f.T_base_flange * X_used);
  }
  if (frames.empty()) return true;
  scan::RegistrationResult reg;
  try {
    reg = scan::register_frames(set.clouds, prior, ro);
  } catch (const scan::StopRequested&) {
    return false;
  }
  set.registration_brief = reg.brief_report();
  const Iso3 back = cfg.turntable.rotation(set.commanded_rad).inverse();
  set.T_base0_camera.clear();
  for (const Iso3& T : reg.T_base_camera) set.T_base0_camera.push_back(back * T);
  return true;
}

/// A set's points in the angle-0 frame (with `correction`), downsampled,
/// above the table's support layer, unit normals.
scan::Cloud set_cloud(const TurntableScanConfig& cfg, const TurntableAngleSet& set, const Iso3& correction) {
  scan::FusionOptions fo;
  fo.cloud_voxel_m = cfg.registration.voxel_m;
  std::vector<Iso3> poses;
  for (const Iso3& T : set.T_base0_camera) poses.push_back(correction * T);
  const scan::Cloud all = scan::fuse_clouds(set.clouds, poses, fo);
  scan::Cloud out;
  const Vec3 &o = cfg.turntable.axis_point_m, &n = cfg.turntable.axis;
  for (size_t i = 0; i < all.points_m.size(); ++i) {
    if ((all.points_m[i] - o).dot(n) < cfg.surface.support_layer_m + cfg.registration.voxel_m) continue;
    out.points_m.push_back(all.points_m[i]);
    if (!all.normals.empty()) out.normals.push_back(all.normals[i].normalized());
  }
  return out;
}

/// The sets registered to each other: set k's cloud by ICP onto every other
/// set already placed (set 0 fixed), `rounds` times.
void register_sets(const TurntableScanConfig& cfg, const Vec3& aim, std::vector<TurntableAngleSet>& sets) {
  const TurntableRegistrationOptions& o = cfg.registration;
  if (!o.enabled || sets.size() < 2) return;
  std::vector<scan::Cloud> raw;
  for (const auto& s : sets) raw.push_back(set_cloud(cfg, s, Iso3::Identity()));
  for (int round = 0; round < o.rounds; ++round)
    for (size_t k = 1; k < sets.size(); ++k) {
      scan::Cloud target;
      for (size_t j = 0; j < sets.size(); ++j) {
        if (j == k || (round == 0 && j > k)) continue;
        const scan::Cloud c = scan::transform_cloud(raw[j], sets[j].correction);
        target.points_m.insert(target.points_m.end(), c.points_m.begin(), c.points_m.end());
        target.normals.insert(target.normals.end(), c.normals.begin(), c.normals.end());
      }
      TurntableAngleSet& s = sets[k];
      if (raw[k].points_m.empty() || target.points_m.empty()) {
        s.note = "no points to register";
        continue;
      }
      const scan::IcpResult icp = scan::icp_point_to_plane(raw[k], target, s.correction, o.icp);
      const double angle = Eigen::AngleAxisd(icp.T_target_source.linear()).angle();
      const double shift = (icp.T_target_source * aim - aim).norm();
      if (icp.fitness < o.min_fitness || angle > o.max_correction_rad || shift > o.max_correction_m) {
        s.note = fmt::format("correction refused (fitness {:.3f}, {:.4f} rad, {:.2f} mm at the aim point)", icp.fitness,
                             angle, 1e3 * shift);
        continue;
      }
      s.correction = icp.T_target_source;
      s.registered = true;
      s.note.clear();
      s.fitness = icp.fitness;
      s.inlier_rmse_m = icp.inlier_rmse_m;
    }
  for (auto& s : sets)
    for (Iso3& T : s.T_base0_camera) T = s.correction * T;
}

}  // namespace

TurntableScanResult run_turntable_scan(const TurntableScanConfig& cfg, const TurntableWorld& world, const ScanArm* arm,
                                       const std::string& output, const RegistrationPriors* priors,
                                       const std::atomic<bool>* stop) {
  cfg.validate();
  MB_EXPECT(world.at_angle.size() == cfg.angles_rad.size() && world.config_at_angle.size() == cfg.angles_rad.size(),
            fmt::format("a world of {} angles for {} configured", world.at_angle.size(), cfg.angles_rad.size()));
  TurntableScanResult r;
  auto t0 = std::chrono::steady_clock::now();
  r.hand_eye = calibrate_hand_eye(cfg.scan, world.at_angle[0], arm);
  const Iso3& X = r.hand_eye.X_used;
  r.priors = priors ? *priors
                    : registration_priors(cfg.scan, 0, 0, "direct placement: no model error",
                                          r.hand_eye.std_translation_m, r.hand_eye.std_rotation_rad);
  std::vector<scan::DepthFrame> frames_all;
  double t_reg = 0;
  for (size_t k = 0; k < cfg.angles_rad.size(); ++k) {
    TurntableAngleSet set;
    set.commanded_rad = cfg.angles_rad[k];
    ScanCampaignInput in;
    in.frames_definition = {{"turntable_angle_rad", set.commanded_rad}, {"scan", world.config_at_angle[k].to_json()}};
    in.output = (fs::path(output) / fmt::format("angle_{}", k)).string();
    in.stop = stop;
    set.campaign = run_scan_campaign_stage(world.config_at_angle[k], world.at_angle[k], arm, X, in);
    if (set.campaign.paused) {
      r.paused = true;
      return r;
    }
    const auto t_set = std::chrono::steady_clock::now();
    std::vector<scan::DepthFrame> frames;
    if (!register_set(cfg, X, r.priors, stop, frames, set)) {
      r.paused = true;
      return r;
    }
    t_reg += seconds_since(t_set);
    frames_all.insert(frames_all.end(), std::make_move_iterator(frames.begin()), std::make_move_iterator(frames.end()));
    r.sets.push_back(std::move(set));
  }
  r.time_campaign_s = seconds_since(t0) - t_reg;
  t0 = std::chrono::steady_clock::now();
  register_sets(cfg, world.aim_m, r.sets);
  r.time_registration_s = t_reg + seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<Iso3> poses;
  for (const auto& s : r.sets) poses.insert(poses.end(), s.T_base0_camera.begin(), s.T_base0_camera.end());
  r.surface = scan::closed_surface(frames_all, poses, surface_options(cfg), output);
  r.time_surface_s = seconds_since(t0);
  r.decimated = decimate_closed_surface(r.surface.mesh, cfg.decimate, output);
  r.time_decimation_s = r.decimated.time_s;
  spdlog::info("turntable scan: {} set-ups, {} frames, closed surface {} triangles, decimated {} (mean edge {:.1f} mm)",
               r.sets.size(), frames_all.size(), r.surface.mesh.triangles.size(), r.decimated.mesh.triangles.size(),
               1e3 * r.decimated.mean_edge_m);
  return r;
}

nlohmann::json TurntableScanResult::to_json() const {
  nlohmann::json sets_j = nlohmann::json::array();
  for (const auto& s : sets) {
    const handeye::PoseError c = handeye::pose_error(s.correction, Iso3::Identity());
    sets_j.push_back({{"commanded_rad", s.commanded_rad},
                      {"campaign", s.campaign.to_json()},
                      {"frames", s.frames},
                      {"registration", s.registration_brief},
                      {"registered", s.registered},
                      {"correction", pose_error_json(c)},
                      {"fitness", s.fitness},
                      {"inlier_rmse_m", s.inlier_rmse_m},
                      {"note", s.note}});
  }
  nlohmann::json he = {{"X_used", to_rows(hand_eye.X_used)},
                       {"std_translation_m", hand_eye.std_translation_m},
                       {"std_rotation_rad", hand_eye.std_rotation_rad}};
  if (hand_eye.calibration) he["calibration"] = hand_eye.calibration->to_json();
  return {{"paused", paused},
          {"hand_eye", he},
          {"priors",
           {{"translation_m", priors.translation_m}, {"rotation_rad", priors.rotation_rad}, {"source", priors.source}}},
          {"sets", sets_j},
          {"surface",
           {{"triangles", surface.mesh.triangles.size()},
            {"frames_integrated", surface.frames_integrated},
            {"grid_resolution", surface.grid_resolution},
            {"voxels_inside", surface.voxels_inside},
            {"voxels_inside_unobserved", surface.voxels_inside_unobserved},
            {"pieces_removed", surface.pieces_removed},
            {"volume_m3", surface.volume_m3},
            {"area_m2", surface.area_m2}}},
          {"decimated",
           {{"triangles", decimated.mesh.triangles.size()},
            {"vertices", decimated.mesh.vertices_m.size()},
            {"collapses", decimated.collapses},
            {"flips", decimated.flips},
            {"mean_edge_m", decimated.mean_edge_m},
            {"max_edge_m", decimated.max_edge_m},
            {"min_quality", decimated.min_quality},
            {"volume_m3", decimated.mesh.triangles.empty() ? 0.0 : enclosed_volume(decimated.mesh)}}},
          {"time_s",
           {{"campaign", time_campaign_s},
            {"registration", time_registration_s},
            {"surface", time_surface_s},
            {"decimation", time_decimation_s}}}};
}

}  // namespace metrobot::pipelines
