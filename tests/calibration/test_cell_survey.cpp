// The simulated cell survey (robot-world hand-eye with the believed FK) and
// the true arm it places: independent truths are the frames the simulation
// builds (a believed model equal to the truth must leave B and E at the
// identity, up to the survey noise) and the FK of the true chain.
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/calibration/cell_survey.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::calib;

namespace {
const std::string kData = METROBOT_DATA_DIR;

double angle_of(const Iso3& T) { return Eigen::AngleAxisd(T.linear()).angle(); }
}  // namespace

TEST(CellSurvey, PerfectModelPlacesTheTrueRobotWhereTheBelievedOneIs) {
  const RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  const KinematicChain chain = robot.chain("panda_link8");
  ModelError me;  // a perfect model: only the tracker and robot noise remain
  Rng rng(5);
  const CellSurvey s =
      survey_cell(chain, chain, me, kRobotRepeatabilityTranslation_m, kRobotRepeatabilityRotation_rad, "test", rng);
  EXPECT_EQ(s.configurations, kSurveyConfigurations);
  // The survey's own noise: 0.1 mm robot repeatability, 0.2 mm tracker noise.
  EXPECT_LT(s.T_believed_truebase.translation().norm(), 1e-3);
  EXPECT_LT(angle_of(s.T_believed_truebase), 2e-3);
  EXPECT_LT(s.T_believedflange_trueflange.translation().norm(), 1e-3);
  EXPECT_LT(angle_of(s.T_believedflange_trueflange), 2e-3);
  // The residuals are the noise: sigma0 about 1 (well below the refusal at 5).
  EXPECT_GT(s.sigma0, 0.3);
  EXPECT_LT(s.sigma0, 2.0);
  EXPECT_GT(s.residual_translation_rms_m, 0);
  EXPECT_LT(s.residual_translation_rms_m, 1e-3);

  // The true arm's tool pose then is the true FK, to the survey's error.
  TrueArm arm;
  arm.chain = std::make_shared<KinematicChain>(chain);
  arm.survey = s;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(chain.dof());
  q << 0.1, -0.5, 0.2, -2.0, 0.1, 1.4, 0.5;
  EXPECT_LT((arm.tool_pose(q).translation() - forward_kinematics(chain, q).translation()).norm(), 2e-3);
}

TEST(CellSurvey, RefusesABelievedModelWorseThanStated) {
  const RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  const KinematicChain chain = robot.chain("panda_link8");
  const auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  SimulationOptions so;  // joint origin errors of about a millimetre
  Rng rng(2);
  const TrueRobot truth = make_true_robot(chain, markers, so, rng);
  ModelError claimed;  // claims to be perfect
  claimed.source = "claimed";
  try {
    survey_cell(chain, truth.chain, claimed, kRobotRepeatabilityTranslation_m, kRobotRepeatabilityRotation_rad,
                "cell.yaml", rng);
    ADD_FAILURE() << "a model worse than stated was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "cell.yaml");
    EXPECT_NE(std::string(e.what()).find("does not fit the believed model"), std::string::npos) << e.what();
  }
  // Stating the model's real error (the truth's few millimetres) lets it pass.
  ModelError honest;
  honest.translation_m = 5e-3;
  honest.rotation_rad = 5e-3 / 0.5;
  const CellSurvey s = survey_cell(chain, truth.chain, honest, kRobotRepeatabilityTranslation_m,
                                   kRobotRepeatabilityRotation_rad, "cell.yaml", rng);
  EXPECT_LE(s.sigma0, 5);
}
