#pragma once
// Ray casting and closest-point queries against a triangle mesh for the
// simulated depth camera and for evaluation against a reference. A thin
// wrapper over the core bounding-volume hierarchy (metrobot/core/triangle_bvh.hpp:
// Moller-Trumbore rays, Ericson closest points, binned-SAH build) that also
// keeps the mesh it was built from. Queried read-only, so one MeshBvh can serve
// several threads. Ours because Debian's Open3D 0.16 RaycastingScene returns no hits.
// Units: metres; all coordinates in the frame of the mesh given.
#include <limits>
#include <vector>

#include "metrobot/core/triangle_bvh.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

/// Closest ray hit: hit, t (point = origin + t * direction), triangle, barycentrics u, v.
using RayHit = TriangleBvh::RayHit;
/// Closest surface point: distance_m, point, triangle (-1 if none within the radius).
using ClosestPoint = TriangleBvh::ClosestPoint;

class MeshBvh {
 public:
  MeshBvh() = default;
  /// Builds over a copy of the mesh. Degenerate (zero-area) triangles are kept
  /// but never hit.
  explicit MeshBvh(TriMesh mesh);
  /// Concatenation of several meshes (all in the same frame).
  explicit MeshBvh(const std::vector<TriMesh>& meshes);

  /// Closest hit with t in (t_min, t_max). `direction` need not be unit.
  RayHit intersect(const Vec3& origin, const Vec3& direction, double t_min = 0,
                   double t_max = std::numeric_limits<double>::infinity()) const {
    return bvh_.intersect(origin, direction, t_min, t_max);
  }
  /// Any hit with t in (t_min, t_max) (early exit).
  bool occluded(const Vec3& origin, const Vec3& direction, double t_min, double t_max) const {
    return bvh_.occluded(origin, direction, t_min, t_max);
  }
  /// Exact closest point on the surface; only searches within `max_distance_m`.
  ClosestPoint closest_point(const Vec3& p, double max_distance_m = std::numeric_limits<double>::infinity()) const {
    return bvh_.closest_point(p, max_distance_m);
  }

  /// Unit geometric normal of a triangle (right-hand rule on its vertex order; zero if degenerate).
  Vec3 triangle_normal(int t) const { return bvh_.triangle_normal(t); }
  double triangle_area(int t) const { return bvh_.triangle_area(t); }
  const TriMesh& mesh() const { return mesh_; }
  const TriangleBvh& bvh() const { return bvh_; }
  bool empty() const { return mesh_.triangles.empty(); }
  int depth() const { return bvh_.depth(); }

 private:
  TriMesh mesh_;
  TriangleBvh bvh_;
};

/// Exact closest point on triangle (a, b, c) to p (the core routine).
using metrobot::closest_point_on_triangle;

}  // namespace metrobot::scan
