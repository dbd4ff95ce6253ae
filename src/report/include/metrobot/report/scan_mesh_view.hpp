#pragma once
// A light picture of a large triangle mesh: vertex clustering on a grid (no
// holes, ~10k facets for a fused 10 cm bunny at 2.5 mm) for mesh_view().
#include <vector>

#include "metrobot/core/mesh.hpp"
#include "metrobot/report/surface.hpp"

namespace metrobot::report {

/// The mesh decimated by vertex clustering: vertices in the same cube of
/// edge `cell_m` (cubes centred on multiples of cell_m) merge into their
/// mean, a cluster's value is the mean of its vertices' `vertex_values`, and
/// each remaining facet shows the mean of its corners' clusters; facets
/// collapsed by the merge are dropped. The facets are wound outwards (their
/// normals point away from the mean of the cluster centres on the whole), as
/// mesh_view() culls back faces. `vertex_values` has one value per vertex.
std::vector<Facet> clustered_facets(const TriMesh& mesh, const std::vector<double>& vertex_values, double cell_m);

}  // namespace metrobot::report
