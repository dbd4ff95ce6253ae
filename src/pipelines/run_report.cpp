#include "metrobot/pipelines/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/config_json.hpp"
#include "metrobot/report/html.hpp"

namespace metrobot::pipelines {

using nlohmann::json;

namespace {

std::vector<std::string> index_row(const std::string& name, const calib::Identifiability& x) {
  return {name,
          fmt::format("{:.4g}", x.O1),
          fmt::format("{:.3g}", x.O2),
          fmt::format("{:.3g}", x.O3),
          fmt::format("{:.3g}", x.O4),
          fmt::format("{:.3g}", x.O5),
          fmt::format("{:.3g}", x.condition)};
}

}  // namespace

std::string run_report_page(const std::string& body, const std::vector<std::string>& reliability_issues) {
  report::HtmlReport page("metrobot run report");
  if (!reliability_issues.empty()) {
    std::string all;
    for (const auto& why : reliability_issues) all += (all.empty() ? "" : "; ") + why;
    page.note("Some results are not to be trusted as they stand: " + all);
  }
  page.raw(body);
  return page.str();
}

std::string run_calibration_html(const RunCalibrationSummary& r, const RunCalibrationFacts& f) {
  report::HtmlReport html("");
  const calib::ErrorStats& vb = r.identification.truth_before.overall;
  const calib::ErrorStats& va = r.identification.truth_after.overall;
  html.paragraph(fmt::format("{} — simulated hardware (embedded default), seed {}; calibration took {:.1f} s in total.",
                             f.version, f.seed, f.elapsed_s));
  html.heading("1. Kinematic calibration");
  html.raw(fmt::format(
      "<p><b>Accuracy on {} fresh configurations: mean marker error {:.3f} mm before, {:.4f} mm "
      "after calibration</b> (RMS {:.3f} → {:.4f} mm, max {:.3f} → {:.4f} mm, against the "
      "simulator's noise-free truth; tracker noise {:.2f} mm per axis).</p>\n",
      f.validation, vb.mean_mm, va.mean_mm, vb.rms_mm, va.rms_mm, vb.max_mm, va.max_mm, 1e3 * f.tracker_noise_m));
  if (r.measure.is_object()) {
    html.paragraph(fmt::format(
        "Measured as a lab measures (`metrobot calibrate measure`): the simulated driver moved the arm through the "
        "{} configurations (selected, then validation) on the durable campaign runner, the simulated tracker saw "
        "the true arm; {} configurations measured ({} for the identification, {} for validation), {} marker "
        "observations, {} occluded. Journal and files in {}.",
        r.measure.value("configurations", 0), r.measure.value("rows", 0), r.calibration_rows, r.validation_rows,
        r.measure.value("observations", 0), r.measure.value("missing", 0),
        f.measure_shown.empty() ? std::string("calibration/measure/") : f.measure_shown));
  }
  html.raw(r.identification_html);
  html.raw(
      "<p>Details: <a href=\"calibration/report.html\">calibration report</a>, "
      "<a href=\"calibration/calibration.json\">calibration.json</a>, "
      "<a href=\"calibration/calibrated.urdf\">calibrated.urdf</a>.</p>\n");
  html.figure(budget_curve_svg(r.curve),
              "Validation RMS error (vs truth) after calibration with K configurations: chosen by maximising the "
              "identifiability index O1 from the candidate pool, or drawn at random from it (mean ± std over " +
                  std::to_string(f.random_draws) + " draws).");
  html.table({"index (scaled Jacobian)", "O1", "O2", "O3", "O4", "O5", "condition"},
             {index_row("selected " + std::to_string(f.select), r.selected_index),
              index_row("random " + std::to_string(f.select), r.random_index)});
  return html.body();
}

json run_plan_json(const PlanSummary& pr) {
  return {{"total", pr.total()},
          {"reachable", pr.reachable},
          {"counts", pr.counts},
          {"median_ik_time_s", pr.median_ik_time_s},
          {"median_planning_time_s", pr.median_planning_time_s}};
}

json run_campaign_json(const CampaignRunSummary& cr, const std::string& journal) {
  const auto& st = cr.status;
  return {{"total", st.total},          {"measured", st.measured.size()}, {"skipped", st.skipped.size()},
          {"failed", st.failed.size()}, {"exit_status", cr.exit_status},  {"journal", journal}};
}

std::string run_cell_html(const PlanSummary& pr, const CampaignRunSummary& cr, const RunCellFacts& f) {
  report::HtmlReport html("");
  html.heading("2. Robot cell: reachability of a measurement campaign");
  std::string counts;
  for (const auto& [k, v] : pr.counts) counts += fmt::format("{} {}, ", k, v);
  html.paragraph(fmt::format(
      "{} trajectory ({} poses) around the studied object of {}, planned with the calibrated "
      "URDF: {}median IK {:.1f} ms per pose, median planning {:.1f} ms per waypoint.",
      pr.trajectory, pr.total(), f.cell_shown, counts, 1e3 * pr.median_ik_time_s, 1e3 * pr.median_planning_time_s));
  html.figure(f.reachability_svg,
              "Waypoints reachable (green) and not (by reason) in the cell, top and side views (base frame). "
              "Details per waypoint: cell/plan.json.");
  const auto& st = cr.status;
  html.heading("Durable measurement campaign (simulated)", 3);
  html.paragraph(
      fmt::format("24 poses on half-sphere rings (latitudes π/3, π/4, π/6, radius 0.2 m) around the studied object, "
                  "simulated robot with 10% protective stops and a simulated device with 10% failures, both retried: "
                  "{} measured, {} skipped (unreachable), {} failed. Journal (one fsynced, checksummed event per line; "
                  "`metrobot campaign status --journal {}`) and data files in campaign/journal/.",
                  st.measured.size(), st.skipped.size(), st.failed.size(), f.journal_shown));
  return html.body();
}

std::string run_rings_campaign_yaml(unsigned long seed, const std::string& robot_urdf, const std::string& tool_link,
                                    const std::string& cell) {
  return fmt::format(
      "# metrobot run: short simulated campaign with the calibrated robot\n"
      "campaign: {{id: run-rings, seed: {0}}}\n"
      "robot: {{urdf: \"{1}\", tool_link: {2}}}\n"
      "cell: \"{3}\"\n"
      "trajectory: {{type: rings, radius: 0.2, count: 8, latitudes: [1.0471975511965976, 0.7853981633974483, "
      "0.5235987755982988]}}\n"
      "execution: {{velocity_scaling: 0.3, acceleration_scaling: 0.3, move_retries: 2, measure_retries: 2}}\n"
      "driver: {{type: simulated, time_scale: 0.02, protective_stop_probability: 0.1, seed: {0}}}\n"
      "device: {{type: simulated, settle_time_s: 0.5, measure_time_s: 1.0, failure_probability: 0.1, seed: {0}}}\n",
      seed, robot_urdf, tool_link, cell);
}

namespace {

/// "10-view ring of the 100 mm bunny".
std::string scan_what(const ScanRunConfig& sc) {
  return fmt::format("{}-view {} of the {:.0f} mm {}", sc.count, to_string(sc.trajectory), 1e3 * sc.object_size_m,
                     sc.object);
}

/// With a true robot under the model the estimate also absorbs the constant
/// tool error: the errors against the model-equivalent truth when there is one.
const handeye::PoseError& handeye_before(const ScanRunSummary& sr) {
  return sr.has_model_equivalent ? sr.initial_error_vs_model_equivalent : sr.initial_error;
}
const handeye::PoseError& handeye_after(const ScanRunSummary& sr) {
  return sr.has_model_equivalent ? sr.used_error_vs_model_equivalent : sr.used_error;
}

std::vector<std::string> scan_comparison_row(const std::string& name, const ScanRunSummary& r) {
  const auto& obj = r.evaluation.object_pose;
  return {name,
          fmt::format("{:.3f}",
                      1e3 * (r.kinematics && r.kinematics->has_view_error ? r.kinematics->view_error_rms_m : NAN)),
          fmt::format("{:.3f} / {:.3f}",
                      1e3 * (r.has_model_equivalent ? r.used_error_vs_model_equivalent.translation_m : NAN),
                      1e3 * (r.has_model_equivalent ? r.used_error_vs_model_equivalent.rotation_rad : NAN)),
          fmt::format("{:.3f}", 1e3 * r.evaluation.camera_rms_kinematic_m),
          fmt::format("{:.3f}", 1e3 * (obj.ok ? obj.error.translation_m : NAN)),
          fmt::format("{:.3f}", 1e3 * r.chamfer_m()),
          fmt::format("{:.3f}", r.fscore_0_5mm()),
          fmt::format("{:.3f}", r.fscore_1mm())};
}

}  // namespace

json run_scan_json(const ScanRunSummary& sr, const ScanRunSummary* nominal) {
  const handeye::PoseError& he_before = handeye_before(sr);
  const handeye::PoseError& he_after = handeye_after(sr);
  json j = {{"what", scan_what(sr.config)},
            {"handeye_before_m", he_before.translation_m},
            {"handeye_before_rad", he_before.rotation_rad},
            {"handeye_after_m", he_after.translation_m},
            {"handeye_after_rad", he_after.rotation_rad},
            {"calibration_poses", sr.calibration ? sr.calibration->poses : 0},
            {"chamfer_m", sr.chamfer_m()},
            {"fscore_0_5mm", sr.fscore_0_5mm()},
            {"fscore_1mm", sr.fscore_1mm()},
            {"hausdorff95_m", sr.hausdorff95_m()},
            {"time_s", sr.time_s}};
  if (nominal) {
    j["nominal"] = nominal->summary_json();
    j["calibrated"] = sr.summary_json();
  }
  return j;
}

std::string run_scan_html(const ScanRunSummary& sr, const ScanRunSummary* nominal) {
  const ScanRunConfig& sc = sr.config;
  const handeye::PoseError& he_before = handeye_before(sr);
  const handeye::PoseError& he_after = handeye_after(sr);
  report::HtmlReport html("");
  html.paragraph(fmt::format(
      "A simulated {} depth camera on the flange scans the {} (a {}-view {} at radius {:.2f} m). The hand-eye "
      "transform is first calibrated on the robot from {} poses around a target where the object will be "
      "({}): its error drops from {:.2f} mm / {:.2f} mrad to {:.3f} mm / {:.3f} mrad "
      "(against the truth the believed model can represent). One depth frame per waypoint goes "
      "through the durable campaign runner with its joint state; clouds are placed by kinematics + hand-eye, "
      "registered ({}) and fused (TSDF) into a mesh in the robot frame, {:.1f} s in all.",
      sc.camera, scan_what(sc), sc.count, to_string(sc.trajectory), sc.radius_m,
      sr.calibration ? sr.calibration->poses : 0,
      sc.handeye_method == handeye::Method::Refined ? std::string("closed form, then Ceres refinement")
                                                    : std::string(handeye::to_string(sc.handeye_method)),
      1e3 * he_before.translation_m, 1e3 * he_before.rotation_rad, 1e3 * he_after.translation_m,
      1e3 * he_after.rotation_rad,
      sc.reconstruction.registration.method == scan::RegistrationMethod::PoseGraph
          ? std::string("point-to-plane ICP in a pose graph that keeps the kinematic priors")
      : sc.reconstruction.registration.method == scan::RegistrationMethod::Sequential
          ? std::string("sequential point-to-plane ICP")
          : std::string("no registration: kinematics and hand-eye only"),
      sr.time_s));
  std::vector<std::vector<std::string>> rows;
  const scan::EvaluationResult& ev = sr.evaluation.mesh;
  for (const bool aligned : {false, true}) {
    if (aligned && !ev.has_aligned) continue;
    const scan::QualityMetrics& q = aligned ? ev.aligned : ev.absolute;
    rows.push_back({aligned ? "after best alignment (shape)" : "robot frame (absolute)",
                    fmt::format("{:.3f}", 1e3 * q.chamfer_m), fmt::format("{:.3f}", 1e3 * q.accuracy.mean_m),
                    fmt::format("{:.3f}", 1e3 * q.completeness.mean_m), fmt::format("{:.3f}", 1e3 * q.hausdorff95_m)});
  }
  html.table(
      {"mesh vs reference, observed part", "Chamfer (mm)", "accuracy (mm)", "completeness (mm)", "Hausdorff 95 % (mm)"},
      rows);
  html.paragraph(
      fmt::format("F-score in the robot frame: {:.3f} at 0.5 mm, {:.3f} at 1 mm.", sr.fscore_0_5mm(), sr.fscore_1mm()));
  html.raw(
      "<p>Details: <a href=\"scan/report.html\">scan report</a>, mesh scan/mesh.ply, poses, hand-eye and "
      "frames in scan/.</p>\n");
  if (!nominal) return html.body();
  // The seed's open question: what does the kinematic calibration change
  // downstream? The same scan (same seed, same true robot) with the nominal
  // URDF believed instead of the calibrated one.
  html.heading("What the kinematic calibration changes", 3);
  html.paragraph(
      "The simulated arm that moves is the calibration's true robot (calibration/true.urdf). The same scan, "
      "same seed, run twice: believing the calibrated URDF (above) and believing the nominal one. The hand-eye "
      "calibration runs with the believed model, so it absorbs part of the kinematic error near the object; "
      "what remains shows in the robot frame. Model error: camera position from the believed FK vs the true one "
      "after the constant base and tool frames (B, E) that no calibration sees are registered out.");
  html.table(
      {"believed model", "model error at the views, RMS (mm)",
       "hand-eye error (mm / mrad) vs E X, the truth the model can hold", "camera position error, kinematic (mm RMS)",
       "object position error (mm)", "Chamfer (mm)", "F@0.5mm", "F@1mm"},
      {scan_comparison_row("calibrated URDF", sr), scan_comparison_row("nominal URDF", *nominal)});
  return html.body();
}

namespace {
bool compared(const AcousticCampaignSummary& calibrated, const AcousticCampaignSummary* nominal) {
  return nominal && nominal->finished && calibrated.finished;
}
}  // namespace

json run_acoustics_json(const AcousticCampaignSummary& calibrated, const AcousticCampaignSummary* nominal,
                        const NoiseStudyResult* nr) {
  json j = calibrated.to_json();
  if (compared(calibrated, nominal)) j["nominal"] = nominal->to_json();
  if (nr)
    j["noise_study"] = {{"points", nr->points},
                        {"error_unbiased", nr->error_unbiased},
                        {"error_biased", nr->error_biased},
                        {"gain_unbiased", nr->gain_unbiased},
                        {"gain_biased", nr->gain_biased},
                        {"expected_biased_gain", nr->expected_biased_gain}};
  return j;
}

std::string run_acoustics_html(const AcousticCampaignSummary& calibrated, const std::string& campaign_html,
                               const AcousticCampaignSummary* nominal, const NoiseStudyResult* nr) {
  report::HtmlReport html("");
  html.heading("Spherical microphone campaign and field reconstruction", 3);
  html.raw(campaign_html);
  if (compared(calibrated, nominal)) {
    html.heading("What the kinematic calibration changes in the field", 3);
    html.paragraph(fmt::format(
        "The arm that carries the microphone is the calibration's simulated true robot; the software records "
        "where the model it believes puts the microphone. The same campaign, same seed, believing the "
        "calibrated URDF and the nominal one ({} and {} points reached). Relative L2 error of the "
        "prediction on the {:.2f} m circle against the analytic source: a position error d shifts the phase "
        "by k d, so the nominal model's millimetres matter more as the frequency rises.",
        calibrated.measured, nominal->measured, calibrated.circle_radius_m));
    std::vector<std::vector<std::string>> rows;
    const auto& fc = calibrated.frequencies;
    const auto& fn = nominal->frequencies;
    for (size_t i = 0; i < fc.size() && i < fn.size(); ++i)
      rows.push_back({fmt::format("{:g}", fc[i].frequency_hz), fmt::format("{:.2e}", fc[i].relative_l2_error),
                      fmt::format("{:.2e}", fn[i].relative_l2_error),
                      fmt::format("{:.1f}", fn[i].relative_l2_error / std::max(1e-12, fc[i].relative_l2_error))});
    html.table({"frequency (Hz)", "error, calibrated URDF", "error, nominal URDF", "nominal / calibrated"}, rows);
  }
  html.raw(
      "<p>Details: <a href=\"acoustics/report.html\">acoustic report</a>, measurements in "
      "acoustics/measurements.csv, predictions in acoustics/prediction.csv.</p>\n");
  if (nr) {
    html.heading("Measurement noise: unbiased model vs the reference setup's", 3);
    html.raw(nr->html);
  }
  return html.body();
}

std::string run_calibration_campaign_yaml(unsigned long seed, const std::string& nominal_urdf,
                                          const std::string& true_urdf, const std::string& tool_link,
                                          const std::string& truth_json, const calib::SimulationOptions& o) {
  return fmt::format(
      "# metrobot run: the calibration's tracker campaign (calibrate measure); the software believes the nominal "
      "URDF, the simulated true robot moves, the simulated tracker sees it\n"
      "campaign: {{id: run-calibration, seed: {0}}}\n"
      "robot: {{urdf: \"{1}\", true_urdf: \"{2}\", tool_link: {3}}}\n"
      "trajectory: {{type: joints, file: configs.csv}}\n"
      "driver: {{type: simulated, time_scale: 0.002, seed: {0}}}\n"
      "device: {{type: tracker, truth: \"{4}\", noise_m: {5}, frames: 1, occlusion_probability: {6}, "
      "outlier_probability: {7}, outlier_magnitude_m: {8}, seed: {0}}}\n",
      seed, nominal_urdf, true_urdf, tool_link, truth_json, config::format_value(o.tracker_noise_m),
      config::format_value(o.occlusion_probability), config::format_value(o.outlier_probability),
      config::format_value(o.outlier_magnitude_m));
}

std::string run_acoustic_campaign_yaml(unsigned long seed, const std::string& believed_urdf,
                                       const std::string& true_urdf, const std::string& tool_link,
                                       const std::string& cell, const std::string& id) {
  return fmt::format(
      "# metrobot run: simulated acoustic campaign; the software believes {4}, the "
      "simulated true robot moves\n"
      "campaign: {{id: {5}, seed: {0}}}\n"
      "robot: {{urdf: \"{1}\", true_urdf: \"{6}\", tool_link: {2}}}\n"
      "cell: \"{3}\"\n"
      "trajectory: {{type: acoustic_mesh, diameter: 0.5, resolution: 0.05, elements: P1}}\n"
      "execution: {{velocity_scaling: 0.5, acceleration_scaling: 0.5, move_retries: 2, measure_retries: 2}}\n"
      "driver: {{type: simulated, time_scale: 0.005, seed: {0}}}\n"
      "device: {{type: microphone, source: "
      "\"monopole:0.53,0.02,0.47+pointdipole:0.48,-0.01,0.45,1,0.5,0.2,0.05\", "
      "frequencies: \"250,500,1000,1500\", sigma_position: 0.0002, sigma_measure: 0.01, "
      "settle_time_s: 0.3, measure_time_s: 1.0, seed: {0}}}\n",
      seed, believed_urdf, tool_link, cell, std::filesystem::path(believed_urdf).filename().string(), id, true_urdf);
}

}  // namespace metrobot::pipelines
