// Fusion: TSDF of a sphere seen from a ring of noisy depth frames; PLY output; object pose.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/registration.hpp"

using namespace metrobot;
using namespace metrobot::scan;

namespace {

Iso3 look_at(const Vec3& p, const Vec3& target) {
  const Vec3 z = (target - p).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-9) x = Vec3::UnitX();
  return look_frame(p, z, x.normalized());
}

/// Analytic depth frame of a sphere (centre c, radius r, base frame) with
/// Gaussian depth noise sigma (independent of this module's ray caster).
DepthFrame sphere_frame(const Vec3& c, double r, const Iso3& T_base_camera, double sigma, Rng& rng) {
  DepthFrame f;
  f.intrinsics.width = 320;
  f.intrinsics.height = 240;
  f.intrinsics.fx = f.intrinsics.fy = 300;
  f.intrinsics.cx = 159.5;
  f.intrinsics.cy = 119.5;
  f.depth_m.assign(size_t(320 * 240), 0.0f);
  std::normal_distribution<double> N(0.0, sigma);
  const Vec3 c_cam = T_base_camera.inverse() * c;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const Vec3 d = Vec3((u - 159.5) / 300.0, (v - 119.5) / 300.0, 1.0).normalized();
      const double b = d.dot(c_cam), disc = b * b - (c_cam.squaredNorm() - r * r);
      if (disc <= 0) continue;
      const double t = b - std::sqrt(disc);
      const Vec3 hit = t * d;
      const Vec3 n = (hit - c_cam).normalized();
      if (n.dot(-d) < 0.26) continue;  // grazing: no return beyond 75 deg
      f.depth_m[size_t(v) * 320 + u] = float(hit.z() + N(rng));
    }
  return f;
}

}  // namespace

// Sphere r = 30 mm at 0.2 m, 0.15 mm depth noise per frame (a D435 at 0.2 m),
// 12 views on two rings. The TSDF vertices' radial error is a weighted average
// of the frames' noise: its mean (bias) is within 0.05 mm (half a tenth of the
// 0.5 mm voxel) and its RMS below the single-frame noise.
TEST(Fusion, TsdfOfSphereHasVerticesAtRadius) {
  Rng rng(3);
  const Vec3 c(0.4, 0.1, 0.2);
  const double r = 0.03, sigma = 1.5e-4;
  std::vector<DepthFrame> frames;
  std::vector<Iso3> poses;
  for (double lat : {M_PI / 4, M_PI / 8})
    for (int k = 0; k < 6; ++k) {
      const double az = 2 * M_PI * k / 6 + lat;
      const Vec3 p = c + 0.2 * Vec3(std::cos(lat) * std::cos(az), std::cos(lat) * std::sin(az), std::sin(lat));
      poses.push_back(look_at(p, c));
      frames.push_back(sphere_frame(c, r, poses.back(), sigma, rng));
    }
  FusionOptions o;
  FusionResult res;
  fuse_tsdf(frames, poses, o, &res);
  ASSERT_GT(res.mesh.vertices_m.size(), 10000u);
  ASSERT_EQ(res.mesh_normals.size(), res.mesh.vertices_m.size());
  double sum = 0, sum2 = 0, worst = 0, outward = 0;
  for (size_t i = 0; i < res.mesh.vertices_m.size(); ++i) {
    const Vec3 d = res.mesh.vertices_m[i] - c;
    const double e = d.norm() - r;
    sum += e;
    sum2 += e * e;
    worst = std::max(worst, std::abs(e));
    outward += res.mesh_normals[i].dot(d.normalized());
  }
  const double nv = double(res.mesh.vertices_m.size());
  const double bias = sum / nv, rms = std::sqrt(sum2 / nv);
  std::printf(
      "TSDF sphere: %zu vertices, %zu triangles, radial error mean %.4f mm, RMS %.4f mm, max %.4f mm, "
      "%.2f s\n",
      res.mesh.vertices_m.size(), res.mesh.triangles.size(), bias * 1e3, rms * 1e3, worst * 1e3, res.time_s);
  EXPECT_LT(std::abs(bias), 5e-5);
  EXPECT_LT(rms, sigma);
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(outward / nv, 0.95);  // normals point out of the object (towards the cameras)

  // The fused cloud of the same frames lies on the sphere within the noise.
  std::vector<Cloud> clouds;
  for (const auto& f : frames) clouds.push_back(back_project(f));
  const Cloud fused = fuse_clouds(clouds, poses, o);
  ASSERT_GT(fused.points_m.size(), 5000u);
  double s2 = 0;
  for (const Vec3& p : fused.points_m) s2 += std::pow((p - c).norm() - r, 2);
  EXPECT_LT(std::sqrt(s2 / double(fused.points_m.size())), 1.5 * sigma);

  // Object pose without a reference: the centroid of a cap seen from above
  // lies inside the sphere, on the vertical through the centre.
  const ObjectPose pa = object_pose_principal_axes(fused);
  EXPECT_LT((pa.centroid_m - c).head<2>().norm(), 2e-3);
  EXPECT_NEAR(pa.T_base_object.linear().determinant(), 1.0, 1e-9);
}

TEST(Fusion, EmptyInputIsAnInputError) {
  DepthFrame f;
  f.intrinsics.width = 4;
  f.intrinsics.height = 2;
  f.intrinsics.fx = f.intrinsics.fy = 2;
  f.depth_m.assign(8, 0.0f);
  EXPECT_THROW(fuse_tsdf({f}, {Iso3::Identity()}, FusionOptions{}), InputError);
  // Frames without poses: the calling code's mistake, not the user's input (issue 11.7).
  EXPECT_THROW(fuse_tsdf({f}, {}, FusionOptions{}), UsageError);
  FusionOptions bad;
  bad.truncation_m = bad.voxel_m;
  EXPECT_THROW(bad.validate(), InputError);
}

TEST(Fusion, DepthEdgesAreDropped) {
  DepthFrame f;
  f.intrinsics.width = 6;
  f.intrinsics.height = 1;
  f.depth_m = {0.2f, 0.2f, 0.2f, 0.3f, 0.3f, 0.3f};
  long dropped = 0;
  const DepthFrame g = drop_depth_edges(f, FusionOptions{}, &dropped);
  EXPECT_EQ(dropped, 2);
  EXPECT_EQ(g.depth_m[2], 0.0f);
  EXPECT_EQ(g.depth_m[3], 0.0f);
  EXPECT_EQ(g.depth_m[0], 0.2f);
}

TEST(Fusion, PlyHeaderAndSize) {
  TriMesh m;
  m.vertices_m = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  m.triangles = {{0, 1, 2}};
  const std::string ply = mesh_to_ply(m);
  const size_t end = ply.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_NE(ply.find("element vertex 3"), std::string::npos);
  EXPECT_NE(ply.find("element face 1"), std::string::npos);
  EXPECT_EQ(ply.size() - (end + 11), size_t(3 * 24 + 13));
  double x1 = 0;
  std::memcpy(&x1, ply.data() + end + 11 + 24, 8);
  EXPECT_EQ(x1, 1.0);
}

// The reference model registered onto a reconstruction gives the object pose.
TEST(Fusion, ObjectPoseFromReference) {
  Rng rng(5);
  // A box-like object (three faces of different size) sampled in the object frame.
  TriMesh box;
  const double a = 0.04, b = 0.025, h = 0.015;
  box.vertices_m = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a, b, 0), Vec3(0, b, 0),
                    Vec3(0, 0, h), Vec3(a, 0, h), Vec3(a, b, h), Vec3(0, b, h)};
  box.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                   {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  Iso3 T_true = Iso3::Identity();
  T_true.linear() = rotation_exp(Vec3(0.01, -0.02, 0.3));
  T_true.translation() = Vec3(0.5, -0.1, 0.05);
  Cloud rec = transform_cloud(sample_surface_points(box, 40000, rng), T_true);
  for (auto& p : rec.points_m) p += random_normal3(rng, 1e-4);
  const Cloud ref = sample_surface_points(box, 20000, rng);
  Iso3 init = T_true;
  init.translation() += Vec3(0.002, -0.001, 0.001);
  init.linear() = init.linear() * rotation_exp(Vec3(0, 0, 0.01));
  const ObjectPose p = object_pose_from_reference(ref, rec, init, 0.003);
  EXPECT_EQ(p.method, "reference-icp");
  EXPECT_LT((p.T_base_object.translation() - T_true.translation()).norm(), 5e-5);
  EXPECT_LT(rotation_angle(p.T_base_object.linear(), T_true.linear()), 1e-3);
}
