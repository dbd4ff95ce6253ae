// Accuracy versus budget (pipelines/calibration_budget.hpp) on the 6-joint
// UR10e: configurations chosen by O1 beat random ones of the same number, a
// noise-free tracker identifies the true robot exactly whatever the subset,
// and more configurations give a smaller error. Also the simulated arm's
// model error read from calibration.json (pipelines/calibration_sim_arm.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "metrobot/calibration/sampling.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/pipelines/calibration_budget.hpp"
#include "metrobot/pipelines/calibration_select.hpp"
#include "metrobot/pipelines/calibration_sim_arm.hpp"
#include "metrobot/pipelines/campaign_hardware.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;
namespace fs = std::filesystem;

namespace {
const std::string kData = METROBOT_DATA_DIR;

struct Ur10e {
  RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/ur10e.urdf");
  KinematicChain chain = robot.chain("tool0");
  std::vector<Vec3> markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  calib::CalibrationModel model = calib::CalibrationModel::build(chain, markers, calib::MeasurementKind::Points);
};

struct BudgetSetup {
  std::vector<Eigen::VectorXd> pool;
  calib::TrueRobot truth;
  std::vector<calib::Observation> validation_truth;
};
BudgetSetup make_setup(const Ur10e& u, const calib::SimulationOptions& sim, Rng& rng) {
  BudgetSetup s;
  calib::SamplingOptions so;
  s.pool = calib::sample_configurations(u.robot, u.chain, u.markers, 60, so, rng).configurations;
  const auto qval = calib::sample_configurations(u.robot, u.chain, u.markers, 15, so, rng).configurations;
  s.truth = calib::make_true_robot(u.chain, u.markers, sim, rng);
  (void)calib::simulate_measurements(s.truth, qval, sim, rng, &s.validation_truth);
  return s;
}
}  // namespace

TEST(CalibrationBudget, SelectedConfigurationsBeatRandomOnesOnAverage) {
  const Ur10e u;
  Rng rng(4);
  BudgetCurveOptions o;
  o.budgets = {6, 12, 24};
  o.random_draws = 4;
  const BudgetSetup s = make_setup(u, o.simulation, rng);
  const BudgetCurve c = budget_curve(u.model, s.pool, s.truth, s.validation_truth, o, rng);
  ASSERT_EQ(c.budgets.size(), 3u);
  double selected = 0, random = 0;
  for (size_t i = 0; i < c.budgets.size(); ++i) {
    EXPECT_EQ(c.budgets[i], o.budgets[i]);
    // 0.2 mm tracker noise: sub-millimetre after calibration, never exact.
    EXPECT_GT(c.selected_mm[i], 1e-3);
    EXPECT_LT(c.selected_mm[i], 1.0);
    EXPECT_GT(c.random_std_mm[i], 0);
    selected += c.selected_mm[i];
    random += c.random_mm[i];
  }
  EXPECT_LT(selected, random);
  EXPECT_LT(c.selected_mm[0], c.random_mm[0]);
  // Four times the configurations: the random subsets' error falls.
  EXPECT_LT(c.random_mm[2], c.random_mm[0]);
  const nlohmann::json j = c.to_json();
  ASSERT_EQ(j.size(), 3u);
  EXPECT_TRUE(j[1]["configurations"].is_number_integer());
  EXPECT_EQ(j[1]["configurations"].get<int>(), 12);
  EXPECT_EQ(j[2]["random_std_mm"].get<double>(), c.random_std_mm[2]);
  EXPECT_EQ(c.metric, "validation RMS error vs truth (mm)");
}

TEST(CalibrationBudget, ANoiseFreeTrackerIdentifiesTheTrueRobotFromAnySubset) {
  const Ur10e u;
  Rng rng(8);
  BudgetCurveOptions o;
  o.budgets = {12};
  o.random_draws = 2;
  o.simulation.tracker_noise_m = 0;
  const BudgetSetup s = make_setup(u, o.simulation, rng);
  const BudgetCurve c = budget_curve(u.model, s.pool, s.truth, s.validation_truth, o, rng);
  // The true robot differs from the URDF by millimetres; the model holds it
  // exactly, so exact data leave (numerically) nothing on fresh configurations.
  EXPECT_LT(c.selected_mm[0], 1e-3);
  EXPECT_LT(c.random_mm[0], 1e-3);
  EXPECT_LT(c.random_std_mm[0], 1e-3);
}

TEST(CalibrationBudget, RefusesABudgetBeyondThePool) {
  const Ur10e u;
  Rng rng(1);
  BudgetCurveOptions o;
  o.budgets = {61};
  const BudgetSetup s = make_setup(u, o.simulation, rng);
  try {
    (void)budget_curve(u.model, s.pool, s.truth, s.validation_truth, o, rng);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "budgets");
  }
  o.budgets = {6};
  o.random_draws = 0;
  EXPECT_THROW((void)budget_curve(u.model, s.pool, s.truth, s.validation_truth, o, rng), InputError);
}

TEST(CalibrationSimArm, ModelErrorComesFromTheCalibrationBesideTheUrdf) {
  const fs::path d = testutil::temp_dir("sim-arm");
  fs::create_directories(d);
  const std::string urdf = (d / "calibrated.urdf").string();
  // No calibration.json: a nominal model's 5 mm, over a lever of at least 0.3 m.
  calib::ModelError m = model_error_of(urdf, 0.5);
  EXPECT_DOUBLE_EQ(m.translation_m, calib::kUncalibratedModelError_m);
  EXPECT_DOUBLE_EQ(m.rotation_rad, 5e-3 / 0.5);
  EXPECT_DOUBLE_EQ(model_error_of(urdf, 0.1).rotation_rad, 5e-3 / 0.3);
  // The validation RMS, else the calibration RMS.
  write_file_atomic(
      (d / "calibration.json").string(),
      R"({"validation": {"after": {"rms_mm": 0.25}}, "identification": {"calibration_rms_after_mm": 0.1}})");
  m = model_error_of(urdf, 0.5);
  EXPECT_DOUBLE_EQ(m.translation_m, 0.25e-3);
  EXPECT_NE(m.source.find("validation RMS"), std::string::npos) << m.source;
  write_file_atomic((d / "calibration.json").string(), R"({"identification": {"calibration_rms_after_mm": 0.1}})");
  EXPECT_DOUBLE_EQ(model_error_of(urdf, 0.5).translation_m, 0.1e-3);
  write_file_atomic((d / "calibration.json").string(), "{not json");
  EXPECT_THROW(model_error_of(urdf, 0.5), InputError);
}

TEST(CalibrationSimArm, TheCampaignPlanRecordsTheModelErrorAtTheWorksDistance) {
  const fs::path d = testutil::temp_dir("plan-error");
  fs::create_directories(d);
  CampaignPlan plan;
  plan.robot_urdf = (d / "robot.urdf").string();
  record_model_error(plan);  // no true robot: nothing recorded
  EXPECT_EQ(plan.model_error_m, -1);
  plan.true_robot_urdf = "true.urdf";
  for (double r : {0.4, 0.8}) {
    PlannedWaypoint w;
    w.T_base_tool.translation() = Vec3(0, r, 0);
    plan.waypoints.push_back(w);
  }
  record_model_error(plan);
  EXPECT_DOUBLE_EQ(plan.model_error_m, calib::kUncalibratedModelError_m);
  EXPECT_DOUBLE_EQ(plan.model_error_rad, calib::kUncalibratedModelError_m / 0.6);  // mean distance 0.6 m
}

TEST(CalibrationBudget, ARandomSubsetOfEveryCandidateIsThePool) {
  const Ur10e u;
  Rng rng(2);
  calib::SamplingOptions so;
  const auto pool = calib::sample_configurations(u.robot, u.chain, u.markers, 20, so, rng).configurations;
  const auto js = calib::candidate_jacobians(u.model, pool);
  const calib::SelectionResult sel = calib::select_configurations(u.model, pool, 10);
  // All 20 in a shuffled order: the pool's own indices, whatever the shuffle.
  const calib::Identifiability all = random_subset_index(js, 20, rng);
  EXPECT_NEAR(all.O1, sel.pool_index.O1, 1e-9 * std::abs(sel.pool_index.O1));
  EXPECT_NEAR(all.condition, sel.pool_index.condition, 1e-9 * sel.pool_index.condition);
  // Ten at random carry less information than the ten chosen for it.
  EXPECT_LT(random_subset_index(js, 10, rng).O1, sel.index.O1);
}
