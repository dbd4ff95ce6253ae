// Simulated depth camera and ray casting against analytic scenes.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <tuple>

#include "metrobot/core/error.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/raycast.hpp"

using namespace metrobot;
using namespace metrobot::scan;

namespace {

// Square plane z = d (base frame), normal -z, 2 triangles.
TriMesh plane_at(double d, double half = 5.0) {
  TriMesh m;
  m.vertices_m = {{-half, -half, d}, {half, -half, d}, {half, half, d}, {-half, half, d}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};
  return m;
}

DepthCameraModel small_camera(bool noise) {
  DepthCameraModel c = DepthCameraModel::d435();
  c.intrinsics = intrinsics_from_hfov(160, 120, 87.0 * M_PI / 180.0, 0.05, 3.0);
  c.noise = noise;
  return c;
}

}  // namespace

TEST(Raycast, HitsMatchAnalyticSphereAndClosestPointIsExact) {
  const double R = 0.05;
  MeshBvh bvh(make_sphere(R, 5));
  double sag = 0;  // largest depth of a facet below the sphere (at its centroid)
  for (const auto& t : bvh.mesh().triangles)
    sag = std::max(
        sag,
        R - ((bvh.mesh().vertices_m[t[0]] + bvh.mesh().vertices_m[t[1]] + bvh.mesh().vertices_m[t[2]]) / 3).norm());
  EXPECT_LT(sag, 2e-5);
  Rng rng(3);
  std::normal_distribution<double> g;
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 o = Vec3(g(rng), g(rng), g(rng)).normalized() * 0.3;
    const Vec3 target = Vec3(g(rng), g(rng), g(rng)) * 0.02;
    const Vec3 d = (target - o).normalized();
    const RayHit h = bvh.intersect(o, d);
    // Analytic: |o + t d| = R.
    const double b = o.dot(d), c = o.squaredNorm() - R * R, disc = b * b - c;
    if (disc > 1e-6 * R * R) {
      ASSERT_TRUE(h.hit);
      const double t = -b - std::sqrt(disc);
      // Facets lie inside the sphere by at most the sagitta: the hit is on the
      // sphere within that, and never before the analytic entry.
      EXPECT_NEAR((o + h.t * d).norm(), R - 0.5 * sag, 0.5 * sag + 1e-12) << i;
      EXPECT_GE(h.t, t - 1e-12) << i;
      ++hits;
    }
  }
  EXPECT_GT(hits, 1000);
  for (int i = 0; i < 500; ++i) {
    const Vec3 p = Vec3(g(rng), g(rng), g(rng)) * 0.05;
    const ClosestPoint c = bvh.closest_point(p);
    // Brute force over every triangle.
    double best = 1e9;
    const auto& m = bvh.mesh();
    for (const auto& t : m.triangles)
      best = std::min(
          best, (closest_point_on_triangle(p, m.vertices_m[t[0]], m.vertices_m[t[1]], m.vertices_m[t[2]]) - p).norm());
    EXPECT_NEAR(c.distance_m, best, 1e-12);
    EXPECT_NEAR(c.distance_m, std::abs(p.norm() - R), sag + 1e-12);
  }
}

TEST(Raycast, FrameOf848x480On100kTrianglesRendersAndTimeIsReported) {
  // Timing is printed, not asserted (loaded CI machines).
  const TriMesh sphere = make_sphere(0.05, 6);  // 81920 triangles
  TriMesh scene = sphere;
  const TriMesh box = make_box(Vec3(0.3, 0.3, 0.01));
  const int base = static_cast<int>(scene.vertices_m.size());
  for (const auto& v : box.vertices_m) scene.vertices_m.push_back(v + Vec3(0, 0, -0.06));
  for (const auto& t : box.triangles) scene.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  const TriMesh extra = make_sphere(0.01, 5);  // 20480 triangles
  const int b2 = static_cast<int>(scene.vertices_m.size());
  for (const auto& v : extra.vertices_m) scene.vertices_m.push_back(v + Vec3(0.08, 0.0, 0.0));
  for (const auto& t : extra.triangles) scene.triangles.push_back({t[0] + b2, t[1] + b2, t[2] + b2});
  ASSERT_GT(scene.triangles.size(), 100000u);
  const auto t0 = std::chrono::steady_clock::now();
  MeshBvh bvh(scene);
  const auto t1 = std::chrono::steady_clock::now();
  DepthCameraModel cam = DepthCameraModel::d435();
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(0, 0, 0.25);
  T.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // looking down -z
  Rng rng(1);
  const DepthFrame f = render(cam, bvh, T, rng);
  const auto t2 = std::chrono::steady_clock::now();
  const size_t valid = std::count_if(f.depth_m.begin(), f.depth_m.end(), [](float z) { return z > 0; });
  std::printf("[ timing ] BVH build %zu triangles (depth %d): %.1f ms; 848x480 render: %.1f ms, %zu returns\n",
              scene.triangles.size(), bvh.depth(), 1e3 * std::chrono::duration<double>(t1 - t0).count(),
              1e3 * std::chrono::duration<double>(t2 - t1).count(), valid);
  EXPECT_GT(valid, 100000u);
  // Centre pixel: the sphere top at z = 0.05, 0.20 m below the camera.
  const float zc = f.depth_m[static_cast<size_t>(240) * 848 + 424];
  EXPECT_NEAR(zc, 0.20, 5 * cam.sigma_z(0.2) + 1e-5);
}

TEST(DepthCamera, PresetsFollowTheDatasheet) {
  const auto a = DepthCameraModel::d435();
  EXPECT_EQ(a.intrinsics.width, 848);
  EXPECT_EQ(a.intrinsics.height, 480);
  EXPECT_NEAR(2 * std::atan(0.5 * 848 / a.intrinsics.fx) * 180 / M_PI, 87.0, 1e-9);
  EXPECT_NEAR(a.intrinsics.fx, 446.8, 0.1);
  EXPECT_DOUBLE_EQ(a.baseline_m, 0.05);
  // sigma_Z = Z^2 s / (f B): at 0.2 m, 0.04 * 0.08 / (446.8 * 0.05) = 0.1432 mm.
  EXPECT_NEAR(a.sigma_z(0.2), 0.04 * 0.08 / (a.intrinsics.fx * 0.05), 1e-15);
  EXPECT_NEAR(a.sigma_z(0.2), 1.432e-4, 1e-6);
  const auto b = DepthCameraModel::d405();
  EXPECT_EQ(b.intrinsics.width, 1280);
  EXPECT_EQ(b.intrinsics.height, 720);
  EXPECT_DOUBLE_EQ(b.baseline_m, 0.018);
  EXPECT_GE(b.intrinsics.min_range_m, 0.07);
  EXPECT_LE(b.intrinsics.min_range_m, 0.10);
  EXPECT_THROW(DepthCameraModel::preset("kinect"), InputError);
  DepthCameraModel bad = a;
  bad.baseline_m = 0;
  EXPECT_THROW(bad.validate(), InputError);
}

namespace {
/// Valid returns of a frame, their mean and standard deviation.
std::tuple<size_t, double, double> depth_stats(const DepthFrame& f) {
  double s = 0, s2 = 0;
  size_t n = 0;
  for (float z : f.depth_m)
    if (z > 0) {
      s += z;
      s2 += double(z) * z;
      ++n;
    }
  const double mean = s / double(n);
  return {n, mean, std::sqrt(s2 / double(n) - mean * mean)};
}
}  // namespace

TEST(DepthCamera, PlaneAtKnownDistanceHasExactMeanAndStereoNoiseStd) {
  const double d = 0.30;
  MeshBvh bvh(plane_at(d));
  DepthCameraModel cam = DepthCameraModel::d435();
  Rng rng(42);
  const DepthFrame f = render(cam, bvh, Iso3::Identity(), rng);
  // Ideal: every pixel at exactly d.
  DepthCameraModel ideal = cam;
  ideal.noise = false;
  Rng r0(1);
  const DepthFrame f0 = render(ideal, bvh, Iso3::Identity(), r0);
  for (float z : f0.depth_m) ASSERT_NEAR(z, d, 1e-7);
  const auto [n, mean, sd] = depth_stats(f);
  const double sigma = cam.sigma_z(d);  // 0.09 * 0.08 / (446.8 * 0.05) = 0.322 mm
  std::printf("plane at %.3f m: %zu returns, mean %.7f m, std %.4f mm, sigma_Z %.4f mm (ratio %.4f)\n", d, n, mean,
              1e3 * sd, 1e3 * sigma, sd / sigma);
  // Grazing angle at the image corner: atan(sqrt(424^2 + 240^2)/446.8) = 47.5 deg < 75: no dropout.
  EXPECT_EQ(n, f.depth_m.size());
  EXPECT_NEAR(mean, d, 4 * sigma / std::sqrt(double(n)));
  EXPECT_NEAR(sd / sigma, 1.0, 0.02);
}

// The close-range D405 (1280 x 720, baseline 18 mm, 7-50 cm): the same
// stereo law at 0.12 m, and nothing inside its minimum range.
TEST(DepthCamera, D405PlaneFollowsItsStereoNoiseAndMinimumRange) {
  DepthCameraModel cam = DepthCameraModel::d405();
  EXPECT_EQ(cam.intrinsics.width, 1280);
  EXPECT_EQ(cam.intrinsics.height, 720);
  const double d = 0.12;
  MeshBvh bvh(plane_at(d));
  Rng rng(5);
  const DepthFrame f = render(cam, bvh, Iso3::Identity(), rng);
  const auto [n, mean, sd] = depth_stats(f);
  const double sigma = d * d * cam.subpixel_px / (cam.intrinsics.fx * cam.baseline_m);  // the formula, not the method
  std::printf("D405 plane at %.3f m: %zu returns, mean %.7f m, std %.4f mm, sigma_Z %.4f mm\n", d, n, mean, 1e3 * sd,
              1e3 * sigma);
  EXPECT_EQ(n, f.depth_m.size());
  EXPECT_NEAR(mean, d, 4 * sigma / std::sqrt(double(n)));
  EXPECT_NEAR(sd / sigma, 1.0, 0.02);
  // Inside the minimum range (0.05 m < 0.07 m): no returns at all.
  MeshBvh near(plane_at(0.05));
  Rng rng2(6);
  const DepthFrame fn = render(cam, near, Iso3::Identity(), rng2);
  size_t valid = 0;
  for (float z : fn.depth_m) valid += z > 0;
  EXPECT_EQ(valid, 0u);
}

TEST(DepthCamera, SphereDepthMatchesAnalyticIntersectionAndSilhouette) {
  const double R = 0.04, D = 0.15;  // sphere centre on the optical axis at D
  MeshBvh bvh(transformed(make_sphere(R, 6), Iso3(Eigen::Translation3d(0, 0, D))));
  DepthCameraModel cam = small_camera(false);
  const auto& K = cam.intrinsics;
  Rng rng(7);
  const DepthFrame f = render(cam, bvh, Iso3::Identity(), rng);
  double max_err = 0;
  int inside = 0, agree = 0, total = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Vec3 r((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);  // t = depth
      const Vec3 c(0, 0, D);
      const double a = r.squaredNorm(), b = -2 * r.dot(c), cc = c.squaredNorm() - R * R;
      const double disc = b * b - 4 * a * cc;
      const float z = f.depth_m[size_t(v) * K.width + u];
      ++total;
      const bool analytic_hit = disc > 0;
      if (analytic_hit == (z > 0)) ++agree;
      if (disc > 0.02 * b * b) {  // away from the silhouette, where facets cut the limb
        const double t = (-b - std::sqrt(disc)) / (2 * a);
        ASSERT_GT(z, 0);
        max_err = std::max(max_err, std::abs(z - t));
        ++inside;
      }
    }
  std::printf("sphere R = %.3f m at %.3f m: %d interior pixels, max depth error %.2e m; silhouette agreement %d/%d\n",
              R, D, inside, max_err, agree, total);
  EXPECT_GT(inside, 1000);
  EXPECT_LT(max_err, 1e-5);
  EXPECT_GE(agree, total - 40);  // only pixels straddling the limb may differ
  // Silhouette radius: the limb's angular radius is asin(R / D).
  int row = static_cast<int>(K.cy + 0.5);
  int width = 0;
  for (int u = 0; u < K.width; ++u) width += f.depth_m[size_t(row) * K.width + u] > 0;
  const double expected = 2 * K.fx * std::tan(std::asin(R / D));
  EXPECT_NEAR(width, expected, 2.0);
}

TEST(DepthCamera, GrazingIncidenceDropoutRisesWithAngle) {
  // A plane tilted about the camera's y axis: the incidence angle grows along image rows.
  DepthCameraModel cam = small_camera(true);
  double prev = -1;
  std::vector<double> rate;
  for (double tilt_deg : {30.0, 70.0, 80.0, 85.0}) {
    const double a = tilt_deg * M_PI / 180;
    Iso3 T_cam_plane = Iso3::Identity();
    T_cam_plane.translation() = Vec3(0, 0, 0.3);
    T_cam_plane.linear() = Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix();
    MeshBvh bvh(transformed(plane_at(0.0, 2.0), T_cam_plane));
    // Only the central 9x9 pixels (incidence ~ tilt there).
    int hits = 0, valid = 0;
    for (int s = 0; s < 20; ++s) {
      Rng rng(100 + s);
      const DepthFrame f = render(cam, bvh, Iso3::Identity(), rng, 1);
      for (int v = 56; v < 65; ++v)
        for (int u = 76; u < 85; ++u) {
          ++hits;
          valid += f.depth_m[size_t(v) * cam.intrinsics.width + u] > 0;
        }
    }
    const double drop = 1.0 - double(valid) / hits;
    rate.push_back(drop);
    std::printf("incidence %.0f deg: dropout %.3f\n", tilt_deg, drop);
    EXPECT_GE(drop, prev);
    prev = drop;
  }
  EXPECT_EQ(rate[0], 0.0);
  EXPECT_EQ(rate[1], 0.0);
  EXPECT_NEAR(rate[2], 1.0 / 3.0, 0.12);  // (80 - 75) / 15, with a ~1 deg spread across the patch
  EXPECT_NEAR(rate[3], 2.0 / 3.0, 0.12);
}

TEST(DepthCamera, BoxInFrontOccludesAndEdgesFly) {
  // Background plane at 0.5 m, a box whose front face is at 0.3 m covers the centre.
  TriMesh back = plane_at(0.5);
  TriMesh box = transformed(make_box(Vec3(0.1, 0.1, 0.1)), Iso3(Eigen::Translation3d(0, 0, 0.35)));
  MeshBvh bvh(std::vector<TriMesh>{back, box});
  DepthCameraModel ideal = small_camera(false);
  Rng rng(5);
  const DepthFrame f = render(ideal, bvh, Iso3::Identity(), rng);
  const auto& K = ideal.intrinsics;
  int front = 0, backn = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const double z = f.depth_m[size_t(v) * K.width + u];
      // Lateral position of the pixel's ray at the box front (z = 0.3); the camera
      // sits inside the box's x/y range, so the box sides are never visible.
      const double m = 0.3 * std::max(std::abs((u - K.cx) / K.fx), std::abs((v - K.cy) / K.fy));
      if (m < 0.0495) {
        EXPECT_NEAR(z, 0.3, 1e-6);
        ++front;
      } else if (m > 0.0505) {
        EXPECT_NEAR(z, 0.5, 1e-6);
        ++backn;
      }
    }
  EXPECT_GT(front, 700);
  EXPECT_GT(backn, 5000);
  // With noise: flying pixels appear only along the box outline, with depths between the two sides.
  DepthCameraModel cam = small_camera(true);
  cam.subpixel_px = 0;  // isolate the flying pixels
  Rng r2(9);
  const DepthFrame g = render(cam, bvh, Iso3::Identity(), r2);
  int flying = 0;
  for (size_t i = 0; i < g.depth_m.size(); ++i) {
    const double z = g.depth_m[i], z0 = f.depth_m[i];
    if (z > 0 && std::abs(z - z0) > 1e-6) {
      ++flying;
      EXPECT_GT(z, 0.3 - 1e-6);
      EXPECT_LT(z, 0.5 + 1e-6);
    }
  }
  std::printf("occlusion: %d front pixels, %d background; %d flying pixels along the edges\n", front, backn, flying);
  EXPECT_GT(flying, 20);
  EXPECT_LT(flying, 600);
}

TEST(DepthCamera, SameSeedSameFrameAndBackProjectionInvertsProjection) {
  MeshBvh bvh(transformed(make_sphere(0.05, 5), Iso3(Eigen::Translation3d(0.01, -0.02, 0.3))));
  DepthCameraModel cam = small_camera(true);
  Rng a(11), b(11);
  const DepthFrame fa = render(cam, bvh, Iso3::Identity(), a, 2);
  const DepthFrame fb = render(cam, bvh, Iso3::Identity(), b, 1);
  EXPECT_EQ(fa.depth_m, fb.depth_m);
  DepthCameraModel ideal = small_camera(false);
  Rng c(1);
  const DepthFrame f = render(ideal, bvh, Iso3::Identity(), c);
  const Cloud cloud = back_project(f);
  ASSERT_GT(cloud.points_m.size(), 100u);
  for (const auto& p : cloud.points_m)
    EXPECT_NEAR((p - Vec3(0.01, -0.02, 0.3)).norm(), 0.05, 1.5e-5);  // facet sagitta (s = 5) ~1.2e-5
}
