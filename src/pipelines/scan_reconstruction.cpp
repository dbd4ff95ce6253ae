// Stages of `scan run`: the reconstruction of the campaign's frames and its
// evaluation against the simulated truth.
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/pipelines/scan_stages.hpp"
#include "metrobot/scan/frame_io.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::pipelines {
namespace {

Eigen::Map<const Eigen::VectorXd> joints(const scan::DepthFrame& f) {
  return Eigen::Map<const Eigen::VectorXd>(f.q_rad.data(), Eigen::Index(f.q_rad.size()));
}

// What a registration depends on: the frames (pixels, flange poses), the hand-eye and the options.
std::string registration_key(const std::vector<scan::DepthFrame>& frames, const Iso3& X,
                             const scan::ReconstructOptions& o) {
  std::string data = o.to_json().dump() + json(to_rows(X)).dump();
  for (const auto& f : frames) {
    data += std::to_string(f.index) + json(to_rows(f.T_base_flange)).dump();
    data.append(reinterpret_cast<const char*>(f.depth_m.data()), f.depth_m.size() * sizeof(float));
  }
  return sha256_hex(data);
}

}  // namespace

ScanReconstruction reconstruct_scan(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm,
                                    const Iso3& X_used, const RegistrationPriors& priors,
                                    const std::string& campaign_dir, const std::atomic<bool>* stop) {
  const auto t0 = std::chrono::steady_clock::now();
  ScanReconstruction r;
  if (stop && stop->load()) {  // Ctrl-C after the last frame: the campaign is complete, a rerun reconstructs
    r.paused = true;
    return r;
  }
  const std::string data = (fs::path(campaign_dir) / "data").string();
  r.frames = scan::read_frames(data);
  for (const auto& f : r.frames)
    if (f.index < 0 || size_t(f.index) >= world.stations.size())
      throw InputError(
          data, 0, "index",
          fmt::format("frame {} is not a station of this configuration ({} stations)", f.index, world.stations.size()));
  for (const auto& f : r.frames)
    r.true_flange.push_back(arm ? arm->true_flange(joints(f))
                                : Iso3(world.stations[size_t(f.index)] * X_used.inverse()));
  r.options = cfg.reconstruction;
  r.options.registration.prior_sigma_translation_m = priors.translation_m;
  r.options.registration.prior_sigma_rotation_rad = priors.rotation_rad;
  r.options.stop = stop;  // Ctrl-C during the reconstruction acts within a unit of work (a frame, an ICP edge)
  // A registration finished before a pause is kept (campaign/registration.json,
  // keyed by the frames, the hand-eye and the options) and not redone on resume.
  const fs::path reg_file = fs::path(campaign_dir) / "registration.json";
  const std::string reg_key = registration_key(r.frames, X_used, r.options);
  std::vector<Iso3> kept_poses;
  json kept_report;
  if (fs::exists(reg_file)) {
    const json k = json::parse(read_text_file(reg_file.string()), nullptr, false);
    if (k.is_object() && k.value("key", std::string()) == reg_key && k.contains("T_base_camera")) {
      for (const auto& t : k["T_base_camera"])
        kept_poses.push_back(from_rows(t.get<std::vector<std::vector<double>>>()));
      kept_report = k["report"];
      r.options.registered_T_base_camera = &kept_poses;
      spdlog::info("scan: registration of these {} frames kept from before the pause", kept_poses.size());
    }
  }
  r.options.on_registered = [&](const scan::RegistrationResult& reg) {
    json rows = json::array();
    for (const Iso3& T : reg.T_base_camera) rows.push_back(to_rows(T));
    write_file_atomic(
        reg_file.string(),
        json{{"key", reg_key}, {"T_base_camera", rows}, {"report", registration_json(reg)}}.dump() + "\n");
  };
  try {
    // The object's pose is estimated as a user would (global registration of
    // the reference, then ICP, no start); the truth only scores it.
    r.rec = scan::reconstruct(r.frames, X_used, r.options, &world.object, nullptr);
  } catch (const scan::StopRequested&) {
    r.paused = true;  // nothing written; a rerun reconstructs
    return r;
  }
  r.options.registered_T_base_camera = nullptr;
  r.options.on_registered = nullptr;
  r.time_s = seconds_since(t0);
  r.record = reconstruction_json(r.rec);
  r.registration_brief = r.rec.registration.brief_report();
  if (r.rec.registration.reused) {  // what the registration found, as it was reported before the pause
    r.record["registration"] = kept_report;
    r.record["registration"]["kept_from_before_the_pause"] = true;
    r.registration_brief = kept_report.value("brief_report", std::string());
  }
  return r;
}

namespace {

// Camera pose errors against the truth (FK(q) X_true at each frame), and the
// believed model's own error at the scan's joint states (camera origin, true
// hand-eye): what the kinematics alone get wrong.
void camera_errors(const ScanWorld& world, const ScanArm* arm, const ScanReconstruction& r, ScanEvaluation& e) {
  double s_prior = 0, s_reg = 0;
  const auto& reg = r.rec.registration;
  for (size_t k = 0; k < r.frames.size(); ++k) {
    const Iso3 T_true = r.true_flange[k] * world.X_true;
    const double ep = (reg.T_base_camera_prior[k].translation() - T_true.translation()).norm();
    const double er = (reg.T_base_camera[k].translation() - T_true.translation()).norm();
    s_prior += ep * ep;
    s_reg += er * er;
  }
  const double n = double(std::max<size_t>(1, r.frames.size()));
  e.camera_rms_kinematic_m = std::sqrt(s_prior / n);
  e.camera_rms_registered_m = std::sqrt(s_reg / n);
  if (!arm) return;
  double s_kin = 0, m_kin = 0;
  for (size_t k = 0; k < r.frames.size(); ++k) {
    const double d = ((arm->believed_flange(joints(r.frames[k])) * arm->T_tool * world.X_true).translation() -
                      (r.true_flange[k] * world.X_true).translation())
                         .norm();
    s_kin += d * d;
    m_kin = std::max(m_kin, d);
  }
  e.has_view_error = true;
  e.view_error_rms_m = std::sqrt(s_kin / n);
  e.view_error_max_m = m_kin;
}

}  // namespace

ScanEvaluation evaluate_scan(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm,
                             const ScanReconstruction& r, const std::atomic<bool>* stop) {
  ScanEvaluation e;
  const auto& obj = r.rec.object;
  e.object_pose = {obj.method,        obj.failure,         obj.ok,
                   obj.T_base_object, world.T_base_object, handeye::pose_error(obj.T_base_object, world.T_base_object)};
  camera_errors(world, arm, r, e);
  if (stop && stop->load()) {  // Ctrl-C during the reconstruction: nothing written, a rerun redoes it
    e.paused = true;
    return e;
  }
  // Against the reference, in the robot frame (observability from the true views).
  const auto t0 = std::chrono::steady_clock::now();
  scan::MetricsOptions mo;
  mo.reference_samples = cfg.evaluation_samples;
  mo.seed = cfg.seed;
  scan::ViewSet views;
  views.intrinsics = world.camera.intrinsics;
  for (const Iso3& T_flange : r.true_flange) views.T_base_camera.push_back(T_flange * world.X_true);
  e.mesh = scan::evaluate_reconstruction(r.rec.fusion.mesh.vertices_m, world.object_base, mo, &views);
  e.time_s = seconds_since(t0);
  if (!cfg.noise_floor) return e;
  // The same frames with perfect camera poses, no registration: the noise floor.
  std::vector<scan::DepthFrame> perfect = r.frames;
  for (size_t k = 0; k < perfect.size(); ++k)
    perfect[k].T_base_flange = views.T_base_camera[k] * world.X_true.inverse();
  scan::ReconstructOptions po = r.options;
  po.registration.method = scan::RegistrationMethod::None;
  po.stop = stop;
  scan::Reconstruction rp;
  try {
    rp = scan::reconstruct(perfect, world.X_true, po);
  } catch (const scan::StopRequested&) {
    e.paused = true;
    return e;
  }
  e.noise_floor = scan::evaluate_reconstruction(rp.fusion.mesh.vertices_m, world.object_base, mo, &views);
  return e;
}

}  // namespace metrobot::pipelines
