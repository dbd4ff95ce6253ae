// Core triangle BVH: closest points and ray hits against analytic truth and
// against brute force over all triangles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/triangle_bvh.hpp"

using namespace metrobot;

namespace {

using Tris = std::vector<std::array<int, 3>>;

// Axis-aligned cube [-h, h]^3, 12 triangles, outward normals.
void make_cube(double h, std::vector<Vec3>& V, Tris& F) {
  V.clear();
  for (int i = 0; i < 8; ++i) V.emplace_back(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
  F = {{0, 2, 3}, {0, 3, 1},   // z = -h
       {4, 5, 7}, {4, 7, 6},   // z = +h
       {0, 1, 5}, {0, 5, 4},   // y = -h
       {2, 6, 7}, {2, 7, 3},   // y = +h
       {0, 4, 6}, {0, 6, 2},   // x = -h
       {1, 3, 7}, {1, 7, 5}};  // x = +h
}

double cube_distance(const Vec3& p, double h) {
  const Vec3 q = p.cwiseAbs() - Vec3::Constant(h);
  if (q.maxCoeff() > 0) return q.cwiseMax(0.0).norm();
  return -q.maxCoeff();
}

// Random triangle soup in [-1, 1]^3 (edges up to ~0.4), independent vertices.
void make_soup(Rng& rng, int n, std::vector<Vec3>& V, Tris& F) {
  std::uniform_real_distribution<double> U(-1, 1), E(-0.2, 0.2);
  V.clear();
  F.clear();
  for (int i = 0; i < n; ++i) {
    const Vec3 c(U(rng), U(rng), U(rng));
    const int b = static_cast<int>(V.size());
    for (int k = 0; k < 3; ++k) V.push_back(c + Vec3(E(rng), E(rng), E(rng)));
    F.push_back({b, b + 1, b + 2});
  }
}

// Independent ray-triangle test (plane intersection, then barycentrics by
// sub-areas); `margin` = smallest barycentric coordinate (negative outside).
double ray_plane_hit(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c, double& margin) {
  const Vec3 n = (b - a).cross(c - a);
  const double den = n.dot(d);
  margin = -1;
  if (std::abs(den) < 1e-12 * n.norm() * d.norm()) return std::numeric_limits<double>::infinity();
  const double t = n.dot(a - o) / den;
  const Vec3 x = o + t * d;
  const double n2 = n.squaredNorm();
  const double wa = n.dot((b - x).cross(c - x)) / n2, wb = n.dot((c - x).cross(a - x)) / n2,
               wc = n.dot((a - x).cross(b - x)) / n2;
  margin = std::min({wa, wb, wc});
  return t;
}

}  // namespace

TEST(TriangleBvh, ClosestPointOnTriangleRegions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_EQ(closest_point_on_triangle(Vec3(-1, -1, 2), a, b, c), a);                                  // vertex region a
  EXPECT_EQ(closest_point_on_triangle(Vec3(3, -0.5, 1), a, b, c), b);                                 // vertex region b
  EXPECT_EQ(closest_point_on_triangle(Vec3(-0.2, 4, -1), a, b, c), c);                                // vertex region c
  EXPECT_LT((closest_point_on_triangle(Vec3(0.3, -2, 1), a, b, c) - Vec3(0.3, 0, 0)).norm(), 1e-15);  // edge ab
  EXPECT_LT((closest_point_on_triangle(Vec3(-2, 0.6, 1), a, b, c) - Vec3(0, 0.6, 0)).norm(), 1e-15);  // edge ac
  EXPECT_LT((closest_point_on_triangle(Vec3(1, 1, 3), a, b, c) - Vec3(0.5, 0.5, 0)).norm(), 1e-15);   // edge bc
  EXPECT_LT((closest_point_on_triangle(Vec3(0.2, 0.3, -5), a, b, c) - Vec3(0.2, 0.3, 0)).norm(), 1e-15);  // face
  // Degenerate (colinear) triangle: a point of the segment, finite.
  const Vec3 q = closest_point_on_triangle(Vec3(0.5, 1, 0), a, b, Vec3(2, 0, 0));
  EXPECT_TRUE(q.allFinite());
  EXPECT_NEAR(q.y(), 0.0, 1e-15);
  EXPECT_NEAR((q - Vec3(0.5, 1, 0)).norm(), 1.0, 1e-12);
}

TEST(TriangleBvh, ClosestPointOnCubeMatchesAnalyticDistance) {
  std::vector<Vec3> V;
  Tris F;
  const double h = 0.5;
  make_cube(h, V, F);
  const TriangleBvh bvh(V, F);
  EXPECT_EQ(bvh.size(), 12);
  Rng rng(11);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p = i % 2 ? Vec3(U(rng), U(rng), U(rng)) : Vec3(U(rng), U(rng), U(rng)) * 0.25;  // half inside
    const auto c = bvh.closest_point(p);
    ASSERT_GE(c.triangle, 0);
    ASSERT_LT(c.triangle, 12);
    EXPECT_NEAR(c.distance_m, cube_distance(p, h), 1e-14) << p.transpose();
    EXPECT_NEAR((c.point - p).norm(), c.distance_m, 1e-14);
    EXPECT_NEAR(c.point.cwiseAbs().maxCoeff(), h, 1e-15);  // on the surface
    const auto& f = F[c.triangle];                         // the point lies on the triangle reported
    EXPECT_LT((closest_point_on_triangle(c.point, V[f[0]], V[f[1]], V[f[2]]) - c.point).norm(), 1e-15);
  }
  // Search radius: nothing within 0.1 of a point 1 m off the face.
  const auto far = bvh.closest_point(Vec3(1.5, 0, 0), 0.1);
  EXPECT_EQ(far.triangle, -1);
  EXPECT_TRUE(std::isinf(far.distance_m));
  const auto near = bvh.closest_point(Vec3(1.5, 0, 0), 1.0 + 1e-12);
  EXPECT_GE(near.triangle, 0);
  EXPECT_NEAR(near.distance_m, 1.0, 1e-15);
  // Normals and areas.
  for (int t = 0; t < 12; ++t) {
    const Vec3 centroid = (V[F[t][0]] + V[F[t][1]] + V[F[t][2]]) / 3.0;
    EXPECT_NEAR(bvh.triangle_normal(t).norm(), 1.0, 1e-15);
    EXPECT_GT(bvh.triangle_normal(t).dot(centroid), 0);  // outward
    EXPECT_NEAR(bvh.triangle_area(t), 0.5, 1e-15);
  }
}

TEST(TriangleBvh, RayHitsPlaneAtKnownDistance) {
  const double d = 0.7, half = 5;
  const std::vector<Vec3> V{{-half, -half, d}, {half, -half, d}, {half, half, d}, {-half, half, d}};
  const Tris F{{0, 1, 2}, {0, 2, 3}};
  const TriangleBvh bvh(V, F);
  EXPECT_EQ(bvh.triangle_normal(0), Vec3(0, 0, 1));
  EXPECT_DOUBLE_EQ(bvh.triangle_area(0) + bvh.triangle_area(1), 4 * half * half);
  Rng rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 o(U(rng), U(rng), U(rng) * 0.2);
    const Vec3 dir(U(rng), U(rng), 0.3 + std::abs(U(rng)));  // not unit, upwards
    const double t_true = (d - o.z()) / dir.z();
    const Vec3 x = o + t_true * dir;
    const auto h = bvh.intersect(o, dir);
    if (std::abs(x.x()) < half - 1e-9 && std::abs(x.y()) < half - 1e-9) {
      ASSERT_TRUE(h.hit);
      EXPECT_NEAR(h.t, t_true, 1e-13 * (1 + t_true));
      const auto& f = F[h.triangle];
      const Vec3 xb = V[f[0]] + h.u * (V[f[1]] - V[f[0]]) + h.v * (V[f[2]] - V[f[0]]);
      EXPECT_LT((xb - x).norm(), 1e-12);
      EXPECT_TRUE(bvh.occluded(o, dir, 0, t_true * 1.01));
      EXPECT_FALSE(bvh.occluded(o, dir, 0, t_true * 0.99));
      EXPECT_FALSE(bvh.intersect(o, dir, 0, t_true * 0.99).hit);
    } else if (std::abs(x.x()) > half + 1e-9 || std::abs(x.y()) > half + 1e-9) {
      EXPECT_FALSE(h.hit);
    }
    EXPECT_FALSE(bvh.intersect(o, -dir).hit);  // away from the plane
  }
  // Ray parallel to the plane: no hit.
  EXPECT_FALSE(bvh.intersect(Vec3(0, 0, d), Vec3(1, 0, 0)).hit);
}

TEST(TriangleBvh, MatchesBruteForceOnRandomSoup) {
  Rng rng(7);
  std::vector<Vec3> V;
  Tris F;
  make_soup(rng, 3000, V, F);
  const TriangleBvh bvh(V, F);
  EXPECT_GT(bvh.depth(), 5);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  int checked_hits = 0;
  for (int i = 0; i < 500; ++i) {
    // Closest point: the minimum over all triangles of the same exact routine.
    const Vec3 p(U(rng), U(rng), U(rng));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& f : F) best = std::min(best, (closest_point_on_triangle(p, V[f[0]], V[f[1]], V[f[2]]) - p).norm());
    const auto c = bvh.closest_point(p);
    EXPECT_NEAR(c.distance_m, best, 1e-15);
    const auto& fc = F[c.triangle];
    EXPECT_NEAR((closest_point_on_triangle(p, V[fc[0]], V[fc[1]], V[fc[2]]) - p).norm(), c.distance_m, 1e-15);
    // Ray: nearest hit by an independent test over all triangles.
    const Vec3 dir = Vec3(U(rng), U(rng), U(rng)).normalized() * (0.5 + std::abs(U(rng)));
    double t_b = std::numeric_limits<double>::infinity(), margin_b = -1;
    double closest_ambiguous = std::numeric_limits<double>::infinity();
    for (const auto& f : F) {
      double margin;
      const double t = ray_plane_hit(p, dir, V[f[0]], V[f[1]], V[f[2]], margin);
      if (!(t > 0)) continue;
      if (std::abs(margin) < 1e-9) closest_ambiguous = std::min(closest_ambiguous, t);
      if (margin > 0 && t < t_b) {
        t_b = t;
        margin_b = margin;
      }
    }
    if (closest_ambiguous <= t_b) continue;  // grazes an edge before (or at) the nearest clear hit
    const auto h = bvh.intersect(p, dir);
    if (std::isinf(t_b)) {
      EXPECT_FALSE(h.hit);
      EXPECT_FALSE(bvh.occluded(p, dir, 0, std::numeric_limits<double>::infinity()));
      continue;
    }
    ASSERT_TRUE(h.hit);
    EXPECT_GT(margin_b, 0);
    EXPECT_NEAR(h.t, t_b, 1e-10 * (1 + t_b));
    EXPECT_TRUE(bvh.occluded(p, dir, 0, t_b * (1 + 1e-6)));
    EXPECT_FALSE(bvh.occluded(p, dir, 0, t_b * (1 - 1e-6)));
    // t_min skips the first hit.
    const auto h2 = bvh.intersect(p, dir, h.t * (1 + 1e-9));
    if (h2.hit) {
      EXPECT_GT(h2.t, h.t);
    }
    ++checked_hits;
  }
  EXPECT_GT(checked_hits, 50);
}

TEST(TriangleBvh, OwnsItsDataAndHandlesEmptyAndDeepTrees) {
  // Empty.
  const TriangleBvh none;
  EXPECT_TRUE(none.empty());
  EXPECT_FALSE(none.intersect(Vec3::Zero(), Vec3::UnitX()).hit);
  EXPECT_FALSE(none.occluded(Vec3::Zero(), Vec3::UnitX(), 0, 1));
  EXPECT_EQ(none.closest_point(Vec3::Zero()).triangle, -1);
  const TriangleBvh none2(std::vector<Vec3>{}, Tris{});
  EXPECT_TRUE(none2.empty());
  EXPECT_EQ(none2.closest_point(Vec3::Zero()).triangle, -1);

  // The BVH does not refer to the arrays it was built from; copies are independent.
  TriangleBvh copy;
  {
    std::vector<Vec3> V;
    Tris F;
    make_cube(0.5, V, F);
    const TriangleBvh local(V, F);
    copy = local;
    V.assign(V.size(), Vec3::Constant(99));
  }
  EXPECT_NEAR(copy.closest_point(Vec3(2, 0, 0)).distance_m, 1.5, 1e-15);
  EXPECT_NEAR(copy.intersect(Vec3(0, 0, 0), Vec3(0, 0, 1)).t, 0.5, 1e-15);
  const TriangleBvh moved = std::move(copy);
  EXPECT_NEAR(moved.closest_point(Vec3(0, -3, 0)).distance_m, 2.5, 1e-15);

  // Geometrically growing triangles: SAH peels a few off per level, so the tree
  // is deeper than the traversal's on-stack buffer; queries still exact.
  std::vector<Vec3> V;
  Tris F;
  for (int i = 0; i < 300; ++i) {
    const double s = std::ldexp(1.0, 2 * (i - 150));  // 4^(i - 150)
    const int b = static_cast<int>(V.size());
    V.push_back(s * Vec3(1, 0, 0));
    V.push_back(s * Vec3(1, 0.5, 0));
    V.push_back(s * Vec3(1, 0, 0.5));
    F.push_back({b, b + 1, b + 2});
  }
  const TriangleBvh deep(V, F);
  ASSERT_GT(deep.depth(), 130);
  for (int i = 0; i < 300; i += 7) {
    const double s = std::ldexp(1.0, 2 * (i - 150));
    const Vec3 p = s * Vec3(1, 0.1, 0.1);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& f : F) best = std::min(best, (closest_point_on_triangle(p, V[f[0]], V[f[1]], V[f[2]]) - p).norm());
    EXPECT_EQ(deep.closest_point(p).distance_m, best);
    // A ray along +x at y = z = 0.1 s first meets triangle i (smaller ones do not reach it), at x = s.
    const auto h = deep.intersect(Vec3(0, 0.1 * s, 0.1 * s), Vec3(1, 0, 0));
    ASSERT_TRUE(h.hit);
    EXPECT_EQ(h.triangle, i);
    EXPECT_NEAR(h.t, s, 1e-12 * s);
  }
}
