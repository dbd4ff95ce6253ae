// The calibration and hand-eye stages and their typed summaries: the
// summaries' JSON carries the fields the stages computed (read back by key
// here only to check the writer), and the figures match independent truths
// (a calibrated chain equal to the nominal one reaches its own FK exactly,
// order statistics of a known sample, noise-free hand-eye data solved exactly).
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/pipelines/calibration_compensate.hpp"
#include "metrobot/pipelines/calibration_identify.hpp"
#include "metrobot/pipelines/calibration_report.hpp"
#include "metrobot/pipelines/calibration_select.hpp"
#include "metrobot/pipelines/handeye_summary.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;

namespace {
const std::string kData = METROBOT_DATA_DIR;

struct Panda {
  RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  KinematicChain chain = robot.chain("panda_link8");
  std::vector<Vec3> markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
};

CsvTable table(std::vector<std::string> header, std::vector<std::vector<double>> rows) {
  CsvTable t;
  t.header = std::move(header);
  t.rows = std::move(rows);
  for (size_t i = 0; i < t.rows.size(); ++i) t.line_of_row.push_back(static_cast<int>(i) + 2);
  return t;
}
}  // namespace

TEST(CalibrationSummaries, IdentifyOnSimulatedDataRecoversTheTruthAndReportsIt) {
  Panda p;
  Rng rng(3);
  calib::SamplingOptions so;
  const auto qcal = calib::sample_configurations(p.robot, p.chain, p.markers, 40, so, rng).configurations;
  const auto qval = calib::sample_configurations(p.robot, p.chain, p.markers, 15, so, rng).configurations;
  calib::SimulationOptions sim;
  const calib::TrueRobot truth = calib::make_true_robot(p.chain, p.markers, sim, rng);
  IdentifyInputs in;
  in.data = calib::simulate_measurements(truth, qcal, sim, rng);
  in.validation = calib::simulate_measurements(truth, qval, sim, rng, &in.validation_truth);
  in.noise_m = sim.tracker_noise_m;
  in.noise_source = "stated";
  IdentifySummary s = identify_calibration(p.chain, p.markers, in);
  s.metrobot = "test";
  ASSERT_TRUE(s.has_validation && s.has_truth);
  EXPECT_TRUE(s.reliable()) << (s.reliability.issues.empty() ? "" : s.reliability.issues[0]);
  EXPECT_EQ(s.n_configurations, 40);
  EXPECT_EQ(s.n_validation, 15);
  // Against the noise-free truth: millimetres before, a tenth of a millimetre after.
  EXPECT_GT(s.truth_before.overall.rms_mm, 1.0);
  EXPECT_LT(s.truth_after.overall.rms_mm, 0.2);
  // Against measurements the floor is the tracker's chi-3 noise: sqrt(3) sigma RMS.
  EXPECT_NEAR(s.noise_floor().rms_mm, std::sqrt(3.0) * 1e3 * sim.tracker_noise_m, 1e-12);
  EXPECT_EQ(s.noise_source, "stated");
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["validation"]["truth_after"]["rms_mm"].get<double>(), s.truth_after.overall.rms_mm);
  EXPECT_EQ(j["validation"]["model_error_rms_mm"].get<double>(), s.model_error_rms_mm());
  EXPECT_EQ(j["identification"]["n_configurations"].get<int>(), 40);
  EXPECT_EQ(j["n_parameters"].get<int>(), s.model.n_free());
  EXPECT_EQ(j["options"]["robust_loss"], "none");
  EXPECT_EQ(j["reliable"].get<bool>(), true);
  const std::string brief = s.brief_report();
  EXPECT_NE(brief.find(fmt::format("from 40 configurations in {:.3f} s", s.result.time_s)), std::string::npos) << brief;
  EXPECT_NE(brief.find(fmt::format("{:8.4f}", s.truth_after.overall.rms_mm)), std::string::npos) << brief;
  EXPECT_NE(calibration_markdown(s).find("# Kinematic calibration report"), std::string::npos);
  EXPECT_NE(calibration_html_section(s).find("<svg"), std::string::npos);
}

TEST(CalibrationSummaries, SelectKeepsTheRequestedCountAndBeatsARandomSubset) {
  Panda p;
  const auto model = calib::CalibrationModel::build(p.chain, p.markers, calib::MeasurementKind::Points);
  Rng rng(1);
  SelectSummary s = select_calibration_configurations(model, p.robot, p.chain, p.markers, 80, 25, {}, {}, rng);
  EXPECT_EQ(s.configurations.size(), 25u);
  EXPECT_EQ(s.selected_index.configurations, 25);
  EXPECT_GT(s.selected_index.O1, s.random_subset_index.O1);
  EXPECT_TRUE(std::isfinite(s.condition_own_scaling));
  EXPECT_TRUE(s.reliable());
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["selected_index"]["O1"].get<double>(), s.selected_index.O1);
  EXPECT_EQ(j["candidates"].get<int>(), 80);
  EXPECT_EQ(j["sampler"], "random");
  s.reliability_issues.push_back("x");
  EXPECT_FALSE(s.to_json()["reliable"].get<bool>());
  EXPECT_NE(s.brief_report().find("selected 25 of 80 candidates (random sampler, seed 1)"), std::string::npos);
}

TEST(CalibrationSummaries, CompensationOfTheNominalRobotReachesItsOwnPoses) {
  Panda p;
  Eigen::VectorXd q1(7), q2(7);
  q1 << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  q2 << 0.1, -0.5, 0.2, -2.0, 0.1, 1.4, 0.5;
  const CsvTable t = table({"q1", "q2", "q3", "q4", "q5", "q6", "q7"}, {std::vector<double>(q1.data(), q1.data() + 7),
                                                                        std::vector<double>(q2.data(), q2.data() + 7)});
  EXPECT_FALSE(compensation_pose_mode(t, "t.csv", 7));
  const CompensationTargets targets = read_compensation_targets(t, "t.csv", p.chain, &p.chain);
  ASSERT_EQ(targets.targets.size(), 2u);
  EXPECT_TRUE(targets.targets[1].isApprox(forward_kinematics(p.chain, q2)));
  Rng rng(1);
  CompensateSummary s = compensate_targets(p.chain, targets, {}, rng);
  EXPECT_EQ(s.reached, 2);
  EXPECT_LT(s.worst_position_error_m, 1e-9);
  EXPECT_LT(s.worst_joint_change_rad, 1e-6);  // the seed is the answer
  EXPECT_EQ(s.to_json()["mode"], "nominal joint commands");
  EXPECT_EQ(s.to_json()["targets"].get<int>(), 2);

  // A pose 4 m away is refused with its row and line; a bad quaternion names its line.
  const CsvTable far =
      table({"x", "y", "z", "qx", "qy", "qz", "qw"}, {{0.4, 0.1, 0.5, 1, 0, 0, 0}, {3, 3, 3, 1, 0, 0, 0}});
  const CompensateSummary f =
      compensate_targets(p.chain, read_compensation_targets(far, "p.csv", p.chain, nullptr), {}, rng);
  EXPECT_EQ(f.reached, 1);
  ASSERT_EQ(f.failed.size(), 1u);
  EXPECT_EQ(f.failed[0].row, 2);
  EXPECT_EQ(f.failed[0].line, 3);
  EXPECT_NE(f.csv().find("nan"), std::string::npos);
  const CsvTable bad = table({"x", "y", "z", "qx", "qy", "qz", "qw"}, {{0.4, 0.1, 0.5, 1, 0, 0, 1}});
  try {
    read_compensation_targets(bad, "p.csv", p.chain, nullptr);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.field(), "qx,qy,qz,qw");
  }
  EXPECT_THROW(compensation_pose_mode(table({"a"}, {{1}}), "p.csv", 7), InputError);
}

TEST(HandeyeSummaries, DistributionIsTheOrderStatistics) {
  const Distribution d = distribution_of({5, 1, 4, 2, 3});
  EXPECT_FALSE(d.empty);
  EXPECT_DOUBLE_EQ(d.median, 3);
  EXPECT_DOUBLE_EQ(d.p95, 4 + 0.8 * (5 - 4));
  EXPECT_DOUBLE_EQ(d.max, 5);
  EXPECT_TRUE(distribution_of({}).empty);
}

TEST(HandeyeSummaries, NoiseFreeTrialsAreSolvedExactlyByEveryMethod) {
  handeye::SimulationOptions so;
  so.noise = {1e-9, 1e-9, 0, 0};  // camera sigmas must be > 0 (they weigh the refinement)
  HandeyeSimulateSummary s = simulate_handeye_trials(so, 2, 7, true, {});
  s.output = "out";
  ASSERT_EQ(s.results.size(), 2u);
  EXPECT_EQ(s.results[1].seed, 8u);
  EXPECT_EQ(s.poses, 24);
  for (const auto& t : s.results) {
    ASSERT_EQ(t.solves.size(), 4u);
    for (const auto& sv : t.solves) {
      EXPECT_LT(sv.X.translation_m, 1e-7) << handeye::to_string(sv.method);
      EXPECT_LT(sv.Z.rotation_rad, 1e-7) << handeye::to_string(sv.method);
    }
  }
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["x_name"], "T_flange_camera");
  EXPECT_EQ(j["error_summary"]["shah"]["X"]["translation_m"]["max"].get<double>(),
            s.errors.at(handeye::Method::Shah)[0].max);
  EXPECT_EQ(s.evaluation_json()["results"].size(), 2u);
  EXPECT_EQ(s.truth_json(1)["seed"].get<unsigned long>(), 8u);
  EXPECT_NE(s.brief_report().find("simulated 2 trial(s) of 24 poses (eye_in_hand, seed 7); wrote out"),
            std::string::npos);
}
