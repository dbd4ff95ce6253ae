// Reference objects: generated shapes, the shipped bunny, mesh files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/scan/objects.hpp"

using namespace metrobot;
using namespace metrobot::scan;
namespace fs = std::filesystem;

namespace {

std::string tmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metrobot_test_objects_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return (d / name).string();
}

void expect_input_error(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one mentioning '" << needle << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

const std::string kBunny = std::string(METROBOT_DATA_DIR) + "/objects/bunny.ply";

}  // namespace

TEST(Objects, GeneratedShapesAreClosedOutwardAndHaveTheirAnalyticVolume) {
  const MeshStats box = mesh_stats(make_box(Vec3(0.1, 0.06, 0.04)));
  EXPECT_TRUE(box.closed);
  EXPECT_NEAR(box.volume_m3, 0.1 * 0.06 * 0.04, 1e-15);
  EXPECT_NEAR(box.area_m2, 2 * (0.1 * 0.06 + 0.06 * 0.04 + 0.1 * 0.04), 1e-15);
  const int n = 128;
  const MeshStats cyl = mesh_stats(make_cylinder(0.02, 0.05, n));
  EXPECT_TRUE(cyl.closed);
  EXPECT_NEAR(cyl.volume_m3, 0.5 * n * 0.02 * 0.02 * std::sin(2 * M_PI / n) * 0.05, 1e-15);  // inscribed polygon prism
  const MeshStats sph = mesh_stats(make_sphere(0.05, 5));
  EXPECT_TRUE(sph.closed);
  EXPECT_NEAR(sph.volume_m3 / (4.0 / 3.0 * M_PI * std::pow(0.05, 3)), 1.0, 1e-3);
  EXPECT_NEAR(sph.area_m2 / (4 * M_PI * 0.05 * 0.05), 1.0, 1e-3);
  EXPECT_EQ(make_sphere(0.05, 5).triangles.size(), 20u * 1024u);
  const TriMesh comp = make_composite(0.1);
  const MeshStats c = mesh_stats(comp);
  EXPECT_TRUE(c.closed);  // each part closed and outward
  EXPECT_GT(c.volume_m3, 0.1 * 0.06 * 0.04);
  // Not symmetric: the bounding box centre is off the origin in x, y and z.
  const Vec3 mid = 0.5 * (c.lo + c.hi);
  EXPECT_GT(std::abs(mid.x()), 1e-3);
  EXPECT_GT(std::abs(mid.y()), 1e-3);
  EXPECT_GT(std::abs(mid.z()), 1e-3);
}

TEST(Objects, ShippedBunnyIsTenCentimetresClosedAndScalable) {
  const TriMesh b = load_bunny(kBunny);
  EXPECT_EQ(b.vertices_m.size(), 1839u);
  EXPECT_EQ(b.triangles.size(), 3674u);
  const MeshStats s = mesh_stats(b);
  EXPECT_TRUE(s.closed);
  EXPECT_GT(s.volume_m3, 0);
  EXPECT_NEAR((s.hi - s.lo).maxCoeff(), 0.100, 1e-7);
  EXPECT_LT((0.5 * (s.lo + s.hi)).norm(), 1e-7);
  std::printf("bunny: %zu vertices, %zu triangles, extents %.4f x %.4f x %.4f m, area %.2f cm^2, volume %.2f cm^3\n",
              b.vertices_m.size(), b.triangles.size(), s.hi.x() - s.lo.x(), s.hi.y() - s.lo.y(), s.hi.z() - s.lo.z(),
              s.area_m2 * 1e4, s.volume_m3 * 1e6);
  const TriMesh small = scaled_to_size(b, 0.05);
  EXPECT_NEAR(largest_extent(small), 0.05, 1e-9);
  const Iso3 T = make_transform(Vec3(0.5, 0.1, 0.2), Vec3(0.1, 0.2, 0.3));
  const TriMesh posed = transformed(b, T);
  EXPECT_NEAR(mesh_stats(posed).volume_m3, s.volume_m3, 1e-12);
  EXPECT_LT((posed.vertices_m[7] - T * b.vertices_m[7]).norm(), 1e-15);
  EXPECT_EQ(reference_object("bunny", "--reference", kBunny).triangles.size(), 3674u);
  EXPECT_EQ(reference_object("box:0.1,0.2,0.3").triangles.size(), 12u);
  EXPECT_NEAR(largest_extent(reference_object("composite:0.2")), largest_extent(make_composite(0.1)) * 2, 1e-12);
  expect_input_error([] { reference_object("box:0.1,0.2"); }, "box:SX,SY,SZ");
  expect_input_error([] { reference_object("sphere:-1"); }, "positive");
  expect_input_error([] { reference_object("/nonexistent/thing.ply"); }, "not found");
}

TEST(Objects, PlyRoundTripAndStlThroughOpen3d) {
  const TriMesh box = make_box(Vec3(0.1, 0.06, 0.04));
  const std::string p = tmp("box.ply");
  std::vector<Vec3> normals(box.vertices_m.size(), Vec3::UnitZ());
  write_file_atomic(p, format_ply(box, normals, "test"));
  const PlyData back = read_ply(p);
  EXPECT_EQ(back.mesh.vertices_m, box.vertices_m);
  EXPECT_EQ(back.mesh.triangles, box.triangles);
  EXPECT_EQ(back.normals.size(), box.vertices_m.size());
  // ASCII with a quad (fanned into two triangles) and an extra element.
  const std::string a = tmp("quad.ply");
  write_file_atomic(a,
                    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 1\nproperty list uchar int vertex_indices\nelement edge 1\nproperty int v1\n"
                    "property int v2\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n0 1\n");
  const PlyData q = read_ply(a);
  ASSERT_EQ(q.mesh.triangles.size(), 2u);
  EXPECT_NEAR(mesh_stats(q.mesh).area_m2, 1.0, 1e-12);
  // STL (ASCII).
  std::string stl = "solid t\n";
  for (const auto& t : box.triangles) {
    stl += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Vec3& v = box.vertices_m[t[k]];
      stl += "   vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
    }
    stl += "  endloop\n endfacet\n";
  }
  stl += "endsolid t\n";
  const std::string s = tmp("box.stl");
  write_file_atomic(s, stl);
  const TriMesh from_stl = load_mesh(s);
  EXPECT_EQ(from_stl.triangles.size(), 12u);
  EXPECT_NEAR(mesh_stats(from_stl).area_m2, mesh_stats(box).area_m2, 1e-9);
}

TEST(Objects, MalformedFilesGiveFileLineErrors) {
  const std::string hdr =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = tmp(name);
    write_file_atomic(p, text);
    return p;
  };
  const std::string bad_num = write("badnum.ply", hdr + "0 0 0\n1 zz 0\n0 1 0\n3 0 1 2\n");
  expect_input_error([&] { read_ply(bad_num); }, "badnum.ply:11: field 'vertex.y': not a number");
  const std::string nan = write("nan.ply", hdr + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  expect_input_error([&] { read_ply(nan); }, "nan.ply:11");
  const std::string idx = write("idx.ply", hdr + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  expect_input_error([&] { read_ply(idx); }, "idx.ply:13");
  const std::string trunc = write("trunc.ply", hdr + "0 0 0\n1 0 0\n");
  expect_input_error([&] { read_ply(trunc); }, "file ends before vertex 2");
  const std::string noend = write("noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  expect_input_error([&] { read_ply(noend); }, "no end_header");
  const std::string notply = write("not.ply", "solid x\n");
  expect_input_error([&] { read_ply(notply); }, "not.ply:1");
  const std::string kw = write("kw.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n");
  expect_input_error([&] { read_ply(kw); }, "kw.ply:3: field 'header'");
  // Binary, cut short.
  std::string bin = format_ply(make_box(Vec3(1, 1, 1)));
  const std::string cut = write("cut.ply", bin.substr(0, bin.size() - 10));
  expect_input_error([&] { read_ply(cut); }, "ends early");
  // Zero-area reference mesh.
  const std::string flat = write("flat.ply", hdr + "0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  expect_input_error([&] { load_mesh(flat); }, "zero area");
  // A cloud (no faces) is not a reference mesh.
  const std::string cloud = write("cloud.ply",
                                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n0 0 0\n");
  expect_input_error([&] { load_mesh(cloud); }, "no triangles");
  expect_input_error([&] { load_mesh(tmp("x.xyz")); }, "not found");
  write("x.xyz", "1 2 3\n");
  expect_input_error([&] { load_mesh(tmp("x.xyz")); }, "unknown mesh format");
}
