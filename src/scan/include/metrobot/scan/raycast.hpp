#pragma once
// Bounding-volume hierarchy over a triangle mesh: closest ray hit
// (Moller & Trumbore 1997, "Fast, minimum storage ray-triangle intersection")
// and exact closest point on the surface (Ericson, "Real-Time Collision
// Detection", 2005, section 5.1.5). Built once (binned surface-area heuristic,
// Wald 2007), then queried read-only, so one MeshBvh can serve several threads.
// Ours because Debian's Open3D 0.16 RaycastingScene returns no hits.
// Units: metres; all coordinates in the frame of the mesh given.
#include <cstdint>
#include <limits>
#include <vector>

#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

struct RayHit {
  bool hit = false;
  double t = std::numeric_limits<double>::infinity();  ///< ray parameter: point = origin + t * direction
  int triangle = -1;
  double u = 0, v = 0;  ///< barycentric coordinates of the hit (weights of vertices 1 and 2)
};

struct ClosestPoint {
  double distance_m = std::numeric_limits<double>::infinity();
  Vec3 point = Vec3::Zero();
  int triangle = -1;
};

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
                   double t_max = std::numeric_limits<double>::infinity()) const;
  /// Any hit with t in (t_min, t_max) (early exit).
  bool occluded(const Vec3& origin, const Vec3& direction, double t_min, double t_max) const;
  /// Exact closest point on the surface; only searches within `max_distance_m`.
  ClosestPoint closest_point(const Vec3& p, double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// Unit geometric normal of a triangle (right-hand rule on its vertex order; zero if degenerate).
  Vec3 triangle_normal(int t) const;
  double triangle_area(int t) const;
  const TriMesh& mesh() const { return mesh_; }
  bool empty() const { return mesh_.triangles.empty(); }
  int depth() const { return depth_; }

 private:
  struct Node {
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    int left_or_first = 0;  ///< interior: index of the left child (right = left + 1); leaf: first primitive
    int count = 0;          ///< leaf: number of primitives; 0 for an interior node
  };
  void build();
  TriMesh mesh_;
  std::vector<Node> nodes_;
  std::vector<int> prims_;  ///< triangle indices, leaves refer to ranges
  int depth_ = 0;
};

/// Exact closest point on triangle (a, b, c) to p.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace metrobot::scan
