// The campaign's plan stage (pipelines/campaign_plan.hpp) on the shipped
// Panda: joint targets planned or refused by their limits, degrees refused,
// a colliding start refused, the stored plan read back exactly.
#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/campaign_plan.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;

namespace {

PlanRequest joints_request(std::vector<Eigen::VectorXd> targets) {
  PlanRequest r;
  r.robot_urdf = std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf";
  r.model = RobotModel::from_urdf_file(r.robot_urdf);
  r.tool_link = "panda_link8";
  r.chain = r.model.chain(r.tool_link);
  r.home = testutil::home();
  r.trajectory = "joints";
  r.joint_targets = std::move(targets);
  r.seed = 7;
  return r;
}

}  // namespace

TEST(CampaignPlanStage, JointTargetsArePlannedFromTheLastReachableOneAndLimitsAreVerdicts) {
  Eigen::VectorXd a = testutil::home(), b = testutil::home(), c = testutil::home();
  a[0] = 0.3;
  b[3] = 0.5;  // joint 4's upper limit is -0.0698 rad: a skipped waypoint, not an error
  c[0] = -0.3;
  const CampaignPlan plan = plan_campaign(joints_request({a, b, c}));
  ASSERT_EQ(plan.waypoints.size(), 3u);
  EXPECT_EQ(plan.dof, 7);
  EXPECT_TRUE(plan.waypoints[0].reachable) << plan.waypoints[0].reason;
  EXPECT_FALSE(plan.waypoints[1].reachable);
  EXPECT_EQ(plan.waypoints[1].reason, "limits: joint target outside the joint limits");
  EXPECT_TRUE(plan.waypoints[2].reachable) << plan.waypoints[2].reason;
  // each path runs from the previous reachable target to this one
  ASSERT_GE(plan.waypoints[0].path.size(), 2u);
  EXPECT_LT((plan.waypoints[0].path.front() - testutil::home()).norm(), 1e-12);
  EXPECT_LT((plan.waypoints[0].path.back() - a).norm(), 1e-12);
  EXPECT_LT((plan.waypoints[2].path.front() - a).norm(), 1e-12);
  EXPECT_LT((plan.waypoints[2].path.back() - c).norm(), 1e-12);
  // the sensor pose is the target's forward kinematics
  EXPECT_TRUE(plan.waypoints[2].T_base_tool.isApprox(forward_kinematics(testutil::panda(), c), 1e-12));
  EXPECT_EQ(plan.summary, (nlohmann::json{{"trajectory", "joints"}, {"waypoints", 3}, {"reachable", 2}, {"seed", 7}}));
}

TEST(CampaignPlanStage, DegreesAndACollidingStartAreRefusedNamingTheField) {
  const KinematicChain chain = testutil::panda();
  Eigen::VectorXd deg(7);
  deg << -80, -17, 0, -131, 0, 100, 45;
  try {
    check_joint_units(chain, deg, "trajectory.waypoints[1]");
    ADD_FAILURE() << "degrees accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "trajectory.waypoints[1]");
    EXPECT_EQ(e.file(), "");  // the job adds file and line
    EXPECT_NE(std::string(e.what()).find("degrees given?"), std::string::npos) << e.what();
  }
  Eigen::VectorXd near = testutil::home();
  near[3] = 0.5;  // rad, a little beyond the limit: left to the planner
  EXPECT_NO_THROW(check_joint_units(chain, near, "robot.home"));
  // a box where the flange is at the start: the start configuration collides
  PlanRequest r = joints_request({testutil::home()});
  plan::CellObject box;
  box.name = "crate";
  box.type = plan::CellObject::Type::Box;
  box.pose.translation() = forward_kinematics(chain, testutil::home()).translation();
  box.size = Eigen::Vector3d(0.2, 0.2, 0.2);
  r.cell.objects.push_back(box);
  try {
    (void)plan_campaign(r);
    ADD_FAILURE() << "colliding start accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robot.home");
    EXPECT_NE(std::string(e.what()).find("crate"), std::string::npos) << e.what();
  }
}

TEST(CampaignPlanStage, TheStoredPlanReadsBackExactly) {
  CampaignPlan p;
  p.robot_urdf = "/x/panda.urdf";
  p.tool_link = "panda_link8";
  p.true_robot_urdf = "/x/true.urdf";
  p.model_error_m = 1.25e-3, p.model_error_rad = 2.5e-3, p.model_error_source = "calibration.json";
  p.dof = 2;
  p.home = Eigen::Vector2d(0.1, -0.2);
  PlannedWaypoint w;
  w.id = 4;
  w.reachable = true;
  w.q = Eigen::Vector2d(0.3, 1.0 / 3.0);
  w.T_base_tool.translation() = Eigen::Vector3d(0.4, -0.1, 0.7);
  w.T_base_tool.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  w.path = {p.home, w.q};
  p.waypoints = {w, PlannedWaypoint{5, false, "ik: no solution", {}, Eigen::Isometry3d::Identity(), {}}};
  p.summary = {{"trajectory", "rings"}};
  const nlohmann::json j = plan_to_json(p);
  EXPECT_EQ(j["waypoints"][0]["T_base_tool"][3], 0.4);  // row-major 4x4
  const CampaignPlan q = plan_from_json(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(plan_to_json(q), j);
  EXPECT_EQ(q.waypoints[0].q[1], 1.0 / 3.0);  // bit-exact through the text
  EXPECT_TRUE(q.waypoints[0].T_base_tool.isApprox(w.T_base_tool, 0));
  EXPECT_EQ(q.model_error_source, "calibration.json");
  EXPECT_EQ(q.waypoints[1].reason, "ik: no solution");
  nlohmann::json bad = j["waypoints"][0];
  bad["T_base_tool"].erase(0);
  EXPECT_THROW(waypoint_from_json(bad), std::invalid_argument);
}
