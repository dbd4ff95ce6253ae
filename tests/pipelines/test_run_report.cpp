// The main job's report sections and summary parts (pipelines/run_report.hpp)
// from hand-made stage summaries: the figures of the summaries appear, as
// formatted, where the report and summary.json put them; the embedded
// campaign files are YAML with the given robot and seed. Also the acoustic
// campaign's fit results (acoustic_campaign_results.hpp), the scan arm
// (run_scan_arm.hpp), the start configuration and the tool summary (plan_summary.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/acoustic_campaign_results.hpp"
#include "metrobot/pipelines/plan_summary.hpp"
#include "metrobot/pipelines/run_report.hpp"
#include "metrobot/pipelines/run_scan_arm.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;

namespace {
const std::string kData = METROBOT_DATA_DIR;

bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }
}  // namespace

TEST(RunReport, ThePageSaysFirstWhatIsNotToBeTrusted) {
  const std::string trusted = run_report_page("<p>BODY</p>\n", {});
  EXPECT_FALSE(has(trusted, "not to be trusted"));
  EXPECT_TRUE(has(trusted, "<h1>metrobot run report</h1>\n<p>BODY</p>\n</body>"));
  const std::string page = run_report_page("<p>BODY</p>\n", {"calibration: ill-conditioned", "scan: object pose"});
  EXPECT_TRUE(has(page,
                  "Some results are not to be trusted as they stand: calibration: ill-conditioned; scan: object "
                  "pose</div>\n<p>BODY</p>"))
      << page;
}

TEST(RunReport, CalibrationSectionShowsTheAccuracyAndTheIndices) {
  RunCalibrationSummary s;
  s.identification.truth_before.overall.mean_mm = 2.5;
  s.identification.truth_after.overall.mean_mm = 0.04321;
  s.identification.truth_before.overall.rms_mm = 3.25;
  s.identification.truth_after.overall.rms_mm = 0.05;
  s.identification_html = "<p>IDENTIFICATION</p>\n";
  s.curve.budgets = {15, 25, 40, 60, 98};  // the README run's shape (a figure over more than a decade)
  s.curve.selected_mm = {0.2, 0.1, 0.07, 0.06, 0.05};
  s.curve.random_mm = {5.0, 0.5, 0.1, 0.08, 0.06};
  s.curve.random_std_mm = {3.0, 0.2, 0.02, 0.01, 0.005};
  s.selected_index.O1 = 12.345678;
  s.random_index.condition = 987.6;
  RunCalibrationFacts f{"metrobot 9", 42, 12.34, 60, 98, 5, 0.2e-3};
  const std::string h = run_calibration_html(s, f);
  EXPECT_TRUE(has(h, "metrobot 9 — simulated hardware (embedded default), seed 42; calibration took 12.3 s"));
  EXPECT_TRUE(has(h, "Accuracy on 60 fresh configurations: mean marker error 2.500 mm before, 0.0432 mm after"));
  EXPECT_TRUE(has(h, "RMS 3.250 → 0.0500 mm")) << h;
  EXPECT_TRUE(has(h, "tracker noise 0.20 mm per axis"));
  EXPECT_TRUE(has(h, "<p>IDENTIFICATION</p>"));
  EXPECT_TRUE(has(h, "mean ± std over 5 draws"));
  EXPECT_TRUE(has(h, "<td>selected 98</td><td>12.35</td>"));
  EXPECT_TRUE(has(h, "<td>988</td></tr>"));  // the random subset's condition, 3 significant digits
  EXPECT_TRUE(has(h, "<svg"));
  // The section's heading comes after the run paragraph.
  EXPECT_LT(h.find("seed 42"), h.find("1. Kinematic calibration"));
}

TEST(RunReport, CellSectionAndSummaryCountTheWaypoints) {
  PlanSummary plan;
  plan.trajectory = "sphere";
  plan.waypoints.resize(5);
  plan.reachable = 3;
  plan.counts = {{"reachable", 3}, {"ik", 2}};
  plan.median_ik_time_s = 0.0123;
  plan.median_planning_time_s = 0.0456;
  const nlohmann::json pj = run_plan_json(plan);
  EXPECT_EQ(pj["total"].get<int>(), 5);
  EXPECT_EQ(pj["reachable"].get<int>(), 3);
  EXPECT_EQ(pj["counts"]["ik"].get<int>(), 2);
  CampaignRunSummary cr;
  cr.exit_status = kCampaignFinishedFailed;
  cr.status.total = 6;
  cr.status.measured.resize(3);
  cr.status.skipped = {{1, "ik"}};
  cr.status.failed = {{2, "device"}, {4, "device"}};
  const nlohmann::json cj = run_campaign_json(cr, "out/campaign/journal");
  EXPECT_EQ(cj["measured"].get<int>(), 3);
  EXPECT_EQ(cj["skipped"].get<int>(), 1);
  EXPECT_EQ(cj["failed"].get<int>(), 2);
  EXPECT_EQ(cj["exit_status"].get<int>(), kCampaignFinishedFailed);
  EXPECT_EQ(cj["journal"], "out/campaign/journal");
  const std::string h = run_cell_html(plan, cr, {"data/cells/table-wall.yaml", "campaign/journal", "<svg>FIG</svg>"});
  EXPECT_TRUE(has(h, "sphere trajectory (5 poses) around the studied object of data/cells/table-wall.yaml"));
  EXPECT_TRUE(has(h, "ik 2, reachable 3, median IK 12.3 ms per pose, median planning 45.6 ms per waypoint"));
  EXPECT_TRUE(has(h, "<svg>FIG</svg>"));
  EXPECT_TRUE(has(h, "3 measured, 1 skipped (unreachable), 2 failed"));
  EXPECT_TRUE(has(h, "campaign status --journal campaign/journal"));
}

TEST(RunReport, EmbeddedCampaignsAreYamlWithTheGivenRobotAndSeed) {
  const YAML::Node rings = YAML::Load(run_rings_campaign_yaml(7, "/a/calibrated.urdf", "tool0", "/c/cell.yaml"));
  EXPECT_EQ(rings["campaign"]["seed"].as<int>(), 7);
  EXPECT_EQ(rings["robot"]["urdf"].as<std::string>(), "/a/calibrated.urdf");
  EXPECT_EQ(rings["robot"]["tool_link"].as<std::string>(), "tool0");
  EXPECT_EQ(rings["trajectory"]["type"].as<std::string>(), "rings");
  EXPECT_EQ(rings["trajectory"]["latitudes"].size(), 3u);  // 3 rings of 8: the 24 poses the section states
  EXPECT_EQ(rings["trajectory"]["count"].as<int>(), 8);
  EXPECT_DOUBLE_EQ(rings["device"]["failure_probability"].as<double>(), 0.1);
  const std::string text = run_acoustic_campaign_yaml(3, "/n/panda.urdf", "/t/true.urdf", "panda_link8",
                                                      "/c/acoustic-stand.yaml", "run-acoustic-nominal");
  EXPECT_TRUE(has(text, "the software believes panda.urdf"));
  const YAML::Node ac = YAML::Load(text);
  EXPECT_EQ(ac["campaign"]["id"].as<std::string>(), "run-acoustic-nominal");
  EXPECT_EQ(ac["robot"]["true_urdf"].as<std::string>(), "/t/true.urdf");
  EXPECT_EQ(ac["trajectory"]["type"].as<std::string>(), "acoustic_mesh");
  EXPECT_EQ(ac["device"]["frequencies"].as<std::string>(), "250,500,1000,1500");
  EXPECT_EQ(ac["device"]["seed"].as<int>(), 3);
}

TEST(RunReport, AcousticsComparesTheNominalModelOnlyWhenBothFinished) {
  AcousticCampaignSummary cal, nom;
  cal.finished = nom.finished = true;
  cal.measured = 266;
  nom.measured = 260;
  cal.circle_radius_m = 0.5;
  cal.frequencies = {{250, 266, 1.72e-3}, {1500, 266, 4.0e-3}};
  nom.frequencies = {{250, 260, 8.6e-3}, {1500, 260, 6.0e-2}};
  NoiseStudyResult nr;
  nr.points = {42, 162};
  nr.error_unbiased = {0.02, 0.01};
  nr.expected_biased_gain = 0.95;
  nr.html = "<p>NOISE</p>\n";
  const std::string h = run_acoustics_html(cal, "<p>CAMPAIGN</p>\n", &nom, &nr);
  EXPECT_TRUE(has(h, "(266 and 260 points reached)"));
  EXPECT_TRUE(has(h, "prediction on the 0.50 m circle"));
  EXPECT_TRUE(has(h, "<td>250</td><td>1.72e-03</td><td>8.60e-03</td><td>5.0</td>")) << h;
  EXPECT_TRUE(has(h, "<td>1500</td><td>4.00e-03</td><td>6.00e-02</td><td>15.0</td>"));
  EXPECT_LT(h.find("<p>CAMPAIGN</p>"), h.find("<p>NOISE</p>"));
  const nlohmann::json j = run_acoustics_json(cal, &nom, &nr);
  EXPECT_EQ(j["nominal"]["measured"].get<int>(), 260);
  EXPECT_EQ(j["noise_study"]["points"][1].get<int>(), 162);
  EXPECT_DOUBLE_EQ(j["noise_study"]["expected_biased_gain"].get<double>(), 0.95);
  // The nominal campaign paused: no comparison, no noise study asked for.
  nom.finished = false;
  EXPECT_FALSE(has(run_acoustics_html(cal, "", &nom, nullptr), "changes in the field"));
  const nlohmann::json j2 = run_acoustics_json(cal, &nom, nullptr);
  EXPECT_FALSE(j2.contains("nominal"));
  EXPECT_FALSE(j2.contains("noise_study"));
}

TEST(RunReport, ScanSummaryUsesTheTruthTheBelievedModelCanHold) {
  ScanRunSummary s;
  s.config.count = 10;
  s.config.object_size_m = 0.1;
  s.config.object = "bunny";
  s.initial_error.translation_m = 9e-3;
  s.used_error.translation_m = 2e-3;
  s.evaluation.mesh.absolute.chamfer_m = 0.244e-3;
  nlohmann::json j = run_scan_json(s, nullptr);
  EXPECT_TRUE(has(j["what"].get<std::string>(), "10-view"));
  EXPECT_TRUE(has(j["what"].get<std::string>(), "of the 100 mm bunny"));
  EXPECT_DOUBLE_EQ(j["handeye_before_m"].get<double>(), 9e-3);
  EXPECT_DOUBLE_EQ(j["handeye_after_m"].get<double>(), 2e-3);
  EXPECT_DOUBLE_EQ(j["chamfer_m"].get<double>(), 0.244e-3);
  EXPECT_FALSE(j.contains("nominal"));
  // A true robot under the model: the errors against E X.
  s.has_model_equivalent = true;
  s.initial_error_vs_model_equivalent.translation_m = 7e-3;
  s.used_error_vs_model_equivalent.translation_m = 0.5e-3;
  const ScanRunSummary nominal = s;
  j = run_scan_json(s, &nominal);
  EXPECT_DOUBLE_EQ(j["handeye_before_m"].get<double>(), 7e-3);
  EXPECT_DOUBLE_EQ(j["handeye_after_m"].get<double>(), 0.5e-3);
  EXPECT_TRUE(j.contains("nominal") && j.contains("calibrated"));
  const std::string h = run_scan_html(s, &nominal);
  EXPECT_TRUE(has(h, "its error drops from 7.00 mm"));
  EXPECT_TRUE(has(h, "to 0.500 mm"));
  EXPECT_TRUE(has(h, "<td>robot frame (absolute)</td><td>0.244</td>"));
  EXPECT_TRUE(has(h, "What the kinematic calibration changes"));
  EXPECT_FALSE(has(run_scan_html(s, nullptr), "What the kinematic calibration changes"));
}

TEST(AcousticCampaignResults, IssuesAndPredictionRowsFollowTheFits) {
  AcousticSetup setup;
  setup.circle_m = circle_points(Vec3(0, 0, 0), 0.5, 8);
  setup.points.resize(42);
  setup.reconstruction.source_radius_m = 0.12;
  std::vector<FrequencyFit> fits(2);
  fits[0].frequency_hz = 500;
  fits[0].invalid_targets = 3;
  fits[0].fit.validity_radius_m = 0.6;
  fits[1].frequency_hz = 1000;
  fits[1].fit.reliability_issues = {"ill-conditioned"};
  fits[1].fit.order = 9;
  for (auto& f : fits) f.predicted.assign(8, acoustics::cd(f.frequency_hz, 1));
  const std::vector<FrequencyScore> scores = {{500, {}, 0.25}, {1000, {}, 0.0125}};
  AcousticCampaignSummary s;
  add_fit_results(s, setup, fits, scores, "expansion", "--circle-radius");
  EXPECT_TRUE(s.finished);
  EXPECT_EQ(s.points, 42u);
  EXPECT_DOUBLE_EQ(s.source_radius_m, 0.12);
  ASSERT_EQ(s.frequencies.size(), 2u);
  EXPECT_DOUBLE_EQ(s.frequencies[1].relative_l2_error, 0.0125);
  EXPECT_EQ(s.frequencies[1].order, 9);
  ASSERT_EQ(s.reliability_issues.size(), 2u);
  EXPECT_TRUE(has(s.reliability_issues[0], "500 Hz: 3 of 8 prediction points lie within 0.600 m"));
  EXPECT_TRUE(has(s.reliability_issues[0], "where the expansion is not valid"));
  EXPECT_TRUE(has(s.reliability_issues[0], "use a larger --circle-radius"));
  EXPECT_EQ(s.reliability_issues[1], "1000 Hz: ill-conditioned");
  const auto rows = prediction_rows(setup, fits);
  ASSERT_EQ(rows.size(), 16u);
  EXPECT_EQ(rows[7].frequency_hz, 500);  // frequency-major
  EXPECT_EQ(rows[8].frequency_hz, 1000);
  EXPECT_NEAR((rows[10].x_m - setup.circle_m[2]).norm(), 0, 1e-15);
}

TEST(RunScanArm, TheTrueArmMustBeTheBelievedOne) {
  ScanRunConfig cfg;
  const std::string panda = kData + "/robots/panda.urdf";
  calib::ModelError me;
  me.translation_m = 1e-3;
  me.rotation_rad = 2e-3;
  me.source = "test";
  const auto alone = make_scan_robot(cfg, RobotModel::from_urdf_file(panda), panda, "panda_link8", nullptr, "", me);
  EXPECT_EQ(alone->arm.truth, nullptr);
  EXPECT_EQ(alone->kin.tool_link, "panda_link8");
  EXPECT_DOUBLE_EQ(alone->kin.model_error_rotation_rad, 2e-3);
  EXPECT_NEAR(alone->arm.home[3], -2.356, 1e-12);  // the Panda's ready pose
  // The same arm as the truth: the survey finds it where the model is, within the stated model error.
  const auto same = make_scan_robot(cfg, RobotModel::from_urdf_file(panda), panda, "panda_link8",
                                    std::make_unique<RobotModel>(RobotModel::from_urdf_file(panda)), panda, me);
  ASSERT_NE(same->arm.truth, nullptr);
  EXPECT_LT(same->arm.T_world_truebase.translation().norm(), 5e-3);
  EXPECT_GT(same->kin.configurations, 0);
  const std::string ur = kData + "/robots/ur10e.urdf";
  try {
    (void)make_scan_robot(cfg, RobotModel::from_urdf_file(panda), panda, "panda_link8",
                          std::make_unique<RobotModel>(RobotModel::from_urdf_file(ur)), ur, me);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robot.true_urdf");
  }
}

TEST(PlanSummary, DefaultToolLinkAndHomeAreTheShippedArmsReadyPose) {
  EXPECT_EQ(default_tool_link(RobotModel::from_urdf_file(kData + "/robots/panda.urdf")), "panda_link8");
  const RobotModel ur = RobotModel::from_urdf_file(kData + "/robots/ur10e.urdf");
  const KinematicChain chain = ur.chain("tool0");
  const Eigen::VectorXd q = default_home(chain);
  ASSERT_EQ(q.size(), 6);
  EXPECT_DOUBLE_EQ(q[1], -1.571);
  EXPECT_TRUE(chain.within_limits(q));
  ToolSummary t{"probe", "out/tool", 120, 0.01, "", ""};
  EXPECT_EQ(t.brief_report(),
            "tool 'probe': 120 triangles, collision mesh grown by 0.0100 m; wrote out/tool/{tool.yaml, visual.stl, "
            "collision.stl}\n");
  EXPECT_FALSE(t.to_json().contains("urdf"));
  t.urdf = "panda_with_probe.urdf";
  EXPECT_EQ(t.to_json()["urdf"], "panda_with_probe.urdf");
}

TEST(RunScanArm, HandEyeErrorsAreAgainstTheTruthAndTheTruthTheModelCanHold) {
  ScanWorld world;
  world.X_true.translation() = Vec3(0.02, 0, 0.05);
  world.X_initial.translation() = Vec3(0.02, 0.004, 0.05);  // 4 mm off
  HandEyeStage he;
  he.X_used = world.X_true;
  he.X_used.translation().x() += 1e-3;  // 1 mm off the truth
  he.std_translation_m = 2e-4;
  ScanRunSummary s;
  add_hand_eye(s, world, he, nullptr);
  EXPECT_NEAR(s.initial_error.translation_m, 4e-3, 1e-12);
  EXPECT_NEAR(s.used_error.translation_m, 1e-3, 1e-12);
  EXPECT_DOUBLE_EQ(s.handeye_std_translation_m, 2e-4);
  EXPECT_FALSE(s.has_model_equivalent);
  // A true arm whose flange is 1 mm further along x than the model's: the
  // estimate that absorbed it is exact against E X_true.
  const RobotModel panda = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  const KinematicChain chain = panda.chain("panda_link8");
  ScanArm arm;
  arm.truth = &chain;
  arm.T_tool.translation() = Vec3(1e-3, 0, 0);
  add_hand_eye(s, world, he, &arm);
  ASSERT_TRUE(s.has_model_equivalent);
  EXPECT_NEAR(s.used_error_vs_model_equivalent.translation_m, 0, 1e-12);
  EXPECT_NEAR(s.initial_error_vs_model_equivalent.translation_m, std::hypot(1e-3, 4e-3), 1e-12);
  ScanEvaluation ev;
  ev.time_s = 1.5;
  ev.has_view_error = true;
  ev.view_error_rms_m = 3e-4;
  add_evaluation(s, ev);  // no kinematics (direct placement): the view error has nowhere to go
  EXPECT_DOUBLE_EQ(s.evaluation_s, 1.5);
  s.kinematics = ScanKinematics{};
  add_evaluation(s, ev);
  EXPECT_DOUBLE_EQ(s.kinematics->view_error_rms_m, 3e-4);
}
