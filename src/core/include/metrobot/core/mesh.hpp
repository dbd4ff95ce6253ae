#pragma once
// The triangle surface every module shares (scan objects and reconstructions,
// acoustic measurement meshes, planning cell and tool meshes). Units: metres;
// the frame is the one its owner states. Triangles hold 0-based vertex
// indices and are counter-clockwise seen from outside (outward normals) when
// the surface is closed. Files: core/mesh_io.hpp.
#include <array>
#include <optional>
#include <vector>

#include "metrobot/core/geometry.hpp"

namespace metrobot {

struct TriMesh {
  std::vector<Vec3> vertices_m;
  std::vector<std::array<int, 3>> triangles;
};

/// Component-wise minimum / maximum of the vertices (+inf / -inf when empty).
Vec3 mesh_min(const TriMesh& mesh);
Vec3 mesh_max(const TriMesh& mesh);

/// The vertices the triangles use, in the order the triangle corners first
/// use them, with vertices whose positions agree within `rel_tol` times the
/// bounding-box diagonal merged (quantised positions); triangles that
/// collapse onto an edge or a point are dropped. This is what an STL file
/// (one copy of a vertex per facet) needs to become a connected surface.
TriMesh welded(const TriMesh& mesh, double rel_tol = 1e-9);

/// True when every edge of `mesh` is shared by exactly two triangles with
/// opposite orientations (a closed, consistently oriented surface).
bool is_closed_oriented(const TriMesh& mesh);

/// Two triangles of `mesh` that cross each other (not sharing a vertex) and
/// the point where an edge of the first pierces the second; nullopt when
/// there are none. A surface intersects itself iff an edge of one of two
/// crossing triangles pierces the other (in general position), so every
/// edge is cast against a bounding-volume hierarchy: O(E log T).
struct SelfIntersection {
  int edge_triangle = -1, pierced_triangle = -1;
  Vec3 point_m = Vec3::Zero();
};
std::optional<SelfIntersection> find_self_intersection(const TriMesh& mesh);

/// Signed volume enclosed by a closed mesh (positive when oriented outwards).
double enclosed_volume(const TriMesh& mesh);

}  // namespace metrobot
