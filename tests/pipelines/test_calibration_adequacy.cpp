// The identification says when its model is wrong: on data from a rigid true
// arm (inside the model class) with the stated tracker noise the residual
// passes the chi-square test; on data from a compliant arm (a Panda with a
// 2 kg tool and typical joint stiffnesses) the rigid model fails it, and the
// uncertainty it then reports, scaled, predicts the real validation error
// (against the noise-free truth) far better than the covariance alone.
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/calibration/compliance.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/pipelines/calibration_identify.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;

namespace {
const std::string kData = METROBOT_DATA_DIR;

IdentifySummary identify_simulated(bool compliant, unsigned long seed, double stated_noise_m = 0.2e-3) {
  const RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  const KinematicChain chain = robot.chain("panda_link8");
  const auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  Rng rng(seed);
  calib::SamplingOptions so;
  const auto qcal = calib::sample_configurations(robot, chain, markers, 100, so, rng).configurations;
  const auto qval = calib::sample_configurations(robot, chain, markers, 50, so, rng).configurations;
  calib::SimulationOptions sim;  // 0.2 mm per axis
  calib::TrueRobot truth = calib::make_true_robot(chain, markers, sim, rng);
  if (compliant) {
    truth.compliance.stiffness = calib::default_joint_stiffness(chain.dof());
    truth.compliance.tool = {2.0, Vec3(0.0, 0.0, 0.1)};
    truth.compliance.masses = calib::chain_masses(robot, chain, truth.compliance.tool);
  }
  IdentifyInputs in;
  in.data = calib::simulate_measurements(truth, qcal, sim, rng);
  in.validation = calib::simulate_measurements(truth, qval, sim, rng, &in.validation_truth);
  in.noise_m = stated_noise_m;  // stated as a datasheet would, never the stiffness
  // What the user's files say: the URDF's masses and the tool's (the markers YAML), not the stiffness.
  in.masses = calib::chain_masses(robot, chain, {2.0, Vec3(0.0, 0.0, 0.1)});
  return identify_calibration(chain, markers, in);
}
}  // namespace

TEST(CalibrationAdequacy, RigidTruthWithTheStatedNoiseIsAdequate) {
  const IdentifySummary s = identify_simulated(false, 21);
  const calib::Adequacy& a = s.adequacy;
  ASSERT_TRUE(a.tested);
  EXPECT_TRUE(a.adequate) << "ratio " << a.ratio << " p " << a.p_value;
  // ratio = sqrt(chi2 / dof): under the model its standard deviation is
  // 1 / sqrt(2 dof) (0.016 for ~2000 dof); 4 of them is a 1-in-30000 miss.
  EXPECT_GT(a.dof, 1500);
  EXPECT_NEAR(a.ratio, 1.0, 4.0 / std::sqrt(2.0 * a.dof));
  EXPECT_GT(a.p_value, 1e-3);
  EXPECT_NEAR(a.expected_rms_mm, 0.2 * std::sqrt(double(a.dof) / s.result.n_residuals), 1e-12);
  EXPECT_TRUE(s.reliable()) << (s.reliability.issues.empty() ? "" : s.reliability.issues[0]);
  // Not scaled: the predicted error is the covariance's.
  EXPECT_EQ(s.predicted_rms_mm, s.predicted_rms_unscaled_mm);
  // Compliance explains nothing there: at most the chance drop of a few chi-square units.
  ASSERT_TRUE(s.compliance_check.tested);
  EXPECT_FALSE(s.compliance_check.explains());
  EXPECT_GT(s.compliance_check.p_value, 1e-4);
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["adequacy"]["adequate"], true);
  EXPECT_DOUBLE_EQ(j["adequacy"]["ratio"].get<double>(), a.ratio);
}

TEST(CalibrationAdequacy, CompliantArmMakesTheRigidModelInadequateAndTheScaledErrorHonest) {
  const IdentifySummary s = identify_simulated(true, 21);
  const calib::Adequacy& a = s.adequacy;
  ASSERT_TRUE(a.tested);
  EXPECT_FALSE(a.adequate);
  EXPECT_GT(a.ratio, 1.3);
  EXPECT_LT(a.p_value, 1e-6);
  EXPECT_FALSE(s.reliable());
  bool named = false;
  for (const auto& i : s.reliability.issues) named |= i.find("compliance") != std::string::npos;
  EXPECT_TRUE(named);
  // The real error of the calibrated model at fresh configurations, against the noise-free truth.
  ASSERT_TRUE(s.has_truth);
  const double real = s.truth_after.overall.rms_mm, scaled = s.predicted_rms_mm, raw = s.predicted_rms_unscaled_mm;
  EXPECT_LT(raw, 0.5 * real);  // the covariance alone is far too optimistic
  EXPECT_LT(std::abs(scaled - real), 0.3 * std::abs(raw - real)) << "real " << real << " scaled " << scaled;
  EXPECT_GT(scaled, 0.6 * real);
  // The residual is gravity's: the compliance check explains it and finds the
  // simulated stiffness it never read (3e4 N m/rad for joints 2-4, 1e4 for 5-6).
  const calib::ComplianceCheck& c = s.compliance_check;
  ASSERT_TRUE(c.explains()) << c.excess_explained;
  EXPECT_GT(c.excess_explained, 0.9);
  EXPECT_NEAR(c.residual_rms_after_mm, a.expected_rms_mm, 0.05 * a.expected_rms_mm);
  EXPECT_FALSE(c.identified[0]);  // a vertical first axis: gravity has no torque about it
  EXPECT_FALSE(c.identified[6]);  // the tool's centre of mass on the last axis: none either
  const Eigen::VectorXd k_true = calib::default_joint_stiffness(7);
  for (int i = 1; i <= 3; ++i) EXPECT_NEAR(c.stiffness(i), k_true[i], 0.1 * k_true[i]) << "joint " << i + 1;
  for (int i = 4; i <= 5; ++i) EXPECT_NEAR(c.stiffness(i), k_true[i], 4 * c.stiffness_std(i)) << "joint " << i + 1;
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["compliance_check"]["explains"], true);
  EXPECT_EQ(j["adequacy"]["adequate"], false);
  EXPECT_EQ(j["adequacy"]["uncertainty_scaled"], true);
  EXPECT_DOUBLE_EQ(j["validation"]["predicted_rms_mm"].get<double>(), scaled);
}

// The other tail: a tracker five times better than stated (0.2 mm data, 1 mm
// stated) leaves a residual far below the noise. Every uncertainty drawn
// from the stated noise then overstates the error: flagged, not exit 0.
TEST(CalibrationAdequacy, AResidualFarBelowTheStatedNoiseIsFlagged) {
  const IdentifySummary s = identify_simulated(false, 21, 1.0e-3);
  ASSERT_TRUE(s.adequacy.tested);
  EXPECT_TRUE(s.adequacy.adequate);  // the model explains the data
  EXPECT_TRUE(s.adequacy.noise_overstated);
  EXPECT_NEAR(s.adequacy.ratio, 0.2, 0.02);
  EXPECT_FALSE(s.reliable());
  bool named = false;
  for (const auto& i : s.reliability.issues) named |= i.find("stated noise is too large") != std::string::npos;
  EXPECT_TRUE(named);
  // Stated right: not flagged.
  EXPECT_FALSE(identify_simulated(false, 21).adequacy.noise_overstated);
}
