#pragma once
// Bounding-volume hierarchy over a triangle mesh: closest ray hit
// (Moller & Trumbore 1997, "Fast, minimum storage ray-triangle intersection")
// and exact closest point on the surface (Ericson, "Real-Time Collision
// Detection", 2005, section 5.1.5). Built once (binned surface-area heuristic,
// Wald 2007), then queried read-only, so one TriangleBvh can serve several
// threads. Shared by scan (depth-camera ray casting, ICP against a reference)
// and acoustics (conformal offset meshes).
//
// The BVH keeps its own copy of the triangles' corners in leaf order (no
// reference to the arrays it was built from), so it can be copied and moved
// freely and the caller's mesh may go away after construction.
// Units: metres; all coordinates in the frame of the vertices given.
//
// Implementation in src/core/triangle_bvh.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "metrobot/core/error.hpp"
#include "metrobot/core/geometry.hpp"

namespace metrobot {

/// Exact closest point on triangle (a, b, c) to p (Ericson 5.1.5). A degenerate
/// (zero-area) triangle is handled: the result is then a point of its hull.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

class TriangleBvh {
 public:
  using Triangle = std::array<int, 3>;

  struct RayHit {
    bool hit = false;
    double t = std::numeric_limits<double>::infinity();  ///< ray parameter: point = origin + t * direction
    int triangle = -1;                                   ///< index into the triangles given to the constructor
    double u = 0, v = 0;  ///< barycentric coordinates of the hit (weights of vertices 1 and 2)
  };

  struct ClosestPoint {
    double distance_m = std::numeric_limits<double>::infinity();  ///< +inf when nothing within the search radius
    Vec3 point = Vec3::Zero();
    int triangle = -1;  ///< -1 when nothing within the search radius
  };

  TriangleBvh() = default;
  /// Builds over the triangles (0-based indices into `vertices`); neither array
  /// is retained. Degenerate (zero-area) triangles are kept but never hit by rays.
  /// An index out of range is a broken invariant (MB_DEMAND).
  TriangleBvh(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles);

  /// Closest hit with t in (t_min, t_max). `direction` need not be unit.
  RayHit intersect(const Vec3& origin, const Vec3& direction, double t_min = 0,
                   double t_max = std::numeric_limits<double>::infinity()) const;
  /// Any hit with t in (t_min, t_max) (early exit).
  bool occluded(const Vec3& origin, const Vec3& direction, double t_min, double t_max) const;
  /// Exact closest point on the surface; only searches within `max_distance_m`.
  ClosestPoint closest_point(const Vec3& p, double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// Unit geometric normal of triangle t (right-hand rule on its vertex order; zero if degenerate).
  const Vec3& triangle_normal(int t) const { return normal_[t]; }
  double triangle_area(int t) const { return area_[t]; }
  int size() const { return static_cast<int>(tris_.size()); }
  bool empty() const { return tris_.empty(); }
  /// Number of levels (1 for a single leaf, 0 when empty).
  int depth() const { return depth_; }

 private:
  struct Node {
    Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
    int left_or_first = 0;  ///< interior: index of the left child (right = left + 1); leaf: first entry of tris_
    int count = 0;          ///< leaf: number of triangles; 0 for an interior node
  };
  /// A triangle's corners, stored contiguously in leaf order (no indirection when traversing).
  struct Tri {
    Vec3 a, b, c;
    double edge_scale;  ///< |b - a| |c - a|, for the relative parallel-ray threshold
    int index;          ///< index in the constructor's triangle list
  };
  static constexpr int kLeafSize = 4;
  static constexpr int kBins = 16;
  static constexpr int kLocalStack = 128;

  std::vector<Node> nodes_;
  std::vector<Tri> tris_;
  std::vector<Vec3> normal_;  ///< by original triangle index
  std::vector<double> area_;  ///< by original triangle index
  int depth_ = 0;
};

}  // namespace metrobot
