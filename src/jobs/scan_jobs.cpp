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
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/objects.hpp"

namespace fs = std::filesystem;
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
  const auto frames = scan::read_frames(job.frames);
  const std::string he_path = hand_eye_file(job);
  const bool identity = he_path == "identity";
  const HandEyeInput he = identity ? HandEyeInput{} : read_hand_eye_json(he_path);
  scan::ReconstructOptions o;
  o.stop = stop;
  o.registration.method = scan::registration_method_from_string(job.method, "--method");
  if (he.has_priors) {
    // The priors `scan run` used (hand-eye, robot noise and model error).
    o.registration.prior_sigma_translation_m = he.prior_sigma_translation_m;
    o.registration.prior_sigma_rotation_rad = he.prior_sigma_rotation_rad;
  } else if (he.has_std) {
    // Priors: hand-eye std combined with the arm's repeatability (the model's own error is not known here).
    o.registration.prior_sigma_translation_m = std::hypot(he.std_translation_m, kRobotRepeatabilityTranslation_m);
    o.registration.prior_sigma_rotation_rad = std::hypot(he.std_rotation_rad, kRobotRepeatabilityRotation_rad);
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
  const scan::Reconstruction rec = scan::reconstruct(frames, he.T_flange_camera, o, ref.get(),
                                                     ref && !job.reference_pose.empty() ? &T_init : nullptr);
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

ModelError believed_model_error(const pipelines::ScanRunConfig& cfg, const std::string& believed_urdf, double lever_m) {
  ModelError m;
  const double lever = std::max(lever_m, 0.3);
  if (cfg.model_error_m >= 0) {
    m.translation_m = cfg.model_error_m;
    m.source = "robot.model_error_m";
  } else if (cfg.placement == pipelines::ScanPlacement::Direct) {
    m.source = "direct placement (no kinematic model)";
  } else {
    m = model_error_of(believed_urdf, lever_m);
  }
  m.rotation_rad = m.translation_m / lever;
  return m;
}

namespace {

// The arm of a runner scan: the believed model and, if given, the true robot
// under it, placed by a simulated cell survey (sim_arm.hpp).
struct ScanRobot {
  std::unique_ptr<RobotModel> model, true_model;
  std::unique_ptr<KinematicChain> chain, true_chain;
  plan::Environment free_space;  // the scan has no cell: free space around the object
  std::unique_ptr<plan::CollisionWorld> world;
  pipelines::ScanArm arm;
  pipelines::ScanKinematics kin;
};

std::unique_ptr<ScanRobot> load_scan_robot(const pipelines::ScanRunConfig& cfg, const std::string& believed_path,
                                           const std::string& true_path, const ModelError& model_error) {
  auto r = std::make_unique<ScanRobot>();
  r->model = std::make_unique<RobotModel>(RobotModel::from_urdf_file(believed_path));
  const std::string tip = default_tool_link(*r->model);
  r->chain = std::make_unique<KinematicChain>(r->model->chain(tip, "", "robot.urdf"));
  r->world = std::make_unique<plan::CollisionWorld>(*r->model, *r->chain, r->free_space);
  r->arm = {r->chain.get(),   nullptr,       r->world.get(),         Iso3::Identity(),
            Iso3::Identity(), believed_path, default_home(*r->chain)};
  r->kin.believed_urdf = believed_path;
  r->kin.tool_link = tip;
  r->kin.model_error_translation_m = model_error.translation_m;
  r->kin.model_error_rotation_rad = model_error.rotation_rad;
  r->kin.model_error_source = model_error.source;
  if (true_path.empty()) return r;
  r->true_model = std::make_unique<RobotModel>(RobotModel::from_urdf_file(true_path));
  r->true_chain = std::make_unique<KinematicChain>(r->true_model->chain(tip, "", "robot.true_urdf"));
  if (r->true_chain->active_joint_names() != r->chain->active_joint_names())
    throw InputError(true_path, 0, "robot.true_urdf", "its joints differ from robot.urdf's (not the same arm)");
  Rng rng_base(cfg.seed * 7 + 3);
  const CellSurvey s = survey_cell(*r->chain, *r->true_chain, model_error, cfg.robot_sigma_translation_m,
                                   cfg.robot_sigma_rotation_rad, cfg.source, rng_base);
  r->arm.truth = r->true_chain.get();
  r->arm.T_world_truebase = s.T_believed_truebase;
  r->arm.T_tool = s.T_believedflange_trueflange;
  auto& k = r->kin;
  k.true_urdf = true_path;
  k.T_believed_truebase = s.T_believed_truebase;
  k.T_believedflange_trueflange = s.T_believedflange_trueflange;
  k.configurations = s.configurations;
  k.tracker_noise_m = kTrackerNoise_m;
  k.rms_residual_m = s.residual_translation_rms_m;
  k.rms_residual_rad = s.residual_rotation_rms_rad;
  k.sigma0 = s.sigma0;
  k.survey_brief = s.brief;
  return r;
}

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
  s.X_true = world.X_true;
  s.X_initial = world.X_initial;
  s.initial_error = handeye::pose_error(world.X_initial, world.X_true);
  const bool runner = cfg.placement == pipelines::ScanPlacement::Runner;
  const std::string believed_path = runner ? resolve_robot(cfg.robot) : "";
  const std::string true_path = cfg.true_robot.empty() ? "" : resolve_robot(cfg.true_robot);
  const ModelError model_error = believed_model_error(cfg, believed_path, world.centre.norm());
  std::unique_ptr<ScanRobot> robot;
  if (runner) robot = load_scan_robot(cfg, believed_path, true_path, model_error);
  const pipelines::ScanArm* arm = robot ? &robot->arm : nullptr;
  if (robot) s.kinematics = robot->kin;

  const pipelines::HandEyeStage he = pipelines::calibrate_hand_eye(cfg, world, arm);
  s.X_used = he.X_used;
  s.calibration = he.calibration;
  if (he.calibration) s.handeye_s = he.calibration->time_s;
  s.handeye_std_translation_m = he.std_translation_m;
  s.handeye_std_rotation_rad = he.std_rotation_rad;
  s.used_error = handeye::pose_error(he.X_used, world.X_true);
  if (arm && arm->truth) {  // the estimate also absorbs the constant tool error E
    s.has_model_equivalent = true;
    s.used_error_vs_model_equivalent = handeye::pose_error(he.X_used, arm->T_tool * world.X_true);
    s.initial_error_vs_model_equivalent = handeye::pose_error(world.X_initial, arm->T_tool * world.X_true);
  }
  // Camera-pose priors of the pose graph: hand-eye + robot noise + the believed model's own error.
  s.priors = registration_priors(cfg, model_error, he.std_translation_m, he.std_rotation_rad);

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

  s.evaluation = pipelines::evaluate_scan(cfg, world, arm, r, stop);
  if (s.evaluation.paused) return paused(s, s.campaign.measured, 0);
  s.evaluation_s = s.evaluation.time_s;
  if (s.kinematics) {
    s.kinematics->has_view_error = s.evaluation.has_view_error;
    s.kinematics->view_error_rms_m = s.evaluation.view_error_rms_m;
    s.kinematics->view_error_max_m = s.evaluation.view_error_max_m;
  }
  s.time_s = seconds_since(t0);
  write_outputs(output, s, world, r);
  return s;
}

}  // namespace metrobot::jobs
