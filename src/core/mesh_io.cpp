// Mesh files by extension, and the STL and OBJ formats (PLY: mesh_ply.cpp;
// Gmsh and Medit: mesh_gmsh_medit.cpp).
//
// STL and OBJ are read here rather than through assimp (which planning used)
// or Open3D (which scan used): both formats are a few records, and a core
// reader keeps core free of either dependency (core is linked by every
// component, and a static library's private dependency still reaches every
// consumer's link line).
#include "metrobot/core/mesh_io.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "mesh_formats.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/strings.hpp"

namespace fs = std::filesystem;

namespace metrobot {

const char* to_string(MeshFormat f) {
  switch (f) {
    case MeshFormat::Ply:
      return "PLY";
    case MeshFormat::Stl:
      return "STL";
    case MeshFormat::Obj:
      return "OBJ";
    case MeshFormat::Gmsh:
      return "Gmsh";
    case MeshFormat::Medit:
      return "Medit";
  }
  return "?";
}

MeshFormat mesh_format_from_path(const std::string& path, const std::string& field) {
  const std::string e = lower_extension(path);
  if (e == ".ply") return MeshFormat::Ply;
  if (e == ".stl") return MeshFormat::Stl;
  if (e == ".obj") return MeshFormat::Obj;
  if (e == ".msh") return MeshFormat::Gmsh;
  if (e == ".mesh") return MeshFormat::Medit;
  throw InputError(path, 0, field, "unknown mesh format (extension .ply, .stl, .obj, .msh or .mesh)", e);
}

MeshData parse_mesh(const std::string& data, const std::string& source, MeshFormat f) {
  switch (f) {
    case MeshFormat::Ply:
      return mesh_formats::parse_ply(data, source);
    case MeshFormat::Stl:
      return mesh_formats::parse_stl(data, source);
    case MeshFormat::Obj:
      return mesh_formats::parse_obj(data, source);
    case MeshFormat::Gmsh:
      return mesh_formats::parse_gmsh(data, source);
    case MeshFormat::Medit:
      return mesh_formats::parse_medit(data, source);
  }
  MB_DEMAND(false, "unknown MeshFormat");
  return {};
}

MeshData read_mesh_file(const std::string& path, const std::string& field) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, field, "mesh file not found");
  if (fs::is_directory(path, ec)) throw InputError(path, 0, field, "is a directory, expected a mesh file");
  const MeshFormat f = mesh_format_from_path(path, field);
  return parse_mesh(read_text_file(path), path, f);
}

std::string format_mesh(const TriMesh& mesh, MeshFormat f, const MeshWriteOptions& o) {
  switch (f) {
    case MeshFormat::Ply:
      return mesh_formats::format_ply(mesh, o);
    case MeshFormat::Stl:
      return mesh_formats::format_stl(mesh, o);
    case MeshFormat::Obj:
      return mesh_formats::format_obj(mesh, o);
    case MeshFormat::Gmsh:
      return mesh_formats::format_gmsh(mesh, o);
    case MeshFormat::Medit:
      return mesh_formats::format_medit(mesh, o);
  }
  MB_DEMAND(false, "unknown MeshFormat");
  return {};
}

namespace mesh_formats {

namespace {

/// Joins corners at identical positions (STL stores one copy per facet), in
/// the order the corners come.
struct CornerIndex {
  std::map<std::array<double, 3>, int> index;
  TriMesh mesh;
  int add(const Vec3& v) {
    auto [it, fresh] = index.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, int(mesh.vertices_m.size()));
    if (fresh) mesh.vertices_m.push_back(v);
    return it->second;
  }
};

double parse_real(const std::string& tok, const std::string& source, int line, const std::string& field) {
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (tok.empty() || *end != '\0') throw InputError(source, line, field, "not a number", tok);
  if (!std::isfinite(v)) throw InputError(source, line, field, "not a finite number", tok);
  return v;
}

/// STL coordinates are float32: ASCII values are rounded as a binary file
/// would store them, so both forms of one surface read the same.
Vec3 stl_point(double x, double y, double z, const std::string& source, int line) {
  const Vec3 p(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  if (!p.allFinite())
    throw InputError(source, line, "vertex", "coordinate is not finite as float32", fmt::format("{} {} {}", x, y, z));
  return p;
}

MeshData parse_stl_binary(const std::string& data, const std::string& source) {
  static_assert(std::endian::native == std::endian::little, "binary STL is little-endian");
  uint32_t n = 0;
  std::memcpy(&n, data.data() + 80, 4);
  CornerIndex c;
  for (uint32_t f = 0; f < n; ++f) {
    float v[12];
    std::memcpy(v, data.data() + 84 + 50 * size_t(f), sizeof(v));
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) {
      const Vec3 p(v[3 + 3 * k], v[4 + 3 * k], v[5 + 3 * k]);
      if (!p.allFinite())
        throw InputError(source, 0, fmt::format("facet {}", f), "vertex coordinate is not finite (NaN or inf)");
      t[k] = c.add(p);
    }
    c.mesh.triangles.push_back(t);
  }
  return {std::move(c.mesh), {}};
}

MeshData parse_stl_ascii(const std::string& data, const std::string& source) {
  std::istringstream in(data);
  std::string l;
  int line = 0;
  CornerIndex c;
  std::vector<int> loop;
  bool in_loop = false;
  while (std::getline(in, l)) {
    ++line;
    std::istringstream ls(l);
    std::string kw;
    if (!(ls >> kw)) continue;
    if (kw == "vertex") {
      if (!in_loop) throw InputError(source, line, "vertex", "vertex outside an 'outer loop'");
      std::string x, y, z, extra;
      ls >> x >> y >> z;
      if (ls >> extra) throw InputError(source, line, "vertex", "expected 'vertex X Y Z'", trim(l));
      const double a = parse_real(x, source, line, "vertex"), b = parse_real(y, source, line, "vertex"),
                   d = parse_real(z, source, line, "vertex");
      loop.push_back(c.add(stl_point(a, b, d, source, line)));
    } else if (kw == "outer") {
      loop.clear();
      in_loop = true;
    } else if (kw == "endloop") {
      if (!in_loop || loop.size() < 3)
        throw InputError(source, line, "endloop", "a facet needs at least 3 vertices", std::to_string(loop.size()));
      for (size_t q = 1; q + 1 < loop.size(); ++q) c.mesh.triangles.push_back({loop[0], loop[q], loop[q + 1]});
      in_loop = false;
    } else if (kw != "solid" && kw != "endsolid" && kw != "facet" && kw != "endfacet") {
      throw InputError(source, line, "keyword", "unknown ASCII STL keyword", kw);
    }
  }
  if (in_loop) throw InputError(source, line, "endloop", "file ends inside a facet");
  return {std::move(c.mesh), {}};
}

}  // namespace

MeshData parse_stl(const std::string& data, const std::string& source) {
  if (data.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (data.size() == 84 + 50 * size_t(n)) return parse_stl_binary(data, source);
  }
  if (trim(data.substr(0, 80)).rfind("solid", 0) == 0) return parse_stl_ascii(data, source);
  if (data.size() >= 84)
    throw InputError(source, 0, "facet count", "binary STL whose size does not match its facet count (truncated?)");
  throw InputError(source, 1, "solid", "not an STL file (ASCII starts with 'solid', binary has an 84-byte header)");
}

std::string format_stl(const TriMesh& m, const MeshWriteOptions& o) {
  std::string s = "solid " + o.name + "\n";
  for (const auto& t : m.triangles) {
    Vec3 fn = (m.vertices_m[t[1]] - m.vertices_m[t[0]]).cross(m.vertices_m[t[2]] - m.vertices_m[t[0]]);
    if (fn.norm() > 0) fn.normalize();
    s += fmt::format(" facet normal {:.9g} {:.9g} {:.9g}\n  outer loop\n", fn.x(), fn.y(), fn.z());
    for (int j = 0; j < 3; ++j) {
      const Vec3& v = m.vertices_m[t[j]];
      s += fmt::format("   vertex {:.9g} {:.9g} {:.9g}\n", v.x(), v.y(), v.z());
    }
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid " + o.name + "\n";
}

namespace {
const std::set<std::string> kObjRecords = {
    "vt",       "vn",     "vp",         "l",         "p",     "g",     "o",      "s",     "mg",
    "usemtl",   "mtllib", "cstype",     "deg",       "bmat",  "step",  "curv",   "curv2", "surf",
    "parm",     "trim",   "hole",       "scrv",      "sp",    "end",   "con",    "bevel", "c_interp",
    "d_interp", "lod",    "shadow_obj", "trace_obj", "ctech", "stech", "maplib", "usemap"};

int obj_index(const std::string& tok, size_t nv, const std::string& source, int line) {
  const std::string first = tok.substr(0, tok.find('/'));
  char* end = nullptr;
  const long v = std::strtol(first.c_str(), &end, 10);
  if (first.empty() || *end != '\0' || v == 0) throw InputError(source, line, "f", "not a vertex index", tok);
  const long i = v > 0 ? v - 1 : long(nv) + v;  // negative: counted back from the last vertex
  if (i < 0 || i >= long(nv))
    throw InputError(source, line, "f", fmt::format("vertex index out of range ({} vertices so far)", nv), tok);
  return int(i);
}
}  // namespace

MeshData parse_obj(const std::string& data, const std::string& source) {
  std::istringstream in(data);
  std::string l;
  int line = 0;
  MeshData out;
  TriMesh& m = out.mesh;
  while (std::getline(in, l)) {
    ++line;
    const auto hash = l.find('#');
    if (hash != std::string::npos) l.erase(hash);
    std::istringstream ls(l);
    std::string kw, tok;
    if (!(ls >> kw)) continue;
    if (kw == "v") {
      std::vector<double> v;
      while (ls >> tok) v.push_back(parse_real(tok, source, line, "v"));
      if (v.size() < 3) throw InputError(source, line, "v", "expected 'v X Y Z'", trim(l));
      m.vertices_m.emplace_back(v[0], v[1], v[2]);
    } else if (kw == "f") {
      std::vector<int> f;
      while (ls >> tok) f.push_back(obj_index(tok, m.vertices_m.size(), source, line));
      if (f.size() < 3) throw InputError(source, line, "f", "a face needs at least 3 vertices", trim(l));
      for (size_t q = 1; q + 1 < f.size(); ++q) m.triangles.push_back({f[0], f[q], f[q + 1]});
    } else if (!kObjRecords.count(kw)) {
      throw InputError(source, line, "record", "unknown OBJ record (expected v, f, vt, vn, g, o, s, usemtl, ...)", kw);
    }  // the other records (texture, normals, groups, materials, curves) are not part of the surface
  }
  return out;
}

std::string format_obj(const TriMesh& m, const MeshWriteOptions& o) {
  std::string s;
  for (const auto& c : o.comments) s += "# " + c + "\n";
  for (const auto& v : m.vertices_m) s += fmt::format("v {} {} {}\n", v.x(), v.y(), v.z());
  for (const auto& t : m.triangles) s += fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  return s;
}

}  // namespace mesh_formats

}  // namespace metrobot
