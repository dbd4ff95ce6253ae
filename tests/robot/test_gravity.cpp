// Gravity torques of a chain against hand-derived formulas (a planar
// two-link arm) and against the derivative of the potential energy (the
// Panda with its URDF masses); the URDF's <inertial> as read.
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/robot/gravity.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;

namespace {
// Two links in the x-z plane, both joints about y: link 1 is 0.5 m long
// (its mass at 0.2 m), link 2 0.4 m (its mass at 0.15 m); a tip frame on a fixed joint.
const char* kPlanar = R"(<robot name="planar">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="3.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="2.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.4 0 0"/></joint>
</robot>)";
}  // namespace

TEST(Gravity, InertialsAreReadWithTheirLines) {
  const RobotModel r = RobotModel::from_urdf_string(kPlanar, "planar.urdf");
  ASSERT_NE(r.inertial("l1"), nullptr);
  EXPECT_DOUBLE_EQ(r.inertial("l1")->mass_kg, 3.0);
  EXPECT_DOUBLE_EQ(r.inertial("l2")->com_m.x(), 0.15);
  EXPECT_EQ(r.inertial("l1")->source_line, 3);
  EXPECT_EQ(r.inertial("tip"), nullptr);
  EXPECT_EQ(r.link_line("tip"), 5);
}

TEST(Gravity, PlanarTwoLinkArmMatchesTheHandFormula) {
  const RobotModel r = RobotModel::from_urdf_string(kPlanar, "planar.urdf");
  const KinematicChain c = r.chain("tip");
  // A rotation by t about +y takes x to (cos t, 0, -sin t): a point at
  // distance l along the link feels the torque m g l cos(t) about y.
  const double g = kStandardGravity, m1 = 3, m2 = 2, mt = 1.5;
  const std::vector<ChainMass> masses = {{0, m1, Vec3(0.2, 0, 0)}, {1, m2, Vec3(0.15, 0, 0)}, {2, mt, Vec3::Zero()}};
  for (const auto& [q1, q2] : {std::pair{0.0, 0.0}, {0.7, -1.1}, {-0.4, 2.0}}) {
    Eigen::VectorXd q(2);
    q << q1, q2;
    const double c1 = std::cos(q1), c12 = std::cos(q1 + q2);
    const double tau2 = g * (m2 * 0.15 * c12 + mt * 0.4 * c12);
    const double tau1 = g * (m1 * 0.2 * c1 + m2 * (0.5 * c1 + 0.15 * c12) + mt * (0.5 * c1 + 0.4 * c12));
    const Eigen::VectorXd tau = gravity_torque(c, masses, q);
    EXPECT_NEAR(tau[0], tau1, 1e-12);
    EXPECT_NEAR(tau[1], tau2, 1e-12);
  }
}

TEST(Gravity, PandaTorqueIsMinusTheGradientOfThePotentialEnergy) {
  const RobotModel r = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf");
  const KinematicChain c = r.chain("panda_link8");
  std::vector<ChainMass> masses;
  for (size_t k = 0; k < c.joints.size(); ++k)
    if (const LinkInertial* in = r.inertial(c.joints[k].child_link))
      masses.push_back({static_cast<int>(k), in->mass_kg, in->com_m});
  ASSERT_EQ(masses.size(), 7u);  // panda_link1..7; panda_link8 is a massless frame
  masses.push_back({static_cast<int>(c.joints.size()) - 1, 2.0, Vec3(0.01, 0.0, 0.08)});
  auto potential = [&](const Eigen::VectorXd& q) {
    const std::vector<Iso3> f = link_frames(c, q);
    double V = 0;
    for (const auto& m : masses) V += m.mass_kg * kStandardGravity * (f[m.joint] * m.com_m).z();
    return V;
  };
  Eigen::VectorXd q(7);
  q << 0.3, -0.5, 0.2, -2.0, 0.4, 1.6, -0.7;
  const Eigen::VectorXd tau = gravity_torque(c, masses, q);
  for (int i = 0; i < 7; ++i) {
    const double h = 1e-6;
    Eigen::VectorXd a = q, b = q;
    a[i] += h;
    b[i] -= h;
    EXPECT_NEAR(tau[i], -(potential(a) - potential(b)) / (2 * h), 1e-6) << "joint " << i + 1;
  }
  EXPECT_GT(tau.cwiseAbs().maxCoeff(), 5.0);  // a real load, not a vacuous match
}
