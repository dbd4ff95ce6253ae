// Joint compliance of the simulated true arm: the deflection of one joint
// under a known load equals torque / stiffness (solved independently here),
// infinite stiffness is the rigid arm exactly, and bad masses or stiffnesses
// are input errors naming the file, the line and the key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "input_error_of.hpp"
#include "metrobot/calibration/compliance.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::calib;
namespace fs = std::filesystem;

namespace {
const std::string kData = METROBOT_DATA_DIR;

// One horizontal link (revolute about y) with its mass at 0.3 m and a tool
// frame 0.5 m out on a fixed joint; `inertial` replaces link l1's inertial.
std::string one_link(const std::string& inertial = R"(<inertial><origin xyz="0.3 0 0"/><mass value="4.0"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>)") {
  return R"(<robot name="one">
  <link name="base"/>
  <link name="l1">)" +
         inertial + R"(</link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0.5 0 0"/></joint>
</robot>)";
}

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("metrobot_compliance_" + name);
  std::ofstream(p) << text;
  return p.string();
}

template <class F>
InputError input_error(F&& f) {
  return testutil::input_error_of(f);
}
}  // namespace

TEST(Compliance, OneJointDeflectsByTorqueOverStiffness) {
  const RobotModel r = RobotModel::from_urdf_string(one_link(), "one.urdf");
  const KinematicChain c = r.chain("tool");
  JointCompliance jc;
  jc.stiffness = Eigen::VectorXd::Constant(1, 2.0e3);  // soft, so the deflection is large enough to matter
  jc.tool = {1.5, Vec3(0.1, 0, 0)};                    // at 0.6 m from the axis
  jc.masses = chain_masses(r, c, jc.tool);
  ASSERT_EQ(jc.masses.size(), 2u);
  // theta - q = g (4 * 0.3 + 1.5 * 0.6) cos(theta) / k: solved by Newton here.
  const double g = kStandardGravity, mgl = g * (4.0 * 0.3 + 1.5 * 0.6), k = 2.0e3;
  for (double q0 : {0.0, 0.6, -1.2}) {
    double t = q0;
    for (int i = 0; i < 50; ++i) t -= (t - q0 - mgl * std::cos(t) / k) / (1 + mgl * std::sin(t) / k);
    Eigen::VectorXd q(1);
    q << q0;
    const Eigen::VectorXd theta = deflected_configuration(c, jc, q);
    EXPECT_NEAR(theta[0], t, 1e-12) << "q " << q0;
    EXPECT_GT(theta[0] - q0, 0.5 * mgl * std::cos(q0) / k);  // the link sags by about tau / k (~10 mrad)
  }
}

// A joint too soft for its load has no equilibrium the fixed point reaches
// (mgl / k = 10.6 > 1): NaN from the kernel, not a wrong deflection.
TEST(Compliance, AJointTooSoftForItsLoadGivesNoDeflection) {
  const RobotModel r = RobotModel::from_urdf_string(one_link(), "one.urdf");
  const KinematicChain c = r.chain("l1");
  JointCompliance jc;
  jc.stiffness = Eigen::VectorXd::Constant(1, 2.0);
  jc.tool = {1.5, Vec3(0.1, 0, 0)};
  jc.masses = chain_masses(r, c, jc.tool);
  Eigen::VectorXd q(1);
  q << 0.3;
  EXPECT_TRUE(deflected_configuration(c, jc, q).hasNaN());
  jc.stiffness[0] = 2.0e3;
  EXPECT_TRUE(deflected_configuration(c, jc, q).allFinite());
}

TEST(Compliance, InfiniteStiffnessIsTheRigidArmExactly) {
  const RobotModel r = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  const KinematicChain c = r.chain("panda_link8");
  const auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  Rng rng(5);
  TrueRobot rigid = make_true_robot(c, markers, SimulationOptions{}, rng);
  TrueRobot stiff = rigid;
  stiff.compliance.stiffness = Eigen::VectorXd::Constant(7, INFINITY);
  stiff.compliance.masses = chain_masses(r, c, {2.0, Vec3(0, 0, 0.08)});
  TrueRobot soft = stiff;
  soft.compliance.stiffness = default_joint_stiffness(7);
  Eigen::VectorXd q(7);
  q << 0.2, 0.4, -0.3, -1.8, 0.5, 2.0, 0.3;
  EXPECT_EQ(deflected_configuration(c, stiff.compliance, q), q);
  const Observation a = true_observation(rigid, q), b = true_observation(stiff, q), s = true_observation(soft, q);
  double moved = 0;
  for (size_t m = 0; m < markers.size(); ++m) {
    EXPECT_EQ(a.markers[m], b.markers[m]);
    moved = std::max(moved, (s.markers[m] - a.markers[m]).norm());
  }
  // The default stiffnesses move the markers by a fraction of a millimetre to a few millimetres.
  EXPECT_GT(moved, 2e-4);
  EXPECT_LT(moved, 5e-3);
}

TEST(Compliance, DefaultStiffnessIsStifferForTheBigJoints) {
  const Eigen::VectorXd k = default_joint_stiffness(7);
  EXPECT_EQ(k.head(4), Eigen::VectorXd::Constant(4, 3e4));
  EXPECT_EQ(k.tail(3), Eigen::VectorXd::Constant(3, 1e4));
}

TEST(Compliance, ALinkWithoutInertialIsAnInputErrorNamingItsLine) {
  const RobotModel r = RobotModel::from_urdf_string(one_link(""), "one.urdf");
  const InputError e = input_error([&] { chain_masses(r, r.chain("tool"), {}); });
  EXPECT_EQ(e.file(), "one.urdf");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "link 'l1'.inertial");
  // The fixed joint's massless tool frame is no error: the full Panda has one (panda_link8).
  const RobotModel p = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  EXPECT_EQ(chain_masses(p, p.chain("panda_link8"), {}).size(), 7u);
}

TEST(Compliance, ANegativeMassIsAnInputErrorNamingTheMassLine) {
  const RobotModel r = RobotModel::from_urdf_string(
      one_link("<inertial><origin xyz=\"0.3 0 0\"/>\n<mass value=\"-4.0\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" "
               "iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial>"),
      "neg.urdf");
  const InputError e = input_error([&] { chain_masses(r, r.chain("tool"), {}); });
  EXPECT_EQ(e.file(), "neg.urdf");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "link 'l1'.inertial.mass");
}

TEST(Compliance, BadStiffnessListsAreInputErrors) {
  EXPECT_EQ(input_error([] { check_joint_stiffness(Eigen::VectorXd::Constant(6, 1e4), 7, "", 0, "--k"); }).field(),
            "--k");
  Eigen::VectorXd k = default_joint_stiffness(7);
  k[2] = -1e4;
  EXPECT_NE(std::string(input_error([&] { check_joint_stiffness(k, 7, "", 0, "--k"); }).what()).find("joint 3"),
            std::string::npos);
  k[2] = NAN;
  input_error([&] { check_joint_stiffness(k, 7, "", 0, "--k"); });
  k[2] = INFINITY;  // a rigid joint
  EXPECT_NO_THROW(check_joint_stiffness(k, 7, "", 0, "--k"));
}

TEST(Compliance, ToolLoadIsReadFromTheMarkersYamlAndChecked) {
  const std::string ok = write_file("ok.yaml", "markers:\n  - [0, 0, 0.1]\nmass_kg: 2.0\ncom: [0.01, 0, 0.08]\n");
  const ToolLoad t = read_tool_load(ok);
  EXPECT_DOUBLE_EQ(t.mass_kg, 2.0);
  EXPECT_EQ(t.com_m, Vec3(0.01, 0, 0.08));
  EXPECT_DOUBLE_EQ(read_tool_load(kData + "/tools/markers7.yaml").mass_kg, 0.0);  // no keys: no load
  const std::string neg = write_file("neg.yaml", "markers:\n  - [0, 0, 0.1]\nmass_kg: -2\n");
  InputError e = input_error([&] { read_tool_load(neg); });
  EXPECT_EQ(e.file(), neg);
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "mass_kg");
  const std::string nan = write_file("nan.yaml", "markers:\n  - [0, 0, 0.1]\nmass_kg: .nan\n");
  EXPECT_EQ(input_error([&] { read_tool_load(nan); }).line(), 3);
  const std::string com = write_file("com.yaml", "markers:\n  - [0, 0, 0.1]\nmass_kg: 1\ncom: [0, 0]\n");
  e = input_error([&] { read_tool_load(com); });
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "com");
  // A misspelt load is refused (it would weigh nothing); the file's other keys are its own.
  const std::string typo = write_file("typo.yaml", "markers:\n  - [0, 0, 0.1]\nmass: 2.0\n");
  e = input_error([&] { read_tool_load(typo); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "mass");
  const std::string other = write_file("other.yaml", "markers:\n  - [0, 0, 0.1]\nvendor: acme\nmass_kg: 1.5\n");
  EXPECT_DOUBLE_EQ(read_tool_load(other).mass_kg, 1.5);
}
