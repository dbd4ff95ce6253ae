// Closed surface of an object on a support from depth frames: an L-shaped
// prism (a concave corner the flood must not fill, a bottom no camera sees)
// on a support plate, rendered by the module's ray caster with the D405
// noise model, against the prism's own mesh.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/closed_surface.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/raycast.hpp"

using namespace metrobot;
using namespace metrobot::scan;

namespace {

/// L-shaped prism of height h standing on z = z0: the polygon
/// (0,0) (a,0) (a,b) (c,b) (c,d) (0,d), offset by `at`, outward triangles.
TriMesh l_prism(const Vec3& at, double a, double b, double c, double d, double h) {
  const double px[6] = {0, a, a, c, c, 0}, py[6] = {0, 0, b, b, d, d};
  TriMesh m;
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < 6; ++i) m.vertices_m.push_back(at + Vec3(px[i], py[i], z * h));
  // Caps: a fan from the concave corner (c, b) = vertex 3.
  const int fan[4][2] = {{4, 5}, {5, 0}, {0, 1}, {1, 2}};
  for (const auto& f : fan) {
    m.triangles.push_back({3, f[1], f[0]});          // bottom, facing -z
    m.triangles.push_back({9, 6 + f[0], 6 + f[1]});  // top, facing +z
  }
  for (int i = 0; i < 6; ++i) {  // counter-clockwise polygon: outward sides
    const int j = (i + 1) % 6;
    m.triangles.push_back({i, j, 6 + j});
    m.triangles.push_back({i, 6 + j, 6 + i});
  }
  return m;
}

Iso3 look_at(const Vec3& p, const Vec3& target) {
  const Vec3 z = (target - p).normalized();
  return look_frame(p, z, any_orthogonal(z));
}

struct Scene {
  TriMesh object;
  MeshBvh scene;
  Vec3 centre;
  double plane_z = 0.30;
};

Scene make_scene() {
  Scene s;
  s.object = l_prism(Vec3(0.40, -0.05, s.plane_z), 0.12, 0.05, 0.06, 0.10, 0.08);
  s.centre = Vec3(0.46, 0.0, s.plane_z + 0.04);
  TriMesh plate = transformed(make_box(Vec3(0.4, 0.4, 0.01)), Iso3(Eigen::Translation3d(0.46, 0.0, s.plane_z - 0.005)));
  s.scene = MeshBvh(std::vector<TriMesh>{s.object, plate});
  return s;
}

/// Views on rings about the object (elevations in degrees, azimuth step),
/// skipping azimuths in [skip_from, skip_to) (degrees).
void render_views(const Scene& s, std::vector<DepthFrame>& frames, std::vector<Iso3>& poses, double skip_from = 0,
                  double skip_to = 0) {
  DepthCameraModel cam = DepthCameraModel::d405();
  cam.intrinsics = intrinsics_from_hfov(320, 180, 87.0 * M_PI / 180.0, 0.07, 0.5);
  Rng rng(11);
  for (double el : {15.0, 45.0, 75.0})
    for (double az = 0; az < 360; az += 30) {
      if (az >= skip_from && az < skip_to) continue;
      const double e = el * M_PI / 180, a = az * M_PI / 180, r = 0.25;
      const Vec3 p = s.centre + r * Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      poses.push_back(look_at(p, s.centre));
      frames.push_back(render(cam, s.scene, poses.back(), rng));
    }
}

ClosedSurfaceOptions options_for(const Scene& s) {
  ClosedSurfaceOptions o;
  o.support_point_m = Vec3(0, 0, s.plane_z);
  o.region_center_m = s.centre;
  o.region_radius_m = 0.11;
  o.region_height_m = 0.14;
  return o;
}

/// Mean distance from `points` to `mesh`.
double mean_distance(const std::vector<Vec3>& points, const MeshBvh& mesh) {
  double sum = 0;
  for (const Vec3& p : points) sum += mesh.closest_point(p).distance_m;
  return sum / double(points.size());
}

}  // namespace

// 36 views: the surface is closed and outward, its volume within 3 % of the
// prism's 7.2e-4 m^3 (the notch stays empty: filled, the volume would be
// 9.6e-4), and the two-way mean distance (Chamfer) is below 1 mm.
TEST(ClosedSurface, LPrismOnAPlateIsClosedAndWithinAMillimetre) {
  const Scene s = make_scene();
  std::vector<DepthFrame> frames;
  std::vector<Iso3> poses;
  render_views(s, frames, poses);
  const ClosedSurfaceResult r = closed_surface(frames, poses, options_for(s));
  EXPECT_EQ(r.frames_integrated, 36);
  ASSERT_TRUE(is_closed_oriented(r.mesh));
  const double truth_volume = enclosed_volume(s.object);
  EXPECT_NEAR(truth_volume, 0.12 * 0.10 * 0.08 - 0.06 * 0.05 * 0.08, 1e-9);
  EXPECT_NEAR(r.volume_m3 / truth_volume, 1.0, 0.03);
  EXPECT_GT(r.voxels_inside_unobserved, 0);  // the interior nobody sees
  const MeshBvh truth(s.object), recon(r.mesh);
  Rng rng(2);
  const SurfaceSamples samples = sample_surface(s.object, 20000, rng);
  const double accuracy = mean_distance(r.mesh.vertices_m, truth);
  const double completeness = mean_distance(samples.points_m, recon);
  EXPECT_LT(0.5 * (accuracy + completeness), 1e-3) << accuracy << " " << completeness;
  std::printf("closed surface: %zu triangles, volume ratio %.4f, accuracy %.3f mm, completeness %.3f mm, %.1f s\n",
              r.mesh.triangles.size(), r.volume_m3 / truth_volume, 1e3 * accuracy, 1e3 * completeness, r.time_s);
  // The bottom is the support plane.
  EXPECT_NEAR(mesh_min(r.mesh).z(), s.plane_z, 2e-3);
}

// A 90-degree sector of low and mid views missing: the side it leaves
// unseen is still closed (filled by what the other views bound).
TEST(ClosedSurface, AnUnseenSideIsStillClosed) {
  const Scene s = make_scene();
  std::vector<DepthFrame> frames;
  std::vector<Iso3> poses;
  render_views(s, frames, poses, 180, 270);
  const ClosedSurfaceResult r = closed_surface(frames, poses, options_for(s));
  EXPECT_TRUE(is_closed_oriented(r.mesh));
  EXPECT_NEAR(r.volume_m3 / enclosed_volume(s.object), 1.0, 0.15);
}

TEST(ClosedSurface, ARegionSmallerThanTheObjectIsRefused) {
  const Scene s = make_scene();
  std::vector<DepthFrame> frames;
  std::vector<Iso3> poses;
  render_views(s, frames, poses);
  ClosedSurfaceOptions o = options_for(s);
  o.region_radius_m = 0.04;
  try {
    closed_surface(frames, poses, o, "scan");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("region_radius_m"), std::string::npos) << e.what();
  }
  o = options_for(s);
  o.voxel_m = -1;
  EXPECT_THROW(closed_surface(frames, poses, o), InputError);
}
