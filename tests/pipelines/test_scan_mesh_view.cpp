// The report's mesh decimation (report/scan_mesh_view.hpp).
#include <gtest/gtest.h>

#include "metrobot/report/scan_mesh_view.hpp"

using namespace metrobot;

TEST(ClusteredFacets, MergesVerticesOfACellDropsCollapsedFacetsAndWindsOutwards) {
  // A tetrahedron wound inwards (normals towards its centre), plus a sliver
  // triangle whose corners fall in one 1 cm cell.
  TriMesh m;
  m.vertices_m = {Vec3(0, 0, 0),   Vec3(0.1, 0, 0),         Vec3(0, 0.1, 0),
                  Vec3(0, 0, 0.1), Vec3(0.1001, 0.0001, 0), Vec3(0.1, 0.0002, 0.0001)};
  m.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}, {1, 4, 5}};
  const std::vector<double> values = {0, 3, 6, 9, 1, 2};
  const auto facets = report::clustered_facets(m, values, 0.01);
  ASSERT_EQ(facets.size(), 4u);  // the sliver collapsed
  // Vertex 1 merged with 4 and 5: its cluster is their mean, valued (3+1+2)/3 = 2.
  EXPECT_NEAR(facets[0].value, (0 + 2 + 6) / 3.0, 1e-12);
  EXPECT_NEAR(facets[0].corners[0][0], 0, 1e-12);
  // Inward winding was flipped: corner order 0, 2, 1 (seen from outside, counter-clockwise).
  EXPECT_NEAR(facets[0].corners[1][1], 0.1, 1e-12);
  EXPECT_NEAR(facets[0].corners[2][0], (0.1 + 0.1001 + 0.1) / 3, 1e-12);
  for (const auto& f : facets) {
    const Vec3 a(f.corners[0][0], f.corners[0][1], f.corners[0][2]),
        b(f.corners[1][0], f.corners[1][1], f.corners[1][2]), c(f.corners[2][0], f.corners[2][1], f.corners[2][2]);
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3 - Vec3(0.025, 0.025, 0.025)), 0);  // outwards
  }
}
