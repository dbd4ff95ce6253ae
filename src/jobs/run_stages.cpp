#include "metrobot/jobs/run_stages.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/calibration/integration.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/acoustic_jobs.hpp"
#include "metrobot/jobs/acoustic_report.hpp"
#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/jobs/scan_jobs.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {

std::string shown_path(const fs::path& p, const fs::path& report_dir) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(p, ec), r = fs::weakly_canonical(report_dir, ec);
  const fs::path rel = a.lexically_relative(r);
  if (!rel.empty() && *rel.begin() != "..") return rel.string();
  const fs::path data =
      fs::weakly_canonical(fs::path(find_data_file("robots/panda.urdf")).parent_path().parent_path(), ec);
  const fs::path drel = a.lexically_relative(data);
  if (!drel.empty() && *drel.begin() != "..") return (fs::path("data") / drel).string();
  return p.filename().string();
}

RunContext::RunContext(const RunConfig& config, const std::string& output)
    : cfg(config),
      t0(std::chrono::steady_clock::now()),
      markers(config.markers.empty() ? find_data_file("tools/markers7.yaml") : config.markers),
      // The shipped defaults resolved once: the cell stage uses them and the effective configuration records them.
      cell_path(config.cell_enabled && config.cell.empty() ? find_data_file("cells/table-wall.yaml") : config.cell),
      trajectory_path(config.cell_enabled && config.trajectory.empty() ? find_data_file("trajectories/sphere.yaml")
                                                                       : config.trajectory),
      in(load_robot(config.robot, config.tool_link, markers)),
      out(output),
      caldir(fs::path(output) / "calibration"),
      rng(config.seed),
      html("metrobot run report") {}

CalibrationStage run_calibration_stage(RunContext& ctx) {
  CalibrationStage r;
  const RunConfig& cfg = ctx.cfg;
  const RobotInputs& in = ctx.in;
  const std::string& markers = ctx.markers;
  const fs::path& caldir = ctx.caldir;
  Rng& rng = ctx.rng;
  std::vector<std::string>& reliability_issues = ctx.reliability_issues;
  // 1. Candidates and selection.
  spdlog::info("calibration: sampling {} candidate configurations of {}", cfg.candidates, in.robot.name());
  auto model = calib::CalibrationModel::build(in.chain, in.markers, calib::MeasurementKind::Points);
  r.n_parameters = model.n_free();
  auto pool = calib::sample_configurations(in.robot, in.chain, in.markers, cfg.candidates, cfg.sampling, rng);
  spdlog::info("calibration: selecting the {} most informative configurations (O1)", cfg.select);
  auto sel = calib::select_configurations(model, pool.configurations, cfg.select);
  std::vector<Eigen::VectorXd> qsel;
  for (int i : sel.selected) qsel.push_back(pool.configurations[i]);
  auto qval =
      calib::sample_configurations(in.robot, in.chain, in.markers, cfg.validation, cfg.sampling, rng).configurations;

  // 2. Simulated hardware: the true robot and the tracker.
  calib::TrueRobot truth = calib::make_true_robot(in.chain, in.markers, cfg.simulation, rng);
  std::vector<calib::Observation> cal_truth, val_truth;
  auto cal = calib::simulate_measurements(truth, qsel, cfg.simulation, rng, &cal_truth);
  auto val = calib::simulate_measurements(truth, qval, cfg.simulation, rng, &val_truth);
  const int M = static_cast<int>(in.markers.size());
  const int n = in.chain.dof();
  OutputSet sim(caldir.string());
  sim.add("candidates.csv", calib::format_configurations(pool.configurations));
  sim.add("selected.csv", calib::format_configurations(qsel));
  sim.add("calibration.csv", calib::format_measurements(cal, n, M));
  sim.add("validation.csv", calib::format_measurements(val, n, M));
  sim.add("validation_truth.csv", calib::format_measurements(val_truth, n, M));
  sim.add("truth.json", calib::true_robot_json(truth, in.chain, cfg.seed, cfg.simulation));
  sim.add("true.urdf",
          calib::urdf_with_chain_origins(
              in.robot, truth.chain,
              fmt::format("metrobot run, seed {}: the simulated TRUE robot (the scan and acoustic steps move it)",
                          cfg.seed),
              true));
  sim.commit();

  // 3. Identification through the same path as `metrobot calibrate identify`.
  IdentifyJob ij;
  ij.robot = in.robot_path;
  ij.tool_link = in.tool_link;
  ij.markers = markers;
  ij.measurements = sim.path("calibration.csv");
  ij.validation = sim.path("validation.csv");
  ij.validation_truth = sim.path("validation_truth.csv");
  ij.output = caldir.string();
  ij.seed = cfg.seed;
  ij.identify = cfg.identify;
  ij.noise_m = cfg.simulation.tracker_noise_m;  // the tracker's stated noise, as a user knows it from its datasheet
  r.identification = run_identify(ij, &r.identification_html);
  // What the tool can tell is wrong anywhere in the chain is collected and
  // makes the command exit 5 (the report says why at the top).
  for (const auto& why : r.identification.reliability.issues) reliability_issues.push_back("calibration: " + why);

  // 4. Accuracy versus budget: selected vs random configurations.
  spdlog::info("calibration: accuracy versus number of configurations ({} budgets)", cfg.budgets.size());
  pipelines::BudgetCurve& curve = r.curve;
  curve.metric = "validation RMS error vs truth (mm)";
  auto js = calib::candidate_jacobians(model, pool.configurations);
  auto scale = calib::column_scale(js);
  auto err_for = [&](const std::vector<Eigen::VectorXd>& qs) {
    auto obs = calib::simulate_measurements(truth, qs, cfg.simulation, rng);
    auto r = calib::identify(model, obs, cfg.identify);
    return calib::verify(model, r.T_tracker_base_fit, r.values, val_truth).overall.rms_mm;
  };
  json& curve_json = r.curve_json;
  curve_json = json::array();
  for (int b : cfg.budgets) {
    calib::SelectionOptions so;
    so.exchange_passes = 1;
    auto sb = calib::select_configurations(model, pool.configurations, b, so);
    std::vector<Eigen::VectorXd> qs;
    for (int i : sb.selected) qs.push_back(pool.configurations[i]);
    // Same number of noise draws for both, so the comparison is not one
    // noise realisation against an average.
    double es = 0;
    for (int d = 0; d < cfg.random_draws; ++d) es += err_for(qs) / cfg.random_draws;
    double sum = 0, sum2 = 0;
    for (int d = 0; d < cfg.random_draws; ++d) {
      std::vector<int> idx(pool.configurations.size());
      for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
      std::shuffle(idx.begin(), idx.end(), rng);
      std::vector<Eigen::VectorXd> qr;
      for (int k = 0; k < b; ++k) qr.push_back(pool.configurations[idx[k]]);
      const double er = err_for(qr);
      sum += er;
      sum2 += er * er;
    }
    const double mean = sum / cfg.random_draws;
    const double sd = std::sqrt(std::max(0.0, sum2 / cfg.random_draws - mean * mean));
    curve.budgets.push_back(b);
    curve.selected_mm.push_back(es);
    curve.random_mm.push_back(mean);
    curve.random_std_mm.push_back(sd);
    curve_json.push_back(
        {{"configurations", b}, {"selected_rms_mm", es}, {"random_rms_mm", mean}, {"random_std_mm", sd}});
  }
  std::vector<int> ridx(pool.configurations.size());
  for (size_t i = 0; i < ridx.size(); ++i) ridx[i] = static_cast<int>(i);
  std::shuffle(ridx.begin(), ridx.end(), rng);
  ridx.resize(cfg.select);
  r.random_index = calib::identifiability(js, ridx, scale);
  r.selected_index = sel.index;

  r.calibrated_urdf = (caldir / "calibrated.urdf").string();
  r.true_urdf = (caldir / "true.urdf").string();
  const calib::ErrorStats& vb = r.identification.truth_before.overall;
  const calib::ErrorStats& va = r.identification.truth_after.overall;
  r.before_mean_mm = vb.mean_mm;
  r.after_mean_mm = va.mean_mm;
  r.before_rms_mm = vb.rms_mm;
  r.after_rms_mm = va.rms_mm;
  r.identification_time_s = r.identification.result.time_s;
  return r;
}

void report_calibration_stage(RunContext& ctx, const CalibrationStage& r) {
  const RunConfig& cfg = ctx.cfg;
  report::HtmlReport& html = ctx.html;
  // 5. Report.
  const calib::ErrorStats& vb = r.identification.truth_before.overall;
  const calib::ErrorStats& va = r.identification.truth_after.overall;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.t0).count();
  html.paragraph(fmt::format("{} — simulated hardware (embedded default), seed {}; calibration took {:.1f} s in total.",
                             version_string(), cfg.seed, elapsed));
  html.heading("1. Kinematic calibration");
  html.raw(
      fmt::format("<p><b>Accuracy on {} fresh configurations: mean marker error {:.3f} mm before, {:.4f} mm "
                  "after calibration</b> (RMS {:.3f} → {:.4f} mm, max {:.3f} → {:.4f} mm, against the "
                  "simulator's noise-free truth; tracker noise {:.2f} mm per axis).</p>\n",
                  cfg.validation, vb.mean_mm, va.mean_mm, vb.rms_mm, va.rms_mm, vb.max_mm, va.max_mm,
                  1e3 * cfg.simulation.tracker_noise_m));
  html.raw(r.identification_html);
  html.raw(
      fmt::format("<p>Details: <a href=\"calibration/report.html\">calibration report</a>, "
                  "<a href=\"calibration/calibration.json\">calibration.json</a>, "
                  "<a href=\"calibration/calibrated.urdf\">calibrated.urdf</a>.</p>\n"));
  html.figure(pipelines::budget_curve_svg(r.curve),
              "Validation RMS error (vs truth) after calibration with K configurations: chosen by maximising the "
              "identifiability index O1 from the candidate pool, or drawn at random from it (mean ± std over " +
                  std::to_string(cfg.random_draws) + " draws).");
  html.table({"index (scaled Jacobian)", "O1", "O2", "O3", "O4", "O5", "condition"},
             {{"selected " + std::to_string(cfg.select), fmt::format("{:.4g}", r.selected_index.O1),
               fmt::format("{:.3g}", r.selected_index.O2), fmt::format("{:.3g}", r.selected_index.O3),
               fmt::format("{:.3g}", r.selected_index.O4), fmt::format("{:.3g}", r.selected_index.O5),
               fmt::format("{:.3g}", r.selected_index.condition)},
              {"random " + std::to_string(cfg.select), fmt::format("{:.4g}", r.random_index.O1),
               fmt::format("{:.3g}", r.random_index.O2), fmt::format("{:.3g}", r.random_index.O3),
               fmt::format("{:.3g}", r.random_index.O4), fmt::format("{:.3g}", r.random_index.O5),
               fmt::format("{:.3g}", r.random_index.condition)}});
}

CellStage run_cell_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  (void)reliability_issues;
  // 6. Robot cell: a spherical measurement campaign planned with the calibrated robot.
  CellStage r;
  json& cell_summary = r.plan;
  json& campaign_summary = r.campaign;
  if (cfg.cell_enabled) {
    PlanJob pj;
    pj.robot = (caldir / "calibrated.urdf").string();
    pj.tool_link = in.tool_link;
    pj.cell = ctx.cell_path;
    pj.trajectory = ctx.trajectory_path;
    pj.output = (out / "cell").string();
    pj.seed = cfg.seed;
    spdlog::info("cell: planning the measurement campaign with the calibrated robot");
    const PlanSummary pr = run_plan(pj);
    cell_summary = {{"total", pr.total()},
                    {"reachable", pr.reachable},
                    {"counts", pr.counts},
                    {"median_ik_time_s", pr.median_ik_time_s},
                    {"median_planning_time_s", pr.median_planning_time_s}};
    html.heading("2. Robot cell: reachability of a measurement campaign");
    std::string counts;
    for (const auto& [k, v] : pr.counts) counts += fmt::format("{} {}, ", k, v);
    html.paragraph(
        fmt::format("{} trajectory ({} poses) around the studied object of {}, planned with the calibrated "
                    "URDF: {}median IK {:.1f} ms per pose, median planning {:.1f} ms per waypoint.",
                    pr.trajectory, pr.total(), shown_path(pj.cell, out), counts, 1e3 * pr.median_ik_time_s,
                    1e3 * pr.median_planning_time_s));
    html.figure(read_text_file((out / "cell" / "reachability.svg").string()),
                "Waypoints reachable (green) and not (by reason) in the cell, top and side views (base frame). "
                "Details per waypoint: cell/plan.json.");

    // A short durable campaign (half-sphere rings, as a 3D scan would) on the
    // simulated robot and device, with seeded protective stops to recover from.
    const fs::path cdir = out / "campaign";
    fs::remove_all(cdir / "journal");  // our own previous output: a fresh campaign each run
    const std::string yaml = fmt::format(
        "# metrobot run: short simulated campaign with the calibrated robot\n"
        "campaign: {{id: run-rings, seed: {0}}}\n"
        "robot: {{urdf: \"{1}\", tool_link: {2}}}\n"
        "cell: \"{3}\"\n"
        "trajectory: {{type: rings, radius: 0.2, count: 8, latitudes: [1.0471975511965976, 0.7853981633974483, "
        "0.5235987755982988]}}\n"
        "execution: {{velocity_scaling: 0.3, acceleration_scaling: 0.3, move_retries: 2, measure_retries: 2}}\n"
        "driver: {{type: simulated, time_scale: 0.02, protective_stop_probability: 0.1, seed: {0}}}\n"
        "device: {{type: simulated, settle_time_s: 0.5, measure_time_s: 1.0, failure_probability: 0.1, seed: {0}}}\n",
        cfg.seed, fs::absolute(pj.robot).string(), in.tool_link, fs::absolute(pj.cell).string());
    write_file_atomic((cdir / "campaign.yaml").string(), yaml);
    spdlog::info("campaign: running a short simulated campaign (rings) with the durable journal");
    CampaignRunResult cr = campaign_run((cdir / "campaign.yaml").string(), (cdir / "journal").string());
    const auto& st = cr.status;
    campaign_summary = {
        {"total", st.total},          {"measured", st.measured.size()}, {"skipped", st.skipped.size()},
        {"failed", st.failed.size()}, {"exit_status", cr.exit_status},  {"journal", (cdir / "journal").string()}};
    html.heading("Durable measurement campaign (simulated)", 3);
    html.paragraph(fmt::format(
        "24 poses on half-sphere rings (latitudes π/3, π/4, π/6, radius 0.2 m) around the studied object, "
        "simulated robot with 10% protective stops and a simulated device with 10% failures, both retried: "
        "{} measured, {} skipped (unreachable), {} failed. Journal (one fsynced, checksummed event per line; "
        "`metrobot campaign status --journal {}`) and data files in campaign/journal/.",
        st.measured.size(), st.skipped.size(), st.failed.size(), shown_path(cdir / "journal", out)));
  }
  return r;
}

json run_scan_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  html.heading(cfg.cell_enabled ? "3. Geometric characterisation (3D scan)"
                                : "2. Geometric characterisation (3D scan)");
  json scan_summary = nullptr;
  if (cfg.scan_enabled) {
    ScanRunConfig sc = cfg.scan_config.empty() ? ScanRunConfig{} : ScanRunConfig::from_yaml(cfg.scan_config);
    if (cfg.scan_config.empty()) {
      sc.id = "run-scan";
      sc.seed = cfg.seed;
      sc.robot = (caldir / "calibrated.urdf").string();  // the calibrated arm carries the camera
      sc.true_robot = (caldir / "true.urdf").string();   // ... and the simulated true robot really moves
    }
    spdlog::info("scan: hand-eye calibration, then a {}-view {} scan of the {} on the campaign runner", sc.count,
                 pipelines::to_string(sc.trajectory), sc.object);
    fs::remove_all(out / "scan");  // our own previous output: a fresh scan campaign each run
    const ScanRunSummary sr = run_scan(sc, (out / "scan").string());
    // With a true robot under the model the estimate also absorbs the constant
    // tool error: compare with the model-equivalent truth when there is one.
    const handeye::PoseError& he_before =
        sr.has_model_equivalent ? sr.initial_error_vs_model_equivalent : sr.initial_error;
    const handeye::PoseError& he_after = sr.has_model_equivalent ? sr.used_error_vs_model_equivalent : sr.used_error;
    scan_summary = {{"what", fmt::format("{}-view {} of the {:.0f} mm {}", sc.count,
                                         pipelines::to_string(sc.trajectory), 1e3 * sc.object_size_m, sc.object)},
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
    html.paragraph(fmt::format(
        "A simulated {} depth camera on the flange scans the {} (a {}-view {} at radius {:.2f} m). The hand-eye "
        "transform is first calibrated on the robot from {} poses around a target where the object will be "
        "({}): its error drops from {:.2f} mm / {:.2f} mrad to {:.3f} mm / {:.3f} mrad "
        "(against the truth the believed model can represent). One depth frame per waypoint goes "
        "through the durable campaign runner with its joint state; clouds are placed by kinematics + hand-eye, "
        "registered ({}) and fused (TSDF) into a mesh in the robot frame, {:.1f} s in all.",
        sc.camera, scan_summary["what"].get<std::string>(), sc.count, pipelines::to_string(sc.trajectory), sc.radius_m,
        sr.calibration ? sr.calibration->poses : 0,
        sc.handeye_method == "refined" ? std::string("closed form, then Ceres refinement") : sc.handeye_method,
        1e3 * he_before.translation_m, 1e3 * he_before.rotation_rad, 1e3 * he_after.translation_m,
        1e3 * he_after.rotation_rad,
        sc.reconstruction.registration.method == scan::RegistrationMethod::PoseGraph
            ? std::string("point-to-plane ICP in a pose graph that keeps the kinematic priors")
        : sc.reconstruction.registration.method == scan::RegistrationMethod::Sequential
            ? std::string("sequential point-to-plane ICP")
            : std::string("no registration: kinematics and hand-eye only"),
        sr.time_s));
    for (const auto& why : sr.reliability_issues) reliability_issues.push_back("scan: " + why);
    std::vector<std::vector<std::string>> rows;
    const scan::EvaluationResult& ev = sr.evaluation.mesh;
    for (const bool aligned : {false, true}) {
      if (aligned && !ev.has_aligned) continue;
      const scan::QualityMetrics& q = aligned ? ev.aligned : ev.absolute;
      rows.push_back({aligned ? "after best alignment (shape)" : "robot frame (absolute)",
                      fmt::format("{:.3f}", 1e3 * q.chamfer_m), fmt::format("{:.3f}", 1e3 * q.accuracy.mean_m),
                      fmt::format("{:.3f}", 1e3 * q.completeness.mean_m),
                      fmt::format("{:.3f}", 1e3 * q.hausdorff95_m)});
    }
    html.table({"mesh vs reference, observed part", "Chamfer (mm)", "accuracy (mm)", "completeness (mm)",
                "Hausdorff 95 % (mm)"},
               rows);
    html.paragraph(fmt::format("F-score in the robot frame: {:.3f} at 0.5 mm, {:.3f} at 1 mm.", sr.fscore_0_5mm(),
                               sr.fscore_1mm()));
    html.raw(
        "<p>Details: <a href=\"scan/report.html\">scan report</a>, mesh scan/mesh.ply, poses, hand-eye and "
        "frames in scan/.</p>\n");
    if (!sc.true_robot.empty()) {
      // The seed's open question: what does the kinematic calibration change
      // downstream? The same scan (same seed, same true robot) with the
      // nominal URDF believed instead of the calibrated one.
      ScanRunConfig sn = sc;
      sn.id = sc.id + "-nominal";
      sn.robot = in.robot_path;
      spdlog::info("scan: the same scan believing the nominal URDF (what calibration changes)");
      fs::remove_all(out / "scan-nominal");
      const ScanRunSummary rn = run_scan(sn, (out / "scan-nominal").string());
      auto row = [&](const std::string& name, const ScanRunSummary& r) {
        const auto& obj = r.evaluation.object_pose;
        return std::vector<std::string>{
            name,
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
      };
      html.heading("What the kinematic calibration changes", 3);
      html.paragraph(
          "The simulated arm that moves is the calibration's true robot (calibration/true.urdf). The same scan, "
          "same seed, run twice: believing the calibrated URDF (above) and believing the nominal one. The hand-eye "
          "calibration runs with the believed model, so it absorbs part of the kinematic error near the object; "
          "what remains shows in the robot frame. Model error: camera position from the believed FK vs the true one "
          "after the constant base and tool frames (B, E) that no calibration sees are registered out.");
      html.table({"believed model", "model error at the views, RMS (mm)",
                  "hand-eye error (mm / mrad) vs E X, the truth the model can hold",
                  "camera position error, kinematic (mm RMS)", "object position error (mm)", "Chamfer (mm)", "F@0.5mm",
                  "F@1mm"},
                 {row("calibrated URDF", sr), row("nominal URDF", rn)});
      scan_summary["nominal"] = rn.summary_json();
      scan_summary["calibrated"] = sr.summary_json();
    }
  } else {
    html.note("Scan disabled in the configuration (scan.enabled: false).");
  }
  return scan_summary;
}

json run_acoustics_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  html.heading(cfg.cell_enabled ? "4. Acoustic characterisation" : "3. Acoustic characterisation");
  json acoustic_summary = nullptr;
  if (cfg.acoustics_enabled) {
    const fs::path adir = out / "acoustics";
    std::string acfg = cfg.acoustics_campaign;
    // Embedded default: the calibrated robot measures a 362-point sphere
    // around a source on a stand (monopole + tilted point dipole, off centre);
    // the arm that moves is the calibration's simulated true robot.
    const auto embedded = [&](const fs::path& dir, const std::string& believed, const std::string& id) {
      const std::string path = (dir / "campaign.yaml").string();
      write_file_atomic(
          path,
          fmt::format(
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
              cfg.seed, fs::absolute(believed).string(), in.tool_link,
              fs::absolute(find_data_file("cells/acoustic-stand.yaml")).string(),
              fs::path(believed).filename().string(), id, fs::absolute(caldir / "true.urdf").string()));
      return path;
    };
    if (acfg.empty()) acfg = embedded(adir, (caldir / "calibrated.urdf").string(), "run-acoustic");
    fs::remove_all(adir / "journal");  // our own previous output: a fresh campaign each run
    AcousticCampaignJob aj;
    aj.config = acfg;
    aj.output = adir.string();
    spdlog::info("acoustics: microphone campaign on the runner, then reconstruction");
    AcousticCampaignResult ar = run_acoustic_campaign(aj);
    for (const auto& why : ar.summary.reliability_issues) reliability_issues.push_back("acoustics: " + why);
    // What calibration changes in the field: the same campaign (same true
    // robot, same seed) believing the nominal URDF.
    AcousticCampaignSummary acoustic_nominal;
    if (cfg.acoustics_campaign.empty() && ar.summary.finished) {
      const fs::path ndir = out / "acoustics-nominal";
      fs::remove_all(ndir);
      AcousticCampaignJob nj = aj;
      nj.config = embedded(ndir, in.robot_path, "run-acoustic-nominal");
      nj.output = ndir.string();
      spdlog::info("acoustics: the same campaign believing the nominal URDF (what calibration changes)");
      acoustic_nominal = run_acoustic_campaign(nj).summary;
    }
    acoustic_summary = ar.summary.to_json();
    html.heading("Spherical microphone campaign and field reconstruction", 3);
    html.raw(ar.html);
    if (acoustic_nominal.finished && ar.summary.finished) {
      acoustic_summary["nominal"] = acoustic_nominal.to_json();
      html.heading("What the kinematic calibration changes in the field", 3);
      html.paragraph(fmt::format(
          "The arm that carries the microphone is the calibration's simulated true robot; the software records "
          "where the model it believes puts the microphone. The same campaign, same seed, believing the "
          "calibrated URDF and the nominal one ({} and {} points reached). Relative L2 error of the "
          "prediction on the {:.2f} m circle against the analytic source: a position error d shifts the phase "
          "by k d, so the nominal model's millimetres matter more as the frequency rises.",
          ar.summary.measured, acoustic_nominal.measured, ar.summary.circle_radius_m));
      std::vector<std::vector<std::string>> rows;
      const auto& fc = ar.summary.frequencies;
      const auto& fn = acoustic_nominal.frequencies;
      for (size_t i = 0; i < fc.size() && i < fn.size(); ++i)
        rows.push_back({fmt::format("{:g}", fc[i].frequency_hz), fmt::format("{:.2e}", fc[i].relative_l2_error),
                        fmt::format("{:.2e}", fn[i].relative_l2_error),
                        fmt::format("{:.1f}", fn[i].relative_l2_error / std::max(1e-12, fc[i].relative_l2_error))});
      html.table({"frequency (Hz)", "error, calibrated URDF", "error, nominal URDF", "nominal / calibrated"}, rows);
    }
    html.raw(
        "<p>Details: <a href=\"acoustics/report.html\">acoustic report</a>, measurements in "
        "acoustics/measurements.csv, predictions in acoustics/prediction.csv.</p>\n");
    if (cfg.noise_study) {
      spdlog::info("acoustics: noise study (unbiased vs the reference setup's biased model)");
      NoiseStudyOptions no;
      no.seed = cfg.seed;
      NoiseStudyResult nr = run_noise_study(no);
      html.heading("Measurement noise: unbiased model vs the reference setup's", 3);
      html.raw(nr.html);
      acoustic_summary["noise_study"] = {{"points", nr.points},
                                         {"error_unbiased", nr.error_unbiased},
                                         {"error_biased", nr.error_biased},
                                         {"gain_unbiased", nr.gain_unbiased},
                                         {"gain_biased", nr.gain_biased},
                                         {"expected_biased_gain", nr.expected_biased_gain}};
    }
  } else {
    html.note("Acoustics disabled in the configuration (acoustics.enabled: false).");
  }
  return acoustic_summary;
}

}  // namespace metrobot::jobs
