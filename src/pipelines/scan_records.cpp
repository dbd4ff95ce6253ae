// The JSON records of the scan stages (report.json's sections) and the
// summary of `scan run`.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/pipelines/scan_summary.hpp"

using nlohmann::json;

namespace metrobot::pipelines {
namespace {

json pose_json(const Iso3& T) { return to_rows(T); }

json edges_json(const scan::RegistrationResult& r) {
  json a = json::array();
  for (const auto& e : r.edges)
    a.push_back({{"source", e.source},
                 {"target", e.target},
                 {"loop_closure", e.loop_closure},
                 {"used", e.used},
                 {"fitness", e.fitness},
                 {"inlier_rmse_m", e.inlier_rmse_m},
                 {"correction_translation_m", e.correction_translation_m},
                 {"correction_rotation_rad", e.correction_rotation_rad},
                 {"note", e.note}});
  return a;
}

json metrics_json(const scan::QualityMetrics& q) {
  json f = json::array();
  for (const auto& s : q.fscores)
    f.push_back(
        {{"threshold_m", s.threshold_m}, {"precision", s.precision}, {"recall", s.recall}, {"fscore", s.fscore}});
  return {{"accuracy_mean_m", q.accuracy.mean_m},
          {"accuracy_p95_m", q.accuracy.p95_m},
          {"completeness_mean_m", q.completeness.mean_m},
          {"completeness_p95_m", q.completeness.p95_m},
          {"chamfer_m", q.chamfer_m},
          {"hausdorff95_m", q.hausdorff95_m},
          {"fscores", f}};
}

json issues_json(const std::vector<std::pair<int, std::string>>& v, const char* id) {
  json a = json::array();
  for (const auto& [k, why] : v) a.push_back({{id, k}, {"reason", why}});
  return a;
}

}  // namespace

json pose_error_json(const handeye::PoseError& e) {
  return {{"translation_m", e.translation_m}, {"rotation_rad", e.rotation_rad}};
}

json registration_json(const scan::RegistrationResult& r) {
  return {{"method", to_string(r.method)},
          {"frames", r.T_base_camera.size()},
          {"edges", edges_json(r)},
          {"correction_translation_m", r.correction_translation_m},
          {"correction_rotation_rad", r.correction_rotation_rad},
          {"time_s", r.time_s},
          {"brief_report", r.brief_report()}};
}

json reconstruction_json(const scan::Reconstruction& rec) {
  json j;
  j["registration"] = registration_json(rec.registration);
  j["fusion"] = {{"frames_integrated", rec.fusion.frames_integrated},
                 {"mesh_vertices", rec.fusion.mesh.vertices_m.size()},
                 {"mesh_triangles", rec.fusion.mesh.triangles.size()},
                 {"cloud_points", rec.fusion.cloud.points_m.size()},
                 {"pixels_integrated", rec.fusion.pixels_integrated},
                 {"pixels_dropped_at_edges", rec.fusion.pixels_dropped_at_edges},
                 {"time_s", rec.fusion.time_s}};
  j["object_pose"] = {{"method", rec.object.method},
                      {"ok", rec.object.ok},
                      {"T_base_object", rec.object.ok ? pose_json(rec.object.T_base_object) : json(nullptr)},
                      {"centroid_m", {rec.object.centroid_m.x(), rec.object.centroid_m.y(), rec.object.centroid_m.z()}},
                      {"fitness", rec.object.fitness},
                      {"inlier_rmse_m", rec.object.inlier_rmse_m}};
  if (!rec.object.ok) j["object_pose"]["failure"] = rec.object.failure;
  j["time_s"] = rec.time_s;
  return j;
}

json evaluation_json(const scan::EvaluationResult& e) {
  json j = {{"absolute", metrics_json(e.absolute)},
            {"reconstruction_points", e.reconstruction_points},
            {"reference_samples", e.reference_samples},
            {"observed_samples", e.observed_samples},
            {"masked", e.masked},
            {"brief_report", e.brief_report()}};
  if (e.has_aligned) {
    j["aligned"] = metrics_json(e.aligned);
    j["T_reference_reconstruction"] = pose_json(e.T_reference_reconstruction);
  }
  return j;
}

double fscore_at(const scan::QualityMetrics& q, double tau) {
  for (const auto& s : q.fscores)
    if (std::abs(s.threshold_m - tau) < 1e-9) return s.fscore;
  return NAN;
}

json ScanKinematics::to_json() const {
  json kin = {{"believed_urdf", believed_urdf}, {"tool_link", tool_link}};
  if (!true_urdf.empty()) {
    kin["true_urdf"] = true_urdf;
    kin["base_registration"] = {
        {"method",
         "cell survey: tracker poses of a flange marker body at random configurations, AX = ZB closed "
         "form then ML refinement (handeye module, eye-to-hand form)"},
        {"configurations", configurations},
        {"tracker_noise_m", tracker_noise_m},
        {"T_believed_truebase", pose_json(T_believed_truebase)},
        {"T_believedflange_trueflange", pose_json(T_believedflange_trueflange)},
        {"rms_residual_m", rms_residual_m},
        {"rms_residual_rad", rms_residual_rad},
        {"sigma0", sigma0},
        {"brief_report", survey_brief},
        {"note",
         "the believed base frame in the cell, from a simulated tracker survey with its noise (B: how the "
         "true robot sits in the frame the user works in; E: the constant tool part the hand-eye "
         "transform absorbs, used for scoring only)"}};
  }
  kin["model_error"] = {{"translation_m", model_error_translation_m},
                        {"rotation_rad", model_error_rotation_rad},
                        {"source", model_error_source}};
  if (has_view_error) kin["model_error_at_views_m"] = {{"rms", view_error_rms_m}, {"max", view_error_max_m}};
  return kin;
}

json HandEyeCalibration::to_json() const {
  json j = json::object();
  if (on_robot)
    j = {{"stations", stations},
         {"reached", poses},
         {"rerolled", rerolled},
         {"unreachable", issues_json(unreachable, "station")},
         {"T_base_target_believed", pose_json(T_base_target_believed)}};
  j["poses"] = poses;
  j["method"] = method;
  j["T_flange_camera"] = pose_json(X);
  if (on_robot) {
    j["T_base_target_estimated"] = pose_json(T_base_target_estimated);
    j["target_offset_from_believed_m"] = target_offset_from_believed_m;
    j["target_error_vs_truth_m"] = target_error_vs_truth_m;
  }
  j["error"] = pose_error_json(error);
  j["brief_report"] = brief_report;
  return j;
}

json ScanCampaign::to_json() const {
  json c = {{"placement", pipelines::to_string(placement)}, {"dir", dir}, {"measured", measured}};
  if (placement == ScanPlacement::Direct) {
    c["note"] = "direct placement: flange poses set from the stations, no robot kinematics or planning";
    return c;
  }
  c["reachable"] = reachable;
  c["skipped"] = skipped;
  c["failed"] = failed;
  c["measured_this_run"] = measured_this_run;
  if (resumed_with_measured >= 0) c["resumed_with_measured"] = resumed_with_measured;
  c["unreachable"] = issues_json(unreachable, "waypoint");
  return c;
}

json ObjectPoseCheck::to_json() const {
  json j = {{"method", method},
            {"ok", ok},
            {"T_base_object", ok ? pose_json(T_base_object) : json(nullptr)},
            {"T_base_object_truth", pose_json(T_base_object_truth)},
            {"error_translation_m", ok ? json(error.translation_m) : json(nullptr)},
            {"error_rotation_rad", ok ? json(error.rotation_rad) : json(nullptr)}};
  if (!ok) j["failure"] = failure;
  return j;
}

json ScanRunSummary::summary_json() const {
  json s = {{"chamfer_m", chamfer_m()},
            {"fscore_0_5mm", fscore_0_5mm()},
            {"fscore_1mm", fscore_1mm()},
            {"hausdorff95_m", hausdorff95_m()},
            {"handeye_error_used_translation_m", used_error.translation_m},
            {"handeye_error_used_rotation_rad", used_error.rotation_rad},
            {"camera_position_rms_error_kinematic_m", evaluation.camera_rms_kinematic_m},
            {"object_pose_error_m", evaluation.object_pose.to_json()["error_translation_m"]}};
  if (kinematics && kinematics->has_view_error) s["kinematic_model_error_rms_m"] = kinematics->view_error_rms_m;
  if (has_model_equivalent) {
    s["handeye_error_model_equivalent_translation_m"] = used_error_vs_model_equivalent.translation_m;
    s["handeye_error_model_equivalent_rotation_rad"] = used_error_vs_model_equivalent.rotation_rad;
  }
  return s;
}

json ScanRunSummary::to_json() const {
  if (paused)
    return {{"paused", true},
            {"seed", seed},
            {"campaign", {{"dir", campaign.dir}, {"measured", campaign.measured}, {"remaining", campaign.remaining}}}};
  json r = {{"metrobot", version}, {"config", config.to_json()}, {"seed", seed}};
  r["handeye"] = {{"T_flange_camera_truth", pose_json(X_true)},
                  {"T_flange_camera_initial", pose_json(X_initial)},
                  {"initial_error", pose_error_json(initial_error)},
                  {"used_error", pose_error_json(used_error)}};
  if (calibration) r["handeye"]["calibration"] = calibration->to_json();
  if (has_model_equivalent) {
    r["handeye"]["used_error_vs_model_equivalent"] = pose_error_json(used_error_vs_model_equivalent);
    r["handeye"]["initial_error_vs_model_equivalent"] = pose_error_json(initial_error_vs_model_equivalent);
  }
  if (kinematics) r["kinematics"] = kinematics->to_json();
  r["registration_priors"] = {
      {"translation_m", priors.translation_m}, {"rotation_rad", priors.rotation_rad}, {"source", priors.source}};
  r["campaign"] = campaign.to_json();
  r["reconstruction"] = reconstruction;
  r["object_pose"] = evaluation.object_pose.to_json();
  r["camera_position_rms_error_m"] = {{"kinematic", evaluation.camera_rms_kinematic_m},
                                      {"registered", evaluation.camera_rms_registered_m}};
  r["evaluation"] = {{"mesh", evaluation_json(evaluation.mesh)}};
  if (evaluation.noise_floor) r["evaluation"]["noise_floor_mesh"] = evaluation_json(*evaluation.noise_floor);
  json timing = {{"campaign_s", campaign_s}, {"reconstruction_s", reconstruction_s}, {"evaluation_s", evaluation_s}};
  if (handeye_s) timing["handeye_s"] = *handeye_s;
  r["timing"] = timing;
  r["time_s"] = time_s;
  r["reliable"] = reliable();
  r["reliability_issues"] = reliability_issues;
  r["summary"] = summary_json();
  return r;
}

json ScanRunSummary::handeye_json() const {
  const double st = handeye_std_translation_m, sr = handeye_std_rotation_rad;
  return {{"T_flange_camera", pose_json(X_used)},
          {"T_flange_camera_std", {{"rotation_rad", {sr, sr, sr}}, {"translation_m", {st, st, st}}}},
          {"prior_sigma_translation_m", priors.translation_m},
          {"prior_sigma_rotation_rad", priors.rotation_rad},
          {"prior_source", priors.source},
          {"note",
           "estimate used by scan run; std: its uncertainty (RMS per axis); "
           "prior_sigma_*: the camera-pose priors of its pose graph (hand-eye, robot "
           "noise and model error), used by `scan reconstruct`"}};
}

RegistrationPriors registration_priors(const ScanRunConfig& cfg, double model_t, double model_r,
                                       const std::string& model_source, double he_t, double he_r) {
  RegistrationPriors p;
  if (cfg.priors_given) {
    p.translation_m = cfg.reconstruction.registration.prior_sigma_translation_m;
    p.rotation_rad = cfg.reconstruction.registration.prior_sigma_rotation_rad;
    p.source = "reconstruction.prior_sigma_translation_m / prior_sigma_rotation_rad";
    return p;
  }
  p.translation_m =
      std::sqrt(he_t * he_t + cfg.robot_sigma_translation_m * cfg.robot_sigma_translation_m + model_t * model_t);
  p.rotation_rad =
      std::sqrt(he_r * he_r + cfg.robot_sigma_rotation_rad * cfg.robot_sigma_rotation_rad + model_r * model_r);
  // Never exactly zero (the pose graph needs finite information).
  p.translation_m = std::max(p.translation_m, 1e-6);
  p.rotation_rad = std::max(p.rotation_rad, 1e-6);
  p.source = fmt::format(
      "hand-eye {:.3f} mm / {:.3f} mrad, robot noise {:.3f} mm / {:.3f} mrad, model error {:.3f} mm / "
      "{:.3f} mrad ({}), in quadrature",
      1e3 * he_t, 1e3 * he_r, 1e3 * cfg.robot_sigma_translation_m, 1e3 * cfg.robot_sigma_rotation_rad, 1e3 * model_t,
      1e3 * model_r, model_source);
  return p;
}

std::string ScanRunSummary::brief_report() const {
  if (paused)
    return fmt::format("paused after {} of the frames ({} remaining); run the same command again to resume\n",
                       campaign.measured, campaign.remaining);
  std::string s = registration_brief + "\n";
  s += fmt::format("hand-eye used: {:.3f} mm / {:.3f} mrad from the truth; seed {}\n", used_error.translation_m * 1e3,
                   used_error.rotation_rad * 1e3, seed);
  if (has_model_equivalent)
    s += fmt::format(
        "  ({:.3f} mm / {:.3f} mrad from the truth the believed model can hold; its own error at the views "
        "{:.3f} mm RMS)\n",
        used_error_vs_model_equivalent.translation_m * 1e3, used_error_vs_model_equivalent.rotation_rad * 1e3,
        (kinematics ? kinematics->view_error_rms_m : NAN) * 1e3);
  s += fmt::format(
      "robot frame, observed part: Chamfer {:.3f} mm, F@0.5mm {:.3f}, F@1mm {:.3f}, Hausdorff95 {:.3f} mm\n",
      chamfer_m() * 1e3, fscore_0_5mm(), fscore_1mm(), hausdorff95_m() * 1e3);
  return s;
}

}  // namespace metrobot::pipelines
