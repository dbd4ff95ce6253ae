#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mesh_io.hpp"

using namespace metrobot;
namespace fs = std::filesystem;

namespace {

std::string tmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metrobot_core_mesh_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return (d / name).string();
}

/// Octahedron with coordinates that no short decimal holds (1/3, 1/7, ...),
/// its vertices in the order the triangles first use them.
TriMesh octahedron() {
  TriMesh m;
  const double a = 1.0 / 3.0, b = 2.0 / 7.0, c = 0.1;
  m.vertices_m = {{0, 0, c}, {a, 0, 0}, {0, b, 0}, {-a, 0, 0}, {0, -b, 0}, {0, 0, -c}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}, {5, 2, 1}, {5, 3, 2}, {5, 4, 3}, {5, 1, 4}};
  return m;
}

template <typename F>
InputError input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", 0, "", "none");
}

void append_float(std::string& s, float v) { s.append(reinterpret_cast<const char*>(&v), 4); }

}  // namespace

TEST(MeshIo, LosslessFormatsRoundTripBitIdentical) {
  const TriMesh m = octahedron();
  struct Case {
    MeshFormat format;
    bool binary;
  };
  for (const Case c : {Case{MeshFormat::Ply, false}, Case{MeshFormat::Ply, true}, Case{MeshFormat::Obj, false},
                       Case{MeshFormat::Gmsh, false}, Case{MeshFormat::Medit, false}}) {
    MeshWriteOptions o;
    o.binary = c.binary;
    o.comments = {"written by a test"};
    const std::string text = format_mesh(m, c.format, o);
    const MeshData r = parse_mesh(text, "a", c.format);
    EXPECT_EQ(r.mesh.vertices_m, m.vertices_m) << to_string(c.format) << (c.binary ? " binary" : "");
    EXPECT_EQ(r.mesh.triangles, m.triangles) << to_string(c.format);
    EXPECT_TRUE(r.normals.empty());
  }
}

TEST(MeshIo, PlyCarriesNormalsAsDoubleOrFloat) {
  const TriMesh m = octahedron();
  MeshWriteOptions o;
  for (const auto& v : m.vertices_m) o.normals.push_back(v.normalized());
  for (bool binary : {false, true})
    for (bool as_float : {false, true}) {
      o.binary = binary;
      o.float_normals = as_float;
      const MeshData r = parse_mesh(format_mesh(m, MeshFormat::Ply, o), "n.ply", MeshFormat::Ply);
      ASSERT_EQ(r.normals.size(), m.vertices_m.size());
      for (size_t i = 0; i < o.normals.size(); ++i)
        for (int k = 0; k < 3; ++k)
          EXPECT_EQ(r.normals[i][k], as_float ? double(float(o.normals[i][k])) : o.normals[i][k]);
    }
}

TEST(MeshIo, StlRoundTripIsFloat32WithCornersJoined) {
  const TriMesh m = octahedron();
  MeshWriteOptions o;
  o.name = "octa";
  const std::string text = format_mesh(m, MeshFormat::Stl, o);
  EXPECT_EQ(text.rfind("solid octa\n facet normal ", 0), 0u);
  const MeshData r = parse_mesh(text, "a.stl", MeshFormat::Stl);
  // 24 corners in the file, 6 distinct positions: the triangles' first-use order.
  ASSERT_EQ(r.mesh.vertices_m.size(), 6u);
  EXPECT_EQ(r.mesh.triangles, m.triangles);
  for (size_t i = 0; i < 6; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(r.mesh.vertices_m[i][k], double(float(m.vertices_m[i][k])));
  EXPECT_EQ(r.mesh.vertices_m[1].x(), 0.3333333432674407958984375);  // float(1/3), exactly
}

TEST(MeshIo, BinaryStlIsRecognisedEvenWhenItsHeaderSaysSolid) {
  std::string s = "solid but binary";
  s.resize(80, ' ');
  const uint32_t n = 2;
  s.append(reinterpret_cast<const char*>(&n), 4);
  const float tri[2][9] = {{0, 0, 0, 1, 0, 0, 0, 1, 0}, {1, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& t : tri) {
    for (int k = 0; k < 3; ++k) append_float(s, k == 2 ? 1.f : 0.f);  // facet normal
    for (float v : t) append_float(s, v);
    s.append(2, '\0');  // attribute byte count
  }
  const MeshData r = parse_mesh(s, "b.stl", MeshFormat::Stl);
  ASSERT_EQ(r.mesh.vertices_m.size(), 4u);
  EXPECT_EQ(r.mesh.triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(r.mesh.vertices_m[3], Vec3(1, 1, 0));
  // Cut short: neither a whole binary file nor ASCII.
  std::string cut = s.substr(0, s.size() - 7);
  cut[0] = 'x';
  EXPECT_NE(std::string(input_error([&] { parse_mesh(cut, "c.stl", MeshFormat::Stl); }).what()).find("facet count"),
            std::string::npos);
}

TEST(MeshIo, ObjRecordsIndicesAndPolygons) {
  const std::string text =
      "# a unit square as a quad, then a triangle by negative indices\n"
      "mtllib x.mtl\no square\nv 0 0 0\nv 1 0 0\nv 1 1 0 1.0\nv 0 1 0 0.5 0.5 0.5\nvt 0 0\nvn 0 0 1\n"
      "usemtl m\ns off\nf 1/1/1 2/1/1 3//1 4\nv 0 0 1\nf -1 -5 -4   # the last vertex and the first two\n";
  const MeshData r = parse_mesh(text, "q.obj", MeshFormat::Obj);
  ASSERT_EQ(r.mesh.vertices_m.size(), 5u);
  EXPECT_EQ(r.mesh.triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {4, 0, 1}}));
  EXPECT_EQ(r.mesh.vertices_m[2], Vec3(1, 1, 0));
  const InputError e =
      input_error([] { parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "bad.obj", MeshFormat::Obj); });
  EXPECT_EQ(e.file(), "bad.obj");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "f");
  EXPECT_EQ(e.value(), "9");
  EXPECT_EQ(input_error([] { parse_mesh("v 0 0 zero\n", "z.obj", MeshFormat::Obj); }).line(), 1);
}

TEST(MeshIo, ReaderErrorsNameFileLineAndField) {
  // ASCII STL: a vertex with two coordinates on line 4.
  const InputError stl = input_error([] {
    parse_mesh("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n",
               "s.stl", MeshFormat::Stl);
  });
  EXPECT_EQ(stl.file(), "s.stl");
  EXPECT_EQ(stl.line(), 4);
  EXPECT_EQ(stl.field(), "vertex");
  // PLY: a bad number on body line 11, field element.property.
  const std::string hdr =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const InputError ply =
      input_error([&] { parse_mesh(hdr + "0 0 0\n1 zz 0\n0 1 0\n3 0 1 2\n", "p.ply", MeshFormat::Ply); });
  EXPECT_EQ(ply.line(), 11);
  EXPECT_EQ(ply.field(), "vertex.y");
  // Big-endian binary PLY reads (bytes reversed by hand) and a truncated one is refused.
  std::string be =
      "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "end_header\n";
  for (float v : {1.5f, -2.0f, 0.25f}) {
    char b[4];
    std::memcpy(b, &v, 4);
    be += std::string{b[3], b[2], b[1], b[0]};
  }
  EXPECT_EQ(parse_mesh(be, "be.ply", MeshFormat::Ply).mesh.vertices_m.at(0), Vec3(1.5, -2.0, 0.25));
  EXPECT_NE(std::string(input_error([&] { parse_mesh(be.substr(0, be.size() - 1), "t.ply", MeshFormat::Ply); }).what())
                .find("ends early"),
            std::string::npos);
  // Gmsh and Medit keep their line numbers.
  EXPECT_EQ(
      input_error([] { parse_mesh("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", "v4.msh", MeshFormat::Gmsh); }).line(), 2);
  EXPECT_EQ(input_error([] {
              parse_mesh("MeshVersionFormatted 2\nDimension 3\nVertices 1\n0 0 x 1\n", "m.mesh", MeshFormat::Medit);
            }).line(),
            4);
}

TEST(MeshIo, ReadDispatchesOnTheExtension) {
  const TriMesh m = octahedron();
  struct Case {
    std::string name;
    MeshFormat format;
  };
  for (const Case& c : {Case{"a.ply", MeshFormat::Ply}, Case{"a.STL", MeshFormat::Stl}, Case{"a.Obj", MeshFormat::Obj},
                        Case{"a.msh", MeshFormat::Gmsh}, Case{"a.MESH", MeshFormat::Medit}}) {
    EXPECT_EQ(mesh_format_from_path("/some.dir/" + c.name), c.format) << c.name;
    const std::string p = tmp(c.name);
    write_file_atomic(p, format_mesh(m, c.format));
    const MeshData r = read_mesh_file(p);
    EXPECT_EQ(r.mesh.triangles, m.triangles) << c.name;
    EXPECT_NEAR((r.mesh.vertices_m[1] - m.vertices_m[1]).norm(), 0, c.format == MeshFormat::Stl ? 1e-7 : 0) << c.name;
  }
  // The same PLY bytes under an OBJ name are read as OBJ (and refused): the extension decides.
  const std::string wrong = tmp("ply_inside.obj");
  write_file_atomic(wrong, format_mesh(m, MeshFormat::Ply));
  EXPECT_EQ(input_error([&] { read_mesh_file(wrong); }).file(), wrong);
}

TEST(MeshIo, UnknownExtensionOrMissingFileIsAnInputErrorNamingTheFile) {
  const std::string p = tmp("cloud.xyz");
  write_file_atomic(p, "0 0 0\n");
  const InputError e = input_error([&] { read_mesh_file(p, "object.mesh"); });
  EXPECT_EQ(e.file(), p);
  EXPECT_EQ(e.field(), "object.mesh");
  EXPECT_EQ(e.value(), ".xyz");
  EXPECT_NE(std::string(e.what()).find("unknown mesh format"), std::string::npos) << e.what();
  EXPECT_EQ(input_error([] { mesh_format_from_path("dir.ply/noextension"); }).file(), "dir.ply/noextension");
  const InputError missing = input_error([&] { read_mesh_file(tmp("absent.ply"), "file"); });
  EXPECT_EQ(missing.file(), tmp("absent.ply"));
  EXPECT_NE(std::string(missing.what()).find("not found"), std::string::npos);
}

TEST(Mesh, WeldingMergesCopiesInFirstUseOrderAndDropsCollapsedTriangles) {
  // Two triangles of a square, each with its own corner copies (as STL stores
  // them), one copy off by 1e-12 (below 1e-9 of the 1.41 m diagonal), and a
  // triangle with two equal corners.
  TriMesh m;
  m.vertices_m = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1 + 1e-12, 1e-12},
                  {0, 1, 0}, {1, 0, 0}, {1, 0, 0}, {0, 0, 0}, {7, 7, 7}};  // the last one is used by no triangle
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  const TriMesh w = welded(m);
  EXPECT_EQ(w.vertices_m, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
  EXPECT_EQ(w.triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}}));
  EXPECT_EQ(mesh_min(w), Vec3(0, 0, 0));
  EXPECT_EQ(mesh_max(w), Vec3(1, 1, 0));
  EXPECT_EQ(mesh_min(TriMesh{}).x(), INFINITY);
}

// Closedness and enclosed volume of a unit cube (12 outward triangles).
TEST(MeshTopology, ClosedOrientedAndVolume) {
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices_m.emplace_back(i & 1 ? 1 : 0, i & 2 ? 2 : 0, i & 4 ? 3 : 0);
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  EXPECT_TRUE(is_closed_oriented(m));
  EXPECT_NEAR(enclosed_volume(m), 6.0, 1e-12);
  TriMesh flipped = m;
  for (auto& t : flipped.triangles) std::swap(t[1], t[2]);
  EXPECT_TRUE(is_closed_oriented(flipped));
  EXPECT_NEAR(enclosed_volume(flipped), -6.0, 1e-12);
  TriMesh one_flipped = m;
  std::swap(one_flipped.triangles[3][1], one_flipped.triangles[3][2]);
  EXPECT_FALSE(is_closed_oriented(one_flipped));
  TriMesh open = m;
  open.triangles.pop_back();
  EXPECT_FALSE(is_closed_oriented(open));
  EXPECT_FALSE(is_closed_oriented(TriMesh{}));
}

// Self-intersection: a closed box has none; two interpenetrating boxes in
// one mesh (each closed, so the union is closed and oriented) and a box
// with a corner pushed through the opposite face do, and the crossing point
// found lies on both triangles' planes.
TEST(MeshTopology, FindsSelfIntersections) {
  auto box = [](const Vec3& lo, const Vec3& size) {
    TriMesh m;
    for (int i = 0; i < 8; ++i)
      m.vertices_m.push_back(lo + Vec3(i & 1 ? size.x() : 0, i & 2 ? size.y() : 0, i & 4 ? size.z() : 0));
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : q) {
      m.triangles.push_back({f[0], f[1], f[2]});
      m.triangles.push_back({f[0], f[2], f[3]});
    }
    return m;
  };
  const TriMesh a = box(Vec3(0, 0, 0), Vec3(1, 2, 3));
  EXPECT_FALSE(find_self_intersection(a));
  TriMesh two = a;
  const TriMesh b = box(Vec3(0.5, 0.5, 0.5), Vec3(1, 1, 1));
  for (const auto& t : b.triangles) two.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  two.vertices_m.insert(two.vertices_m.end(), b.vertices_m.begin(), b.vertices_m.end());
  ASSERT_TRUE(is_closed_oriented(two));
  const auto hit = find_self_intersection(two);
  ASSERT_TRUE(hit);
  EXPECT_NE(hit->edge_triangle < 12, hit->pierced_triangle < 12);  // one triangle of each box
  // Apart, the two boxes do not cross.
  TriMesh apart = two;
  for (size_t i = 8; i < 16; ++i) apart.vertices_m[i] += Vec3(5, 0, 0);
  EXPECT_FALSE(find_self_intersection(apart));
  // A corner pushed through the opposite face (the top, z = 3).
  TriMesh folded = a;
  folded.vertices_m[0] = Vec3(0.1, 0.1, 3.5);
  const auto f = find_self_intersection(folded);
  ASSERT_TRUE(f);
  for (int t : {f->edge_triangle, f->pierced_triangle}) {
    const auto& tr = folded.triangles[size_t(t)];
    const Vec3 &p0 = folded.vertices_m[size_t(tr[0])], &p1 = folded.vertices_m[size_t(tr[1])],
               &p2 = folded.vertices_m[size_t(tr[2])];
    EXPECT_NEAR((p1 - p0).cross(p2 - p0).normalized().dot(f->point_m - p0), 0.0, 1e-9);
  }
}
