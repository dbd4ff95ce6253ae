#pragma once
// A closed surface (marching cubes of the turntable scan: edges of a few
// millimetres, ~1e5 triangles) brought to an acoustic resolution (edges of
// about a centimetre, what a boundary element model needs) while staying
// closed, consistently oriented and on the scanned surface.
//
// Method (the collapse and flip steps of isotropic remeshing, Botsch &
// Kobbelt 2004, with Garland & Heckbert's 1997 quadrics guarding the shape):
//  1. Edge collapses, shortest edge first, of every edge shorter than
//     collapse_factor * target_edge_m, to the endpoint or the midpoint with the smallest
//     quadric error. A collapse is refused when it would change the topology
//     (the link condition: the two vertices share exactly the two opposite
//     vertices, each of valence > 3), create an edge longer than
//     max_edge_factor * target_edge_m, turn a remaining triangle's normal by
//     more than max_normal_change_rad, make a triangle of quality below
//     min_quality (or below the worst it replaces, when that is worse), or move the surface by more than max_error_m
//     (RMS distance to the planes of the original faces the vertex stands for). Open3D's quadric decimation has none of
//     these guards: on flat faces it makes non-manifold, self-intersecting meshes.
//  2. Edge flips towards valence 6 between nearly coplanar triangles.
//  3. Tangential relaxation of the vertices off sharp features, each moved
//     back onto the input surface (closest point), then flips again.
// The result keeps the orientation of the input (no triangle is re-wound).
// Units m; the frame is the input's.
#include <string>

#include "metrobot/core/mesh.hpp"

namespace metrobot::pipelines {

struct DecimateOptions {
  double target_edge_m = 0.01;         ///< the acoustic resolution: mean edge aimed at
  double collapse_factor = 1.0;        ///< edges shorter than this times target_edge_m are collapsed
  double max_edge_factor = 4.0 / 3.0;  ///< no collapse or flip makes an edge longer than this times target_edge_m
  double max_error_m = 4e-4;
  double max_normal_change_rad = 0.6;
  double min_quality = 0.15;        ///< 4 sqrt(3) area / (sum of squared edges): 1 equilateral, 0 degenerate
  double feature_angle_rad = 0.45;  ///< a vertex whose face normals differ by more is not relaxed
  int relax_iterations = 3;
  void validate() const;  ///< InputError naming the field
};

struct DecimationResult {
  TriMesh mesh;
  int collapses = 0, flips = 0;
  double mean_edge_m = 0, max_edge_m = 0;
  double min_quality = 0;  ///< worst triangle (see DecimateOptions::min_quality)
  double time_s = 0;
};

/// The closed, consistently oriented `mesh` at the resolution of `options`.
/// InputError naming `source` when the mesh is not closed and oriented.
DecimationResult decimate_closed_surface(const TriMesh& mesh, const DecimateOptions& options,
                                         const std::string& source = "mesh");

}  // namespace metrobot::pipelines
