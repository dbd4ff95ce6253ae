// Conformal offset meshes against analytic distance functions.
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {

/// Closed box [-h, h] as 12 outward triangles.
TriMesh box_mesh(const Vec3& h) {
  TriMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices_m.emplace_back((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

/// Exact distance from x to the solid box [-h, h] (outside points).
double box_distance(const Vec3& x, const Vec3& h) {
  const Vec3 q = (x.cwiseAbs() - h).cwiseMax(0.0);
  return q.norm();
}

}  // namespace

TEST(OffsetMesh, SphereOffsetIsTheConcentricSphere) {
  GeodesicSphereOptions so;
  so.diameter_m = 0.2;
  so.target_edge_m = 0.01;
  so.center_m = Vec3(0.1, -0.2, 0.3);
  const TriMesh object = geodesic_sphere(so);
  OffsetMeshOptions o;
  o.distance_m = 0.05;
  o.target_edge_m = 0.02;
  const auto r = offset_mesh(object, o);
  // The flat-faceted object sits inside its sphere by at most the sagitta.
  double sag = 0;
  for (const auto& t : object.triangles) {
    const Vec3 g = (object.vertices_m[t[0]] + object.vertices_m[t[1]] + object.vertices_m[t[2]]) / 3.0;
    sag = std::max(sag, 0.1 - (g - so.center_m).norm());
  }
  for (const auto& v : r.mesh.vertices_m) {
    const double rad = (v - so.center_m).norm();
    EXPECT_NEAR(rad, 0.15, sag + 1e-6);
  }
  EXPECT_LT(r.max_level_error_m, 1e-6);
  EXPECT_NEAR(r.edges.mean_m, 0.02, 0.004);
  EXPECT_GT(r.min_angle_deg, 40.0);
  check_mesh(r.mesh, "offset");  // watertight, no duplicates
}

TEST(OffsetMesh, BoxOffsetVerticesAreAtTheDistanceFromTheBox) {
  const Vec3 h(0.15, 0.08, 0.05);
  const TriMesh object = box_mesh(h);
  OffsetMeshOptions o;
  o.distance_m = 0.04;
  o.target_edge_m = 0.02;
  const auto r = offset_mesh(object, o);
  double worst = 0;
  for (const auto& v : r.mesh.vertices_m) worst = std::max(worst, std::abs(box_distance(v, h) - 0.04));
  EXPECT_LT(worst, 2e-6);  // independent truth: the analytic box distance
  // Rounded corners are meshed with sane elements and a near-target edge.
  EXPECT_GT(r.min_angle_deg, 15.0);
  EXPECT_NEAR(r.edges.mean_m, 0.02, 0.006);
  // Outward P0 normals face away from the box.
  for (const auto& p : measurement_points(r.mesh, ElementKind::P0)) EXPECT_LT(p.inward_normal.dot(p.position_m), 0);
  check_mesh(r.mesh, "offset");
}

TEST(OffsetMesh, BadInputIsReported) {
  OffsetMeshOptions o;
  EXPECT_THROW(offset_mesh(TriMesh{}, o), InputError);
  o.distance_m = -1;
  EXPECT_THROW(o.validate(), InputError);
  o.distance_m = 0.05;
  o.target_edge_m = std::nan("");
  EXPECT_THROW(o.validate(), InputError);
  // A thin C-shaped object whose offset is not star-shaped about its centre
  // at a small distance: reported, not meshed into folds.
  TriMesh c;
  auto add_box = [&](const Vec3& lo, const Vec3& hi) {
    TriMesh b = box_mesh((hi - lo) / 2);
    const int base = static_cast<int>(c.vertices_m.size());
    for (auto v : b.vertices_m) c.vertices_m.push_back(v + (hi + lo) / 2);
    for (auto t : b.triangles) c.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  };
  add_box(Vec3(-0.3, -0.3, -0.02), Vec3(0.3, -0.28, 0.02));
  add_box(Vec3(-0.3, 0.28, -0.02), Vec3(0.3, 0.3, 0.02));
  add_box(Vec3(0.28, -0.3, -0.02), Vec3(0.3, 0.3, 0.02));
  OffsetMeshOptions ok;
  ok.distance_m = 0.01;
  ok.target_edge_m = 0.03;
  EXPECT_THROW(offset_mesh(c, ok), InputError);
}

// Close-range measurement on a conformal (non-spherical) mesh: the P0 points
// that measurement_points() gives are the BEM's curved-element collocation
// points, and the combined-layer BEM predicts the field outside from them.
TEST(OffsetMesh, P0PointsOfAConformalMeshFeedTheBemDirectly) {
  const Vec3 h(0.12, 0.06, 0.05);
  OffsetMeshOptions o;
  o.distance_m = 0.04;
  o.target_edge_m = 0.03;
  const auto off = offset_mesh(box_mesh(h), o);
  const auto pts = measurement_points(off.mesh, ElementKind::P0);
  BemProblemOptions bo;
  const BemProblem prob = bem_problem(off.mesh, bo, "offset");
  ASSERT_EQ(prob.geometry, BemGeometry::Curved);
  std::vector<Vec3> x;
  for (const auto& p : pts) x.push_back(p.position_m);
  const auto idx = match_collocation_points(prob, x, 1e-9);
  for (size_t i = 0; i < idx.size(); ++i) ASSERT_EQ(idx[i], pts[i].element);
  // A monopole inside the box region and a point dipole: analytic field.
  std::vector<Source> src(2);
  src[0].position_m = Vec3(0.05, 0.01, -0.01);
  src[1].kind = SourceKind::PointDipole;
  src[1].position_m = Vec3(-0.04, 0.0, 0.01);
  src[1].axis = Vec3(0.3, 1, 0.2).normalized();
  src[1].amplitude = 0.02;
  const double f = 800;
  std::vector<cd> p(prob.collocation_m.size());
  for (size_t i = 0; i < pts.size(); ++i) p[pts[i].element] = pressure(src, x[i], f, Medium{});
  BemSolveOptions so;
  so.progress = false;
  const BemSolution sol = bem_solve(prob, p, f, so);
  std::vector<Vec3> circle;
  std::vector<cd> ref;
  for (int i = 0; i < 60; ++i) {
    const double a = 2 * M_PI * i / 60;
    circle.emplace_back(0.4 * std::cos(a), 0.4 * std::sin(a), 0.05);
    ref.push_back(pressure(src, circle.back(), f, Medium{}));
  }
  const double err = relative_l2_error(bem_predict(prob, sol, circle, so), ref);
  EXPECT_LT(err, 1e-2) << "relative L2 error " << err;
  std::printf("conformal box offset, %zu P0 points, 800 Hz: BEM-CL relative error %.3e\n", pts.size(), err);
}
