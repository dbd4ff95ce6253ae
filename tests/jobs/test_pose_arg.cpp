// Issue 10.10: --reference-pose meant x,y,z,r,p,y in one command and
// x,y,z,qx,qy,qz,qw in another. One parser serves every pose flag: 6 numbers
// are roll-pitch-yaw, 7 a quaternion (scalar last), and both say the same pose.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "metrobot/core/error.hpp"
#include "metrobot/jobs/common.hpp"

using namespace metrobot;

TEST(PoseArg, SixAndSevenNumbersGiveTheSamePose) {
  const double r = 0.3, p = -0.2, y = 1.1;
  const Eigen::Quaterniond q = Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX());  // URDF fixed-axis rpy
  const Iso3 a = jobs::parse_pose_arg("0.1,-0.2,0.3,0.3,-0.2,1.1", "--pose");
  const Iso3 b = jobs::parse_pose_arg("0.1,-0.2,0.3," + std::to_string(q.x()) + "," + std::to_string(q.y()) + "," +
                                          std::to_string(q.z()) + "," + std::to_string(q.w()),
                                      "--pose");
  EXPECT_LT((a.translation() - Vec3(0.1, -0.2, 0.3)).norm(), 1e-15);
  EXPECT_LT((a.linear() - q.toRotationMatrix()).norm(), 1e-12);
  EXPECT_LT((a.linear() - b.linear()).norm(), 1e-5);  // std::to_string keeps 6 decimals
}

TEST(PoseArg, BadPosesNameTheFlag) {
  for (const char* bad : {"1,2,3", "1,2,3,4,5", "0,0,0,0,0,0,0,0", "0,0,nan,0,0,0", "0,0,0,inf,0,0", "0,0,0,1,0,0,1",
                          "a,b,c,d,e,f", "0,0,0,0,0,", "1,0,0,0,0,0,0"}) {
    try {
      (void)jobs::parse_pose_arg(bad, "--reference-pose");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--reference-pose") << bad;
    }
  }
  // A quaternion written scalar first (w = 1 first, then x,y,z = 0 and a trailing 0 norm) is caught by its norm.
  try {
    (void)jobs::parse_pose_arg("0,0,0,1,0,0,1", "--tcp");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("qx,qy,qz,qw"), std::string::npos) << e.what();
  }
}
