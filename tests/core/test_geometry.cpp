#include <gtest/gtest.h>

#include "metrobot/core/geometry.hpp"

using namespace metrobot;

TEST(Geometry, RpyRoundTrip) {
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    Mat3 R = random_rotation(rng);
    Vec3 rpy = matrix_to_rpy(R);
    EXPECT_LT((rpy_to_matrix(rpy) - R).norm(), 1e-12);
  }
  // URDF convention: fixed-axis roll, pitch, yaw = Rz * Ry * Rx.
  Mat3 R = rpy_to_matrix(Vec3(M_PI / 2, 0, 0));
  EXPECT_LT((R * Vec3::UnitZ() - Vec3(0, -1, 0)).norm(), 1e-15);
}

TEST(Geometry, RigidFitRecoversKnownTransform) {
  Rng rng(5);
  Iso3 T = Iso3::Identity();
  T.linear() = random_rotation(rng);
  T.translation() = Vec3(1.2, -0.7, 0.3);
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 10; ++i) {
    Vec3 p = random_normal3(rng, 0.3);
    src.push_back(p);
    dst.push_back(T * p);
  }
  Iso3 F;
  ASSERT_TRUE(fit_rigid(src, dst, F));
  EXPECT_LT((F.matrix() - T.matrix()).norm(), 1e-12);
  // Colinear points cannot define a rotation.
  std::vector<Vec3> line = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  EXPECT_FALSE(fit_rigid(line, line, F));
}

TEST(Geometry, LogExpInverse) {
  Rng rng(9);
  for (int i = 0; i < 50; ++i) {
    Vec3 w = random_normal3(rng, 1.0);
    if (w.norm() > 3.0) continue;
    EXPECT_LT((rotation_log(rotation_exp(w)) - w).norm(), 1e-10);
  }
}
