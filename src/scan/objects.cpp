#include "metrobot/scan/objects.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>
#include <open3d/utility/Logging.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/strings.hpp"

namespace fs = std::filesystem;

namespace metrobot::scan {

// ---------------------------------------------------------------- generated shapes

TriMesh make_box(const Vec3& s) {
  MB_DEMAND(s.minCoeff() > 0, "box sizes must be positive");
  TriMesh m;
  const Vec3 h = 0.5 * s;
  for (int i = 0; i < 8; ++i)
    m.vertices_m.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  // Outward, counter-clockwise seen from outside.
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

TriMesh make_cylinder(double r, double h, int n) {
  MB_DEMAND(r > 0 && h > 0 && n >= 3, "cylinder needs r > 0, h > 0, segments >= 3");
  TriMesh m;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    m.vertices_m.emplace_back(r * std::cos(a), r * std::sin(a), -0.5 * h);
    m.vertices_m.emplace_back(r * std::cos(a), r * std::sin(a), 0.5 * h);
  }
  const int cb = static_cast<int>(m.vertices_m.size());
  m.vertices_m.emplace_back(0, 0, -0.5 * h);
  m.vertices_m.emplace_back(0, 0, 0.5 * h);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.push_back({b0, b1, t1});
    m.triangles.push_back({b0, t1, t0});
    m.triangles.push_back({cb, b1, b0});
    m.triangles.push_back({cb + 1, t0, t1});
  }
  return m;
}

TriMesh make_sphere(double r, int subdiv) {
  MB_DEMAND(r > 0 && subdiv >= 0 && subdiv <= 8, "sphere needs r > 0 and 0..8 subdivisions");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriMesh m;
  m.vertices_m = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                  {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : m.vertices_m) v.normalize();
  m.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdiv; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const int idx = static_cast<int>(m.vertices_m.size());
      m.vertices_m.push_back((m.vertices_m[a] + m.vertices_m[b]).normalized());
      mid.emplace(key, idx);
      return idx;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(m.triangles.size() * 4);
    for (const auto& tr : m.triangles) {
      const int a = midpoint(tr[0], tr[1]), b = midpoint(tr[1], tr[2]), c = midpoint(tr[2], tr[0]);
      next.push_back({tr[0], a, c});
      next.push_back({tr[1], b, a});
      next.push_back({tr[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  for (auto& v : m.vertices_m) v *= r;
  return m;
}

namespace {
void append(TriMesh& dst, const TriMesh& src, const Vec3& offset) {
  const int base = static_cast<int>(dst.vertices_m.size());
  for (const auto& v : src.vertices_m) dst.vertices_m.push_back(v + offset);
  for (const auto& t : src.triangles) dst.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}
}  // namespace

TriMesh make_composite(double L) {
  MB_DEMAND(L > 0, "composite size must be positive");
  TriMesh m = make_box(Vec3(L, 0.6 * L, 0.4 * L));
  append(m, make_cylinder(0.15 * L, 0.5 * L, 96), Vec3(0.25 * L, 0.1 * L, 0.4 * L));
  append(m, make_sphere(0.18 * L, 4), Vec3(-0.42 * L, -0.15 * L, 0.28 * L));
  return m;
}

// ---------------------------------------------------------------- checks and transforms

void check_mesh(const TriMesh& m, const std::string& source, const std::string& field) {
  if (m.triangles.empty()) throw InputError(source, 0, field, "mesh has no triangles");
  const int nv = static_cast<int>(m.vertices_m.size());
  for (size_t i = 0; i < m.vertices_m.size(); ++i)
    if (!m.vertices_m[i].allFinite()) throw InputError(source, 0, field, fmt::format("vertex {} is not finite", i));
  for (size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (m.triangles[t][k] < 0 || m.triangles[t][k] >= nv)
        throw InputError(source, 0, field,
                         fmt::format("triangle {} refers to vertex {} ({} vertices)", t, m.triangles[t][k], nv));
  const MeshStats s = mesh_stats(m);
  const double ext = (s.hi - s.lo).maxCoeff();
  if (!(s.area_m2 > 1e-12 * std::max(ext * ext, 1e-300)) || !(s.area_m2 > 0))
    throw InputError(source, 0, field, "mesh has zero area (degenerate triangles only)");
}

MeshStats mesh_stats(const TriMesh& m) {
  MeshStats s;
  if (m.vertices_m.empty()) return s;
  s.lo = s.hi = m.vertices_m[0];
  for (const auto& v : m.vertices_m) {
    s.lo = s.lo.cwiseMin(v);
    s.hi = s.hi.cwiseMax(v);
  }
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices_m[t[0]], &b = m.vertices_m[t[1]], &c = m.vertices_m[t[2]];
    s.area_m2 += 0.5 * (b - a).cross(c - a).norm();
    s.volume_m3 += a.dot(b.cross(c)) / 6.0;
    for (int k = 0; k < 3; ++k) directed[{t[k], t[(k + 1) % 3]}]++;
  }
  bool closed = !m.triangles.empty();
  for (const auto& [e, n] : directed) {
    auto it = directed.find({e.second, e.first});
    if (n != 1 || it == directed.end() || it->second != 1) {
      closed = false;
      if (it == directed.end()) s.boundary_edges++;
    }
  }
  s.closed = closed;
  return s;
}

double largest_extent(const TriMesh& m) {
  const MeshStats s = mesh_stats(m);
  return (s.hi - s.lo).maxCoeff();
}

TriMesh scaled(const TriMesh& m, double k) {
  TriMesh r = m;
  for (auto& v : r.vertices_m) v *= k;
  return r;
}

TriMesh scaled_to_size(const TriMesh& m, double L) {
  const double e = largest_extent(m);
  MB_DEMAND(e > 0 && L > 0, "scaled_to_size needs a non-degenerate mesh and L > 0");
  return scaled(m, L / e);
}

TriMesh transformed(const TriMesh& m, const Iso3& T) {
  TriMesh r = m;
  for (auto& v : r.vertices_m) v = T * v;
  return r;
}

// ---------------------------------------------------------------- files

PlyData read_ply(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, "ply", "file not found");
  return parse_mesh(read_text_file(path), path, MeshFormat::Ply);
}

std::string format_ply(const TriMesh& m, const std::vector<Vec3>& normals, const std::string& comment) {
  MeshWriteOptions o;
  o.binary = true;
  o.normals = normals;
  if (!comment.empty()) o.comments.push_back(comment);
  return format_mesh(m, MeshFormat::Ply, o);
}

namespace {
/// Formats only Open3D reads (core/mesh_io.hpp reads the others).
TriMesh read_with_open3d(const std::string& path, const std::string& ext, const std::string& field) {
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  open3d::geometry::TriangleMesh tm;
  open3d::io::ReadTriangleMeshOptions opt;
  opt.enable_post_processing = false;
  opt.print_progress = false;
  if (!open3d::io::ReadTriangleMesh(path, tm, opt) || tm.triangles_.empty())
    throw InputError(path, 0, field, "cannot read a triangle mesh from this file (" + ext + ")");
  TriMesh m;
  for (const auto& v : tm.vertices_) m.vertices_m.emplace_back(v.x(), v.y(), v.z());
  for (const auto& t : tm.triangles_) m.triangles.push_back({t.x(), t.y(), t.z()});
  return m;
}
}  // namespace

TriMesh load_mesh(const std::string& path, const std::string& field) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, field, "mesh file not found");
  const std::string ext = lower_extension(path);
  const TriMesh m = ext == ".off" || ext == ".gltf" || ext == ".glb" ? read_with_open3d(path, ext, field)
                                                                     : read_mesh_file(path, field).mesh;
  check_mesh(m, path, field);
  return m;
}

TriMesh load_bunny(const std::string& path) { return load_mesh(path, "bunny"); }

TriMesh reference_object(const std::string& spec, const std::string& field, const std::string& bunny_path) {
  const size_t colon = spec.find(':');
  const std::string name = spec.substr(0, colon);
  std::vector<double> args;
  if (colon != std::string::npos) {
    std::stringstream ss(spec.substr(colon + 1));
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (tok.empty() || *end != '\0' || !std::isfinite(v) || !(v > 0))
        throw InputError("", 0, field, "object sizes must be positive numbers (metres)", spec);
      args.push_back(v);
    }
  }
  auto need = [&](size_t n, const char* form) {
    if (args.size() != n) throw InputError("", 0, field, fmt::format("expected {}", form), spec);
  };
  if (name == "bunny" && colon == std::string::npos) {
    if (bunny_path.empty()) throw InputError("", 0, field, "the shipped bunny was not found (data/objects/bunny.ply)");
    return load_bunny(bunny_path);
  }
  if (name == "box") {
    need(3, "box:SX,SY,SZ");
    return make_box(Vec3(args[0], args[1], args[2]));
  }
  if (name == "cylinder") {
    need(2, "cylinder:R,H");
    return make_cylinder(args[0], args[1]);
  }
  if (name == "sphere") {
    need(1, "sphere:R");
    return make_sphere(args[0]);
  }
  if (name == "composite") {
    if (args.size() > 1) need(1, "composite or composite:L");
    return make_composite(args.empty() ? 0.1 : args[0]);
  }
  return load_mesh(spec, field);
}

}  // namespace metrobot::scan
