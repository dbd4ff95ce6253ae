#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/robot/ik.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/self_collision.hpp"

using namespace metrobot;

namespace {
const std::string kData = METROBOT_DATA_DIR;

Eigen::VectorXd random_q(const KinematicChain& c, Rng& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  Eigen::VectorXd q(c.dof());
  for (int i = 0; i < c.dof(); ++i) q[i] = c.lower()[i] + U(rng) * (c.upper()[i] - c.lower()[i]);
  return q;
}

Eigen::Matrix4d rotx(double a) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix();
  return T;
}
Eigen::Matrix4d rotz(double a) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix();
  return T;
}
Eigen::Matrix4d trans(double x, double y, double z) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 3) = Vec3(x, y, z);
  return T;
}

// Franka's published modified (Craig) DH table, flange included.
Eigen::Matrix4d panda_dh(const Eigen::VectorXd& q) {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double al[8] = {0, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2, 0};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 8; ++i) T = T * rotx(al[i]) * trans(a[i], 0, 0) * rotz(i < 7 ? q[i] : 0.0) * trans(0, 0, d[i]);
  return T;
}

// Universal Robots' published standard DH table for the UR10e.
Eigen::Matrix4d ur10e_dh(const Eigen::VectorXd& q) {
  const double d[6] = {0.1807, 0, 0, 0.17415, 0.11985, 0.11655};
  const double a[6] = {0, -0.6127, -0.57155, 0, 0, 0};
  const double al[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 6; ++i) T = T * rotz(q[i]) * trans(0, 0, d[i]) * trans(a[i], 0, 0) * rotx(al[i]);
  return T;
}
}  // namespace

TEST(RobotModel, PandaMatchesPublishedDh) {
  auto model = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  auto chain = model.chain("panda_link8");
  ASSERT_EQ(chain.dof(), 7);
  Rng rng(1);
  for (int t = 0; t < 200; ++t) {
    Eigen::VectorXd q = random_q(chain, rng);
    EXPECT_LT((forward_kinematics(chain, q).matrix() - panda_dh(q)).norm(), 1e-9);
  }
}

TEST(RobotModel, Ur10eMatchesPublishedDh) {
  auto model = RobotModel::from_urdf_file(kData + "/robots/ur10e.urdf");
  auto chain = model.chain("tool0");
  ASSERT_EQ(chain.dof(), 6);
  // base_link is turned by pi about z from the DH base; tool0 differs from the
  // DH end frame by a constant rotation. Both must be constant.
  const Eigen::Matrix4d A = rotz(M_PI);
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(6);
  const Eigen::Matrix4d B = (A * ur10e_dh(q0)).inverse() * forward_kinematics(chain, q0).matrix();
  EXPECT_LT((B.block<3, 1>(0, 3)).norm(), 1e-9) << "tool0 origin must be the DH end-frame origin";
  Rng rng(2);
  for (int t = 0; t < 200; ++t) {
    Eigen::VectorXd q = random_q(chain, rng);
    EXPECT_LT((forward_kinematics(chain, q).matrix() - A * ur10e_dh(q) * B).norm(), 1e-9);
  }
}

TEST(Kinematics, AnalyticJacobianMatchesNumeric) {
  for (auto [file, tip] : {std::pair{"panda.urdf", "panda_link8"}, std::pair{"ur10e.urdf", "tool0"}}) {
    auto model = RobotModel::from_urdf_file(kData + "/robots/" + file);
    auto chain = model.chain(tip);
    Rng rng(4);
    for (int t = 0; t < 50; ++t) {
      Eigen::VectorXd q = random_q(chain, rng);
      Vec3 p(0.05, -0.02, 0.1);
      EXPECT_LT((geometric_jacobian(chain, q, p) - numeric_jacobian(chain, q, p)).norm(), 1e-7) << file;
    }
  }
}

TEST(Kinematics, IkRecoversReachablePoses) {
  auto model = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  auto chain = model.chain("panda_link8");
  Rng rng(11);
  int ok = 0;
  for (int t = 0; t < 30; ++t) {
    Eigen::VectorXd q = random_q(chain, rng);
    Iso3 T = forward_kinematics(chain, q);
    IkResult r = solve_ik(chain, T, Eigen::VectorXd::Zero(7), rng);
    if (r.status != IkStatus::Converged) continue;
    ++ok;
    EXPECT_TRUE(chain.within_limits(r.q));
    Iso3 T2 = forward_kinematics(chain, r.q);
    EXPECT_LT((T2.translation() - T.translation()).norm(), 1e-6);
    EXPECT_LT(rotation_angle(T2.linear(), T.linear()), 1e-6);
  }
  EXPECT_GE(ok, 27);
}

TEST(Kinematics, SingularityMeasureVanishesAtStretchedElbow) {
  auto model = RobotModel::from_urdf_file(kData + "/robots/ur10e.urdf");
  auto chain = model.chain("tool0");
  Eigen::VectorXd q(6);
  q << 0, -1.0, 0.0, -1.0, 1.0, 0;  // elbow fully stretched: a translation direction is lost
  EXPECT_LT(singularity_measures(chain, q).sigma_min, 1e-9);
  q[2] = 1.2;
  EXPECT_GT(singularity_measures(chain, q).sigma_min, 1e-3);
}

TEST(RobotModel, BadFilesGiveFileAndLine) {
  EXPECT_THROW(RobotModel::from_urdf_string("<robot><link name='a'/>", "x.urdf"), InputError);
  try {
    RobotModel::from_urdf_string("<?xml version='1.0'?>\n<html><body/></html>", "page.html");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "page.html");
    EXPECT_EQ(e.line(), 2);
  }
  auto model = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  try {
    model.chain("no_such_link");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "tip");
  }
}

TEST(SelfCollision, HomeIsFreeAndFoldedArmCollides) {
  auto model = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  auto chain = model.chain("panda_link8");
  SelfCollisionChecker checker(model, chain);
  EXPECT_GT(checker.checked_pair_count(), 5u);
  Eigen::VectorXd home(7);
  home << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  EXPECT_FALSE(checker.in_collision(home));
  EXPECT_GT(checker.min_distance(home), 0.0);
  // Consistency of FCL's boolean and distance queries on random configurations.
  Rng rng(21);
  int colliding = 0;
  for (int t = 0; t < 300; ++t) {
    Eigen::VectorXd q = random_q(chain, rng);
    bool c = checker.in_collision(q);
    colliding += c;
    if (!c) {
      EXPECT_GT(checker.min_distance(q), 0.0);
    }
  }
  EXPECT_GT(colliding, 5);  // random configurations do fold the arm onto itself
  EXPECT_LT(colliding, 250);
}
