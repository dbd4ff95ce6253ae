#include "metrobot/jobs/scan_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/pipelines/run_scan_arm.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/objects.hpp"

namespace fs = std::filesystem;
using metrobot::pipelines::ScanRunSummary;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

void add_outputs(OutputSet& out, const scan::Reconstruction& rec) {
  out.add("mesh.ply", scan::mesh_to_ply(rec.fusion.mesh, rec.fusion.mesh_normals));
  out.add("cloud.ply", scan::cloud_to_ply(rec.fusion.cloud));
  out.add("poses.csv", scan::poses_to_csv(rec.registration.T_base_camera));
}

// The hand-eye transform: --handeye FILE, --handeye identity (the camera at
// the flange, on purpose), or the file `scan run` wrote next to these frames
// (FRAMES = OUT/campaign/data, the file OUT/handeye.json), or FRAMES/handeye.json.
// Never a silent identity: frames placed with the wrong transform still fuse
// into a plausible mesh, in the wrong place.
std::string hand_eye_file(const ScanReconstructJob& job) {
  if (!job.handeye.empty()) return job.handeye;
  const fs::path frames_dir = fs::absolute(job.frames).lexically_normal();
  std::vector<fs::path> candidates = {frames_dir / "handeye.json"};
  if (frames_dir.filename() == "data" && frames_dir.parent_path().filename() == "campaign")
    candidates.push_back(frames_dir.parent_path().parent_path() / "handeye.json");
  std::string tried;
  for (const fs::path& c : candidates) {
    if (fs::is_regular_file(c)) return c.string();
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  throw InputError("", 0, "--handeye",
                   fmt::format("no hand-eye transform: none of {} exists. Give the hand-eye JSON (T_flange_camera, "
                               "e.g. `handeye solve` output or OUT/handeye.json of `scan run`), or "
                               "--handeye identity if the frames' poses already are camera poses",
                               tried));
}

}  // namespace

ScanReconstructSummary reconstruct_frames(const ScanReconstructJob& job, const std::atomic<bool>* stop) {
  if (job.frames.empty()) throw InputError("", 0, "--frames", "missing");
  if (job.output.empty()) throw InputError("", 0, "--output", "missing");
  const FlagNames flags = {{"frames", "--frames"}};  // the library names the directory and the frames "frames"
  const auto frames = with_flag_names([&] { return scan::read_frames(job.frames); }, flags);
  const std::string he_path = hand_eye_file(job);
  const bool identity = he_path == "identity";
  const scan::HandEyeInput he = identity ? scan::HandEyeInput{} : scan::read_hand_eye_json(he_path);
  scan::ReconstructOptions o;
  o.stop = stop;
  o.registration.method = scan::registration_method_from_string(job.method, "--method");
  if (he.has_priors) {
    // The priors `scan run` used (hand-eye, robot noise and model error).
    o.registration.prior_sigma_translation_m = he.prior_sigma_translation_m;
    o.registration.prior_sigma_rotation_rad = he.prior_sigma_rotation_rad;
  } else if (he.has_std) {
    // Priors: hand-eye std combined with the arm's repeatability (the model's own error is not known here).
    o.registration.prior_sigma_translation_m =
        std::hypot(he.std_translation_m, calib::kRobotRepeatabilityTranslation_m);
    o.registration.prior_sigma_rotation_rad = std::hypot(he.std_rotation_rad, calib::kRobotRepeatabilityRotation_rad);
  }
  std::unique_ptr<scan::TriMesh> ref;
  Iso3 T_init = Iso3::Identity();
  if (!job.reference.empty()) {
    ref = std::make_unique<scan::TriMesh>(
        scan::reference_object(job.reference, "--reference", find_data_file("objects/bunny.ply")));
    if (!job.reference_pose.empty()) T_init = parse_pose_arg(job.reference_pose, "--reference-pose");
  } else if (!job.reference_pose.empty()) {
    throw InputError("", 0, "--reference-pose", "needs --reference (the object whose start pose it is)");
  }
  // Without --reference-pose the object is found by global registration.
  const scan::Reconstruction rec = with_flag_names(
      [&] {
        return scan::reconstruct(frames, he.T_flange_camera, o, ref.get(),
                                 ref && !job.reference_pose.empty() ? &T_init : nullptr);
      },
      flags);
  ScanReconstructSummary s;
  s.brief_report = rec.brief_report();
  s.record = {
      {"metrobot", version_string()},
      {"frames_dir", job.frames},
      {"frames", frames.size()},
      {"handeye", identity ? std::string("identity (--handeye identity)") : he_path},
      {"T_flange_camera", to_rows(he.T_flange_camera)},
      {"options", o.to_json()},
      {"seed", o.seed},
      {"frames_note", "robot base frame; T_a_b maps b to a; metres; poses.csv rows are T_base_camera per frame"},
      {"reconstruction", pipelines::reconstruction_json(rec)},
      {"brief_report", s.brief_report}};
  OutputSet out(job.output);
  add_outputs(out, rec);
  out.add("reconstruction.json", s.record.dump(1) + "\n");
  out.commit();
  return s;
}

// ------------------------------------------------------------------ scan run

ScanRunConfig ScanRunConfig::from_yaml(const std::string& path) {
  return pipelines::ScanRunConfig::from_yaml_node(load_yaml_file(path), path);
}

namespace {

// What the frames depend on: the configuration without the processing
// sections (a resume may reconstruct differently) and the contents of the
// robot and object files (a regenerated URDF at the same path is another robot).
json frames_definition(const pipelines::ScanRunConfig& cfg, const std::string& believed_path,
                       const std::string& true_path) {
  json d = cfg.to_json();
  for (const char* k : {"reconstruction", "evaluation", "noise_floor"}) d.erase(k);
  if (!believed_path.empty()) d["believed_urdf_sha256"] = sha256_file(believed_path);
  if (!true_path.empty()) d["true_urdf_sha256"] = sha256_file(true_path);
  if (fs::exists(cfg.object)) d["object_sha256"] = sha256_file(cfg.object);
  return d;
}

ScanRunSummary paused(ScanRunSummary s, int measured, int remaining) {
  s.paused = true;
  s.campaign.measured = measured;
  s.campaign.remaining = remaining;
  return s;
}

void write_outputs(const std::string& output, const ScanRunSummary& s, const pipelines::ScanWorld& world,
                   const pipelines::ScanReconstruction& r) {
  OutputSet out(output);
  add_outputs(out, r.rec);
  out.add("report.json", s.to_json().dump(1) + "\n");
  out.add("report.html", pipelines::scan_report_html(s, world, r.rec, r.frames.size()));
  out.add("config.json", s.config.to_json().dump(1) + "\n");
  out.add("handeye.json", s.handeye_json().dump(1) + "\n");
  out.commit();
}

}  // namespace

ScanRunSummary run_scan(const pipelines::ScanRunConfig& cfg, const std::string& output, const std::atomic<bool>* stop) {
  cfg.validate();
  const auto t0 = std::chrono::steady_clock::now();
  ScanRunSummary s;
  s.version = version_string();
  s.config = cfg;
  s.seed = cfg.seed;
  const pipelines::ScanWorld world = pipelines::make_scan_world(cfg, find_data_file("objects/bunny.ply"));
  const bool runner = cfg.placement == pipelines::ScanPlacement::Runner;
  const std::string believed_path = runner ? resolve_robot(cfg.robot) : "";
  const std::string true_path = cfg.true_robot.empty() ? "" : resolve_robot(cfg.true_robot);
  const calib::ModelError model_error = pipelines::believed_model_error(cfg, believed_path, world.centre.norm());
  std::unique_ptr<pipelines::ScanRobot> robot;
  if (runner) {
    RobotModel believed = RobotModel::from_urdf_file(believed_path);
    const std::string tip = pipelines::default_tool_link(believed);
    auto truth = true_path.empty() ? nullptr : std::make_unique<RobotModel>(RobotModel::from_urdf_file(true_path));
    robot = pipelines::make_scan_robot(cfg, std::move(believed), believed_path, tip, std::move(truth), true_path,
                                       model_error);
  }
  const pipelines::ScanArm* arm = robot ? &robot->arm : nullptr;
  if (robot) s.kinematics = robot->kin;

  const pipelines::HandEyeStage he = pipelines::calibrate_hand_eye(cfg, world, arm);
  pipelines::add_hand_eye(s, world, he, arm);
  // Camera-pose priors of the pose graph: hand-eye + robot noise + the believed model's own error.
  s.priors = pipelines::registration_priors(cfg, model_error, he.std_translation_m, he.std_rotation_rad);

  const pipelines::ScanCampaignInput in{frames_definition(cfg, believed_path, true_path), output, "--output", stop};
  s.campaign = pipelines::run_scan_campaign_stage(cfg, world, arm, he.X_used, in);
  s.campaign_s = s.campaign.time_s;
  if (s.campaign.paused) return paused(s, s.campaign.measured, s.campaign.remaining);

  const pipelines::ScanReconstruction r =
      pipelines::reconstruct_scan(cfg, world, arm, he.X_used, s.priors, s.campaign.dir, stop);
  if (r.paused) return paused(s, s.campaign.measured, 0);
  s.reconstruction = r.record;
  s.registration_brief = r.registration_brief;
  s.reconstruction_s = r.time_s;
  if (!r.rec.object.ok) s.reliability_issues.push_back("object pose: " + r.rec.object.failure);

  const pipelines::ScanEvaluation ev = pipelines::evaluate_scan(cfg, world, arm, r, stop);
  if (ev.paused) return paused(s, s.campaign.measured, 0);
  pipelines::add_evaluation(s, ev);
  s.time_s = seconds_since(t0);
  write_outputs(output, s, world, r);
  return s;
}

}  // namespace metrobot::jobs
