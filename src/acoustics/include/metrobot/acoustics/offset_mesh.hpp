#pragma once
// Conformal measurement meshes: a closed surface at a given distance from an
// object's surface mesh (for close-range measurements around a scanned
// object).
//
// The offset surface is the level set {x : dist(x, object) = d} of the
// unsigned distance to the object's triangles. It is meshed by shrink-wrap:
// a geodesic sphere about the object's centre with the requested edge length
// is projected radially onto the outermost crossing of the level set (the
// outer envelope, so cavities and handles narrower than 2d are bridged, as a
// probe could not enter them anyway), then relaxed tangentially
// (Laplacian smoothing) and re-projected onto the level set along the
// distance gradient, a few times, so that elements keep a near-uniform size
// where the surface bends. The result has the topology of a sphere; it is
// valid when the offset surface is star-shaped about the centre, which is
// checked (every triangle faces outwards, every vertex within tolerance of
// the level set) and reported otherwise.
//
// Units: metres; frame: the object's (normally the robot base frame).
#include <string>

#include "metrobot/acoustics/mesh.hpp"

namespace metrobot::acoustics {

struct OffsetMeshOptions {
  double distance_m = 0.05;       ///< stand-off d from the object's surface
  double target_edge_m = 0.02;    ///< mean edge length of the result
  int smoothing_iterations = 10;  ///< relax + re-project rounds
  double tolerance_m = 1e-6;      ///< |dist - d| allowed at every vertex after projection
  /// InputError naming distance_m / target_edge_m / smoothing_iterations / tolerance_m.
  void validate() const;
};

struct OffsetMeshResult {
  TriMesh mesh;
  Vec3 center_m = Vec3::Zero();  ///< projection centre (object bounding-box centre)
  double max_level_error_m = 0;  ///< max |dist(v) - d| over the vertices
  double min_angle_deg = 0;      ///< smallest triangle angle (element quality)
  EdgeStats edges;
};

/// Distance (m) from x to the closest point of the mesh's triangles.
double distance_to_mesh(const TriMesh& mesh, const Vec3& x_m, Vec3* closest_m = nullptr);

/// Offset surface of `object` (any triangle mesh, need not be watertight).
/// InputError (naming `source`) when the object is empty or degenerate or the
/// offset surface is not star-shaped about the centre at this resolution.
OffsetMeshResult offset_mesh(const TriMesh& object, const OffsetMeshOptions& options,
                             const std::string& source = "object mesh");

}  // namespace metrobot::acoustics
