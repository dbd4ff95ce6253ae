// Geodesic spheres, mesh checks, measurement points and mesh files.
#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {
TriMesh sphere(double d, double h, Vec3 c = Vec3::Zero(), int* nu = nullptr) {
  GeodesicSphereOptions o;
  o.diameter_m = d;
  o.target_edge_m = h;
  o.center_m = c;
  return geodesic_sphere(o, nu);
}
}  // namespace

TEST(GeodesicSphere, CountsRadiiAndEdgeLength) {
  const Vec3 c(0.3, -0.2, 0.6);
  for (auto [d, h] : {std::pair{0.5, 0.05}, std::pair{0.5, 0.025}, std::pair{1.0, 0.3}, std::pair{0.2, 0.01}}) {
    int nu = 0;
    const TriMesh m = sphere(d, h, c, &nu);
    // Class-I geodesic polyhedron counts (Euler: V - E + F = 2).
    EXPECT_EQ(m.vertices_m.size(), static_cast<size_t>(10 * nu * nu + 2));
    EXPECT_EQ(m.triangles.size(), static_cast<size_t>(20 * nu * nu));
    const EdgeStats e = edge_statistics(m);
    EXPECT_EQ(e.count, 30 * nu * nu);
    EXPECT_NEAR(e.mean_m, h, 0.2 * h) << "D " << d << " h " << h;
    for (const auto& v : m.vertices_m) EXPECT_NEAR((v - c).norm(), d / 2, 1e-12);
    EXPECT_NO_THROW(check_mesh(m, "test"));
    // Outward winding: every triangle normal points away from the centre.
    for (const auto& t : m.triangles) {
      const Vec3 &a = m.vertices_m[t[0]], &b = m.vertices_m[t[1]], &q = m.vertices_m[t[2]];
      EXPECT_GT((b - a).cross(q - a).dot((a + b + q) / 3 - c), 0);
    }
  }
  int nu = 0;
  sphere(0.5, 0.05, Vec3::Zero(), &nu);
  EXPECT_EQ(nu, 6);  // 720 triangles, 362 vertices
}

TEST(GeodesicSphere, BadOptionsAreInputErrors) {
  EXPECT_THROW(sphere(-1, 0.05), InputError);
  EXPECT_THROW(sphere(0.5, 0), InputError);
  EXPECT_THROW(sphere(0.5, 1e-5), InputError);  // too fine
}

TEST(GeodesicSphere, MeasurementPointsOnSphereWithInwardProbe) {
  const Vec3 c(0.1, 0.2, 0.3);
  const double h = 0.05;
  const TriMesh m = sphere(0.5, h, c);
  for (auto kind : {ElementKind::P0, ElementKind::P1}) {
    const auto pts = measurement_points(m, kind);
    ASSERT_EQ(pts.size(), kind == ElementKind::P0 ? m.triangles.size() : m.vertices_m.size());
    std::set<int> seen;
    double step_sum = 0, step_max = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const auto& p = pts[i];
      seen.insert(p.element);
      EXPECT_NEAR((p.position_m - c).norm(), 0.25, 1e-12);
      EXPECT_NEAR(p.inward_normal.dot((c - p.position_m).normalized()), 1.0, 1e-12);
      EXPECT_NEAR((p.T_base_probe.linear().col(2) - p.inward_normal).norm(), 0, 1e-12);
      EXPECT_NEAR((p.T_base_probe.linear().transpose() * p.T_base_probe.linear() - Mat3::Identity()).norm(), 0, 1e-12);
      EXPECT_GT(p.T_base_probe.linear().determinant(), 0);
      EXPECT_NEAR((p.T_base_probe.translation() - p.position_m).norm(), 0, 0);
      if (kind == ElementKind::P0) {  // the centroid direction
        const auto& t = m.triangles[p.element];
        const Vec3 g = (m.vertices_m[t[0]] + m.vertices_m[t[1]] + m.vertices_m[t[2]]) / 3;
        EXPECT_NEAR(((g - c).normalized() - (p.position_m - c).normalized()).norm(), 0, 1e-12);
      }
      if (i) {
        const double s = (p.position_m - pts[i - 1].position_m).norm();
        step_sum += s;
        step_max = std::max(step_max, s);
      }
    }
    EXPECT_EQ(seen.size(), pts.size());  // a permutation
    // Serpentine bands: consecutive points are neighbours, no long jumps.
    EXPECT_LT(step_sum / (pts.size() - 1), 1.5 * h) << to_string(kind);
    EXPECT_LT(step_max, 4 * h) << to_string(kind);
    // Visiting starts at the pole near +z and ends near -z.
    EXPECT_GT(pts.front().position_m.z() - c.z(), 0.2);
    EXPECT_LT(pts.back().position_m.z() - c.z(), -0.2);
  }
}

TEST(MeshCheck, HoleAndDuplicateNodesAreInputErrors) {
  TriMesh m = sphere(0.5, 0.1);
  TriMesh hole = m;
  hole.triangles.pop_back();
  try {
    check_mesh(hole, "hole.msh");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "hole.msh");
    EXPECT_NE(std::string(e.what()).find("watertight"), std::string::npos) << e.what();
  }
  TriMesh dup = m;  // split one node into two coincident nodes
  dup.vertices_m.push_back(dup.vertices_m[dup.triangles[0][0]]);
  dup.triangles[0][0] = static_cast<int>(dup.vertices_m.size() - 1);
  try {
    check_mesh(dup, "dup.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate"), std::string::npos) << e.what();
  }
  TriMesh bad = m;
  bad.triangles[3][1] = 100000;
  EXPECT_THROW(check_mesh(bad, "bad"), InputError);
}

TEST(MeshIo, GmshAndPlyRoundTrip) {
  const TriMesh m = sphere(0.5, 0.08, Vec3(0.01, 0.02, -0.03));
  for (int fmt = 0; fmt < 2; ++fmt) {
    const std::string text = fmt == 0 ? format_gmsh(m) : format_ply(m);
    const TriMesh r = fmt == 0 ? parse_gmsh(text, "a.msh") : parse_ply(text, "a.ply");
    ASSERT_EQ(r.vertices_m.size(), m.vertices_m.size());
    ASSERT_EQ(r.triangles.size(), m.triangles.size());
    for (size_t i = 0; i < m.vertices_m.size(); ++i) EXPECT_EQ(r.vertices_m[i], m.vertices_m[i]);  // 17 digits
    for (size_t i = 0; i < m.triangles.size(); ++i) EXPECT_EQ(r.triangles[i], m.triangles[i]);
  }
  const std::string medit = format_medit(m);
  EXPECT_EQ(medit.rfind("MeshVersionFormatted 2\nDimension 3\nVertices\n", 0), 0u);
  EXPECT_NE(medit.find("Triangles\n" + std::to_string(m.triangles.size()) + "\n"), std::string::npos);
  EXPECT_EQ(medit.substr(medit.size() - 4), "End\n");
}

TEST(MeshIo, GmshWithOtherNodeIdsAndPointElements) {
  // A tetrahedron surface as Gmsh writes it: sparse node ids, a point element, physical names.
  const std::string text =
      "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 \"s\"\n$EndPhysicalNames\n$Nodes\n4\n"
      "10 0 0 0\n20 1 0 0\n30 0 1 0\n40 0 0 1\n$EndNodes\n$Elements\n5\n1 15 2 0 1 10\n"
      "2 2 2 1 1 10 30 20\n3 2 2 1 1 10 20 40\n4 2 2 1 1 20 30 40\n5 2 2 1 1 10 40 30\n$EndElements\n";
  const TriMesh m = parse_gmsh(text, "tet.msh");
  EXPECT_EQ(m.vertices_m.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 2, 1}));
}

TEST(MeshIo, ReaderErrorsNameFileAndLine) {
  const std::string good = format_gmsh(sphere(0.5, 0.2));
  // An unknown node id in an element line.
  std::string bad = good;
  const auto pos = bad.find("$Elements\n");
  const auto line_start = bad.find('\n', bad.find('\n', pos) + 1) + 1;  // first element line
  const auto line_end = bad.find('\n', line_start);
  bad.replace(line_start, line_end - line_start, "1 2 2 1 1 1 2 99999");
  int expected_line = 1;
  for (size_t i = 0; i < line_start; ++i) expected_line += bad[i] == '\n';
  try {
    parse_gmsh(bad, "s.msh");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.msh");
    EXPECT_EQ(e.line(), expected_line);
    EXPECT_NE(std::string(e.what()).find("99999"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_gmsh("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", "v4.msh"), InputError);
  EXPECT_THROW(parse_ply("ply\nformat binary_little_endian 1.0\nend_header\n", "b.ply"), InputError);
  EXPECT_THROW(parse_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float "
                         "z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\nnan 0 0\n",
                         "n.ply"),
               InputError);
  // A PLY with a hole fails the mesh check.
  TriMesh m = sphere(0.5, 0.2);
  m.triangles.erase(m.triangles.begin());
  EXPECT_THROW(parse_ply(format_ply(m), "hole.ply"), InputError);
}

TEST(MeshIo, NonSphereMeshUsesCurvedCentroidsWhenClosedAndFlatOnesWhenOpen) {
  // Stretched octahedron (vertices not on one sphere).
  TriMesh oct;
  oct.vertices_m = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 2}, {0, 0, -2}};
  for (int a : {0, 1})
    for (int b : {2, 3})
      for (int c : {4, 5}) {
        std::array<int, 3> t{a, b, c};
        const Vec3 &A = oct.vertices_m[a], &B = oct.vertices_m[b], &C = oct.vertices_m[c];
        if ((B - A).cross(C - A).dot(A + B + C) < 0) std::swap(t[1], t[2]);
        oct.triangles.push_back(t);
      }
  const TriMesh m = parse_gmsh(format_gmsh(oct), "oct.msh");
  Vec3 c;
  double r;
  EXPECT_FALSE(fit_sphere(m.vertices_m, c, r));
  const auto pts = measurement_points(m, ElementKind::P0);
  ASSERT_EQ(pts.size(), 8u);
  // Closed: the centroids of the BEM's curved (PN) elements, bulging out of
  // the flat faces of this convex body, normals outward.
  BemProblemOptions bo;
  bo.geometry = BemGeometry::Curved;
  const BemProblem prob = bem_problem(m, bo, "oct");
  for (const auto& p : pts) {
    const auto& t = m.triangles[p.element];
    const Vec3 g = (m.vertices_m[t[0]] + m.vertices_m[t[1]] + m.vertices_m[t[2]]) / 3;
    EXPECT_NEAR((p.position_m - prob.collocation_m[p.element]).norm(), 0, 1e-15);
    const Vec3 face_n =
        (m.vertices_m[t[1]] - m.vertices_m[t[0]]).cross(m.vertices_m[t[2]] - m.vertices_m[t[0]]).normalized();
    EXPECT_GT((p.position_m - g).dot(face_n), 1e-3);  // off the flat face, outwards
    EXPECT_LT(p.inward_normal.dot(g), 0);             // points inside
  }
  // Open (one face removed): flat centroids and face normals.
  TriMesh open = m;
  open.triangles.pop_back();
  for (const auto& p : measurement_points(open, ElementKind::P0)) {
    const auto& t = open.triangles[p.element];
    const Vec3 g = (open.vertices_m[t[0]] + open.vertices_m[t[1]] + open.vertices_m[t[2]]) / 3;
    EXPECT_NEAR((p.position_m - g).norm(), 0, 1e-15);
    EXPECT_NEAR(p.inward_normal.dot(open.vertices_m[t[1]] - open.vertices_m[t[0]]), 0, 1e-12);
  }
  const auto p1 = measurement_points(m, ElementKind::P1);
  ASSERT_EQ(p1.size(), 6u);
  for (const auto& p : p1) EXPECT_NEAR(p.inward_normal.dot(-p.position_m.normalized()), 1.0, 1e-12);
}

// Issue 17.13: Medit .mesh was written but not read.
TEST(MeshIo, MeditRoundTripAndFreeFemStyle) {
  const TriMesh m = sphere(0.5, 0.08, Vec3(0.01, 0.02, -0.03));
  const TriMesh r = parse_medit(format_medit(m), "a.mesh");
  ASSERT_EQ(r.vertices_m.size(), m.vertices_m.size());
  ASSERT_EQ(r.triangles.size(), m.triangles.size());
  for (size_t i = 0; i < m.vertices_m.size(); ++i) EXPECT_EQ(r.vertices_m[i], m.vertices_m[i]);
  for (size_t i = 0; i < m.triangles.size(); ++i) EXPECT_EQ(r.triangles[i], m.triangles[i]);
  // FreeFEM style: counts on the keyword's line, comments, Edges and Corners, a quadrilateral.
  // A unit cube: 8 vertices, 4 triangulated faces + 2 quadrilaterals -> 12 triangles.
  const std::string cube =
      "MeshVersionFormatted 1\n# written by hand\nDimension\n3\nVertices 8\n"
      "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n0 0 1 1\n1 0 1 1\n1 1 1 1\n0 1 1 1\n"
      "Edges 1\n1 2 3\nCorners 1\n1\n"
      "Triangles 8\n1 3 2 0\n1 4 3 0\n5 6 7 0\n5 7 8 0\n1 2 6 0\n1 6 5 0\n4 8 7 0\n4 7 3 0\n"
      "Quadrilaterals 2\n1 5 8 4 0\n2 3 7 6 0\nEnd\n";
  const TriMesh c = parse_medit(cube, "cube.mesh");
  EXPECT_EQ(c.vertices_m.size(), 8u);
  EXPECT_EQ(c.triangles.size(), 12u);
  EXPECT_TRUE(inside_closed_mesh(c, Vec3(0.5, 0.4, 0.6)));
  EXPECT_FALSE(inside_closed_mesh(c, Vec3(1.5, 0.4, 0.6)));
  // Bad input names file, line and section.
  try {
    parse_medit("MeshVersionFormatted 2\nDimension 3\nVertices 2\n0 0 0 1\n0 0 x 1\n", "bad.mesh");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mesh:5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      parse_medit("MeshVersionFormatted 2\nDimension 3\nVertices 3\n0 0 0 1\n1 0 0 1\n0 1 0 1\nTriangles 1\n1 2 9 0\n",
                  "bad.mesh"),
      InputError);
}

// Issue 17.13: the element kind a mesh was made for travels with the file.
TEST(MeshIo, ElementKindRecordedInEveryFormat) {
  const TriMesh m = sphere(0.5, 0.15);
  for (const std::string ext : {".msh", ".ply", ".mesh"}) {
    for (ElementKind k : {ElementKind::P0, ElementKind::P1}) {
      const std::string text = format_mesh_for_path(m, "a" + ext, k);
      ASSERT_TRUE(declared_element_kind(text).has_value()) << ext;
      EXPECT_EQ(*declared_element_kind(text), k) << ext;
    }
    EXPECT_FALSE(declared_element_kind(format_mesh_for_path(m, "a" + ext)).has_value()) << ext;
  }
  // The Gmsh physical name does not disturb the reader.
  EXPECT_EQ(parse_gmsh(format_gmsh(m, ElementKind::P1), "a.msh").triangles.size(), m.triangles.size());
  EXPECT_EQ(parse_ply(format_ply(m, ElementKind::P1), "a.ply").triangles.size(), m.triangles.size());
}
