#include "metrobot/jobs/run_stages.hpp"

#include <chrono>
#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/calibration/integration.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/acoustic_jobs.hpp"
#include "metrobot/jobs/acoustic_report.hpp"
#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/jobs/calibrate_measure.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/characterize_job.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/jobs/scan_jobs.hpp"
#include "metrobot/pipelines/calibration_budget.hpp"
#include "metrobot/pipelines/characterize_report.hpp"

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

namespace {

/// calibration.csv and validation.csv from what the tracker campaign wrote
/// (waypoints below `n_selected` are the selected configurations, the others
/// the validation ones), and validation_truth.csv: the noise-free markers of
/// the true robot at the joint states the driver reported (scoring only).
void split_tracker_measurements(const CalibrateMeasureSummary& ms, const RobotInputs& in, int n_selected,
                                const calib::TrueRobot& truth, const std::string& caldir,
                                pipelines::RunCalibrationSummary& r) {
  const int M = static_cast<int>(in.markers.size()), n = in.chain.dof();
  const fs::path dir = ms.output;
  const auto rows = calib::read_measurements((dir / "measurements.csv").string(), in.chain, M);  // as identify reads it
  MB_DEMAND(ms.row_waypoints.size() == rows.size(), "calibrate measure names the waypoint of every row");
  std::vector<calib::Observation> cal, val, val_truth;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (ms.row_waypoints[i] < n_selected) {
      cal.push_back(rows[i]);
    } else {
      val.push_back(rows[i]);
      val_truth.push_back(calib::true_observation(truth, rows[i].q));
    }
  }
  r.calibration_rows = static_cast<int>(cal.size());
  r.validation_rows = static_cast<int>(val.size());
  OutputSet files(caldir);
  files.add("calibration.csv", calib::format_measurements(cal, n, M));
  files.add("validation.csv", calib::format_measurements(val, n, M));
  files.add("validation_truth.csv", calib::format_measurements(val_truth, n, M));
  files.commit();
}

}  // namespace

pipelines::RunCalibrationSummary run_calibration_stage(RunContext& ctx) {
  pipelines::RunCalibrationSummary r;
  const RunConfig& cfg = ctx.cfg;
  const RobotInputs& in = ctx.in;
  const fs::path& caldir = ctx.caldir;
  Rng& rng = ctx.rng;
  // 1. Candidates and selection.
  spdlog::info("calibration: sampling {} candidate configurations of {}", cfg.candidates, in.robot.name());
  auto model = calib::CalibrationModel::build(in.chain, in.markers, calib::MeasurementKind::Points);
  r.n_parameters = model.n_free();
  auto pool = calib::sample_configurations(in.robot, in.chain, in.markers, cfg.candidates, cfg.sampling, rng,
                                           "calibration.candidates");
  spdlog::info("calibration: selecting the {} most informative configurations (O1)", cfg.select);
  auto sel = calib::select_configurations(model, pool.configurations, cfg.select);
  std::vector<Eigen::VectorXd> qsel;
  for (int i : sel.selected) qsel.push_back(pool.configurations[i]);
  auto qval = calib::sample_configurations(in.robot, in.chain, in.markers, cfg.validation, cfg.sampling, rng,
                                           "calibration.validation")
                  .configurations;

  // 2. Simulated hardware: the true robot, measured as a lab measures it
  // (`calibrate measure`: the simulated driver moves the arm through the
  // configurations on the durable runner, the simulated tracker sees the true arm).
  const calib::TrueRobot truth = calib::make_true_robot(in.chain, in.markers, cfg.simulation, rng);
  const fs::path mdir = caldir / "measure";
  fs::remove_all(mdir);  // our own previous output: a fresh measurement campaign each run
  fs::create_directories(mdir);
  std::vector<Eigen::VectorXd> qall = qsel;
  qall.insert(qall.end(), qval.begin(), qval.end());
  OutputSet files(caldir.string());
  files.add("candidates.csv", calib::format_configurations(pool.configurations));
  files.add("selected.csv", calib::format_configurations(qsel));
  files.add("truth.json", calib::true_robot_json(truth, in.chain, cfg.seed, cfg.simulation));
  files.add("true.urdf", calib::urdf_with_chain_origins(
                             in.robot, truth.chain,
                             fmt::format("metrobot run, seed {}: the simulated TRUE robot (the scan and acoustic "
                                         "steps move it)",
                                         cfg.seed),
                             true));
  files.add("measure/configs.csv", calib::format_configurations(qall));
  files.add("measure/campaign.yaml",
            pipelines::run_calibration_campaign_yaml(cfg.seed, fs::absolute(in.robot_path).string(),
                                                     fs::absolute(caldir / "true.urdf").string(), in.tool_link,
                                                     fs::absolute(caldir / "truth.json").string(), cfg.simulation));
  files.commit();
  spdlog::info("calibration: measuring {} + {} configurations with the simulated tracker (calibrate measure)",
               qsel.size(), qval.size());
  const CalibrateMeasureSummary ms = calibrate_measure((mdir / "campaign.yaml").string(), mdir.string());
  r.measure = ms.to_json();
  if (!ms.written)
    throw std::runtime_error(fmt::format("calibration: the tracker campaign measured nothing ({})", ms.brief_report()));
  if (ms.exit_status() != 0)
    ctx.reliability_issues.push_back(
        fmt::format("calibration: {} of {} configurations measured by the tracker", ms.rows, ms.configurations));
  split_tracker_measurements(ms, in, static_cast<int>(qsel.size()), truth, caldir.string(), r);

  // 3. Identification through the same path as `metrobot calibrate identify`.
  IdentifyJob ij;
  ij.robot = in.robot_path;
  ij.tool_link = in.tool_link;
  ij.markers = ctx.markers;
  ij.measurements = files.path("calibration.csv");
  ij.validation = files.path("validation.csv");
  ij.validation_truth = files.path("validation_truth.csv");
  ij.output = caldir.string();
  ij.seed = cfg.seed;
  ij.identify = cfg.identify;
  ij.noise_m = cfg.simulation.tracker_noise_m;  // the tracker's stated noise, as a user knows it from its datasheet
  r.identification = run_identify(ij, &r.identification_html);
  // What the tool can tell is wrong anywhere in the chain is collected and
  // makes the command exit 5 (the report says why at the top).
  for (const auto& why : r.identification.reliability.issues) ctx.reliability_issues.push_back("calibration: " + why);

  // 4. Accuracy versus budget: selected vs random configurations.
  spdlog::info("calibration: accuracy versus number of configurations ({} budgets)", cfg.budgets.size());
  pipelines::BudgetCurveOptions bo;
  bo.budgets = cfg.budgets;
  bo.random_draws = cfg.random_draws;
  bo.simulation = cfg.simulation;
  bo.identify = cfg.identify;
  std::vector<calib::Observation>
      validation_truth;  // the budget curve's own simulation, scored on every validation configuration
  for (const auto& q : qval) validation_truth.push_back(calib::true_observation(truth, q));
  r.curve = pipelines::budget_curve(model, pool.configurations, truth, validation_truth, bo, rng);
  r.random_index =
      pipelines::random_subset_index(calib::candidate_jacobians(model, pool.configurations), cfg.select, rng);
  r.selected_index = sel.index;

  r.calibrated_urdf = (caldir / "calibrated.urdf").string();
  r.true_urdf = (caldir / "true.urdf").string();
  return r;
}

void report_calibration_stage(RunContext& ctx, const pipelines::RunCalibrationSummary& r) {
  const RunConfig& cfg = ctx.cfg;
  pipelines::RunCalibrationFacts f;
  f.version = version_string();
  f.seed = cfg.seed;
  f.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.t0).count();
  f.validation = r.validation_rows;  // measured (a configuration where the tool was not seen is left out)
  f.select = cfg.select;
  f.random_draws = cfg.random_draws;
  f.tracker_noise_m = cfg.simulation.tracker_noise_m;
  f.measure_shown = shown_path(ctx.caldir / "measure", ctx.out) + "/";
  ctx.html.raw(pipelines::run_calibration_html(r, f));
}

CellStage run_cell_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  (void)reliability_issues;
  // 6. Robot cell: a spherical measurement campaign planned with the calibrated robot.
  CellStage r;
  if (!cfg.cell_enabled) return r;
  PlanJob pj;
  pj.robot = (caldir / "calibrated.urdf").string();
  pj.tool_link = in.tool_link;
  pj.cell = ctx.cell_path;
  pj.trajectory = ctx.trajectory_path;
  pj.output = (out / "cell").string();
  pj.seed = cfg.seed;
  spdlog::info("cell: planning the measurement campaign with the calibrated robot");
  const pipelines::PlanSummary pr = run_plan(pj);
  r.plan = pipelines::run_plan_json(pr);
  // A short durable campaign (half-sphere rings, as a 3D scan would) on the
  // simulated robot and device, with seeded protective stops to recover from.
  const fs::path cdir = out / "campaign";
  fs::remove_all(cdir / "journal");  // our own previous output: a fresh campaign each run
  write_file_atomic((cdir / "campaign.yaml").string(),
                    pipelines::run_rings_campaign_yaml(cfg.seed, fs::absolute(pj.robot).string(), in.tool_link,
                                                       fs::absolute(pj.cell).string()));
  spdlog::info("campaign: running a short simulated campaign (rings) with the durable journal");
  const pipelines::CampaignRunSummary cr = campaign_run((cdir / "campaign.yaml").string(), (cdir / "journal").string());
  r.campaign = pipelines::run_campaign_json(cr, (cdir / "journal").string());
  html.raw(pipelines::run_cell_html(pr, cr,
                                    {shown_path(pj.cell, out), shown_path(cdir / "journal", out),
                                     read_text_file((out / "cell" / "reachability.svg").string())}));
  return r;
}

json run_scan_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  html.heading(cfg.cell_enabled ? "3. Geometric characterisation (3D scan)"
                                : "2. Geometric characterisation (3D scan)");
  if (!cfg.scan_enabled) {
    html.note("Scan disabled in the configuration (scan.enabled: false).");
    return nullptr;
  }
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
  const pipelines::ScanRunSummary sr = run_scan(sc, (out / "scan").string());
  for (const auto& why : sr.reliability_issues) reliability_issues.push_back("scan: " + why);
  std::optional<pipelines::ScanRunSummary> rn;
  if (!sc.true_robot.empty()) {
    // What does the kinematic calibration change downstream? The same scan
    // (same seed, same true robot) believing the nominal URDF.
    ScanRunConfig sn = sc;
    sn.id = sc.id + "-nominal";
    sn.robot = in.robot_path;
    spdlog::info("scan: the same scan believing the nominal URDF (what calibration changes)");
    fs::remove_all(out / "scan-nominal");
    rn = run_scan(sn, (out / "scan-nominal").string());
  }
  html.raw(pipelines::run_scan_html(sr, rn ? &*rn : nullptr));
  return pipelines::run_scan_json(sr, rn ? &*rn : nullptr);
}

json run_characterize_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  html.heading(fmt::format("{}. The whole system: an unknown structure characterised geometrically and acoustically",
                           cfg.cell_enabled ? 4 : 3));
  if (!cfg.characterize_enabled) {
    html.note("Characterisation disabled in the configuration (characterize.enabled: false).");
    return nullptr;
  }
  const fs::path cdir = out / "characterize";
  std::string config = cfg.characterize_config;
  if (config.empty()) {
    // Embedded: the shipped cabinet on the turntable, three angles, the
    // calibrated arm believed and the calibration's simulated true arm moving.
    fs::create_directories(out);
    config = (out / "characterize.yaml").string();
    write_file_atomic(config, fmt::format("characterize: {{id: run, seed: {}}}\n"
                                          "robot:\n  calibration: \"{}\"\n  true_urdf: \"{}\"\n  tool_link: {}\n"
                                          "turntable:\n  angles_deg: [0, 120, 240]\n",
                                          cfg.seed, fs::absolute(caldir).string(),
                                          fs::absolute(caldir / "true.urdf").string(), in.tool_link));
  }
  fs::remove_all(cdir);  // our own previous output: a fresh characterisation each run
  spdlog::info("characterize: scan, conformal measurement surface, microphone campaigns and holography ({})",
               shown_path(config, out));
  const pipelines::CharacterizeSummary s = characterize(config, cdir.string());
  if (!s.acoustics.is_object()) {  // paused: nothing to show yet
    reliability_issues.push_back("characterize: paused; resume with `" + s.resume_command + "`");
    html.note("The characterisation paused before its acoustics: resume with `" + s.resume_command + "`.");
    return s.to_json();
  }
  if (s.exit_status != 0)
    reliability_issues.push_back(
        fmt::format("characterize: exit status {} ({})", s.exit_status,
                    s.reliability_issues.empty() ? "see its summary" : s.reliability_issues.front()));
  html.raw(pipelines::characterize_section_html(s, shown_path(cdir / "report.html", out)));
  return s.to_json();
}

json run_acoustics_stage(RunContext& ctx) {
  auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  html.heading(fmt::format("{}. Acoustic characterisation (a source on a stand)",
                           (cfg.cell_enabled ? 4 : 3) + (cfg.characterize_enabled ? 1 : 0)));
  if (!cfg.acoustics_enabled) {
    html.note("Acoustics disabled in the configuration (acoustics.enabled: false).");
    return nullptr;
  }
  const fs::path adir = out / "acoustics";
  // Embedded default: the calibrated robot measures a 362-point sphere
  // around a source on a stand; the arm that moves is the calibration's
  // simulated true robot.
  const auto embedded = [&](const fs::path& dir, const std::string& believed, const std::string& id) {
    const std::string path = (dir / "campaign.yaml").string();
    write_file_atomic(path, pipelines::run_acoustic_campaign_yaml(
                                cfg.seed, fs::absolute(believed).string(), fs::absolute(caldir / "true.urdf").string(),
                                in.tool_link, fs::absolute(find_data_file("cells/acoustic-stand.yaml")).string(), id));
    return path;
  };
  const std::string acfg = cfg.acoustics_campaign.empty()
                               ? embedded(adir, (caldir / "calibrated.urdf").string(), "run-acoustic")
                               : cfg.acoustics_campaign;
  fs::remove_all(adir / "journal");  // our own previous output: a fresh campaign each run
  AcousticCampaignJob aj;
  aj.config = acfg;
  aj.output = adir.string();
  spdlog::info("acoustics: microphone campaign on the runner, then reconstruction");
  const AcousticCampaignResult ar = run_acoustic_campaign(aj);
  for (const auto& why : ar.summary.reliability_issues) reliability_issues.push_back("acoustics: " + why);
  // What calibration changes in the field: the same campaign (same true
  // robot, same seed) believing the nominal URDF.
  pipelines::AcousticCampaignSummary nominal;
  if (cfg.acoustics_campaign.empty() && ar.summary.finished) {
    const fs::path ndir = out / "acoustics-nominal";
    fs::remove_all(ndir);
    AcousticCampaignJob nj = aj;
    nj.config = embedded(ndir, in.robot_path, "run-acoustic-nominal");
    nj.output = ndir.string();
    spdlog::info("acoustics: the same campaign believing the nominal URDF (what calibration changes)");
    nominal = run_acoustic_campaign(nj).summary;
  }
  std::optional<pipelines::NoiseStudyResult> nr;
  if (cfg.noise_study) {
    spdlog::info("acoustics: noise study (unbiased vs the reference setup's biased model)");
    pipelines::NoiseStudyOptions no;
    no.seed = cfg.seed;
    nr = pipelines::run_noise_study(no);
  }
  html.raw(pipelines::run_acoustics_html(ar.summary, ar.html, &nominal, nr ? &*nr : nullptr));
  return pipelines::run_acoustics_json(ar.summary, &nominal, nr ? &*nr : nullptr);
}

}  // namespace metrobot::jobs
