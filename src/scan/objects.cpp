#include "metrobot/scan/objects.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>
#include <open3d/utility/Logging.h>

#include "metrobot/core/error.hpp"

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
  m.vertices_m = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                  {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : m.vertices_m) v.normalize();
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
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

// ---------------------------------------------------------------- PLY

namespace {

enum class PType { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_ptype(const std::string& s, PType& t) {
  static const std::map<std::string, PType> m = {
      {"char", PType::I8},    {"int8", PType::I8},     {"uchar", PType::U8},   {"uint8", PType::U8},
      {"short", PType::I16},  {"int16", PType::I16},   {"ushort", PType::U16}, {"uint16", PType::U16},
      {"int", PType::I32},    {"int32", PType::I32},   {"uint", PType::U32},   {"uint32", PType::U32},
      {"float", PType::F32},  {"float32", PType::F32}, {"double", PType::F64}, {"float64", PType::F64}};
  auto it = m.find(s);
  if (it == m.end()) return false;
  t = it->second;
  return true;
}

size_t ptype_size(PType t) {
  switch (t) {
    case PType::I8: case PType::U8: return 1;
    case PType::I16: case PType::U16: return 2;
    case PType::I32: case PType::U32: case PType::F32: return 4;
    case PType::F64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  bool list = false;
  PType count_type = PType::U8, type = PType::F32;
};
struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> props;
  int line = 0;
};

struct BinReader {
  const std::string& data;
  size_t pos;
  bool big;
  const std::string& path;
  double read(PType t, const std::string& what) {
    const size_t n = ptype_size(t);
    if (pos + n > data.size())
      throw InputError(path, 0, what, fmt::format("binary body ends early at byte {} (file truncated?)", pos));
    unsigned char b[8];
    std::memcpy(b, data.data() + pos, n);
    pos += n;
    if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + n);
    switch (t) {
      case PType::I8: { int8_t v; std::memcpy(&v, b, 1); return v; }
      case PType::U8: { uint8_t v; std::memcpy(&v, b, 1); return v; }
      case PType::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case PType::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PType::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case PType::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PType::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case PType::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }
};

std::string read_binary_file(const std::string& path, const std::string& field) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, field, "file not found");
  if (fs::is_directory(path, ec)) throw InputError(path, 0, field, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, field, "cannot open the file");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, 0, field, "cannot read the file");
  return data;
}

}  // namespace

PlyData read_ply(const std::string& path) {
  const std::string data = read_binary_file(path, "ply");
  size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string& l) {
    if (pos >= data.size()) return false;
    size_t e = data.find('\n', pos);
    if (e == std::string::npos) e = data.size();
    l = data.substr(pos, e - pos);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    pos = e + 1;
    ++line_no;
    return true;
  };
  std::string l;
  if (!next_line(l) || l != "ply") throw InputError(path, 1, "header", "not a PLY file (first line must be 'ply')", l.substr(0, 40));
  std::string format;
  std::vector<Element> elems;
  bool ended = false;
  while (next_line(l)) {
    std::istringstream in(l);
    std::string kw;
    in >> kw;
    if (kw.empty() || kw == "comment" || kw == "obj_info") continue;
    if (kw == "end_header") {
      ended = true;
      break;
    }
    if (kw == "format") {
      std::string ver;
      in >> format >> ver;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        throw InputError(path, line_no, "format", "unknown PLY format (ascii, binary_little_endian, binary_big_endian)", format);
    } else if (kw == "element") {
      Element e;
      std::string cnt;
      in >> e.name >> cnt;
      char* end = nullptr;
      e.count = std::strtoll(cnt.c_str(), &end, 10);
      if (e.name.empty() || cnt.empty() || *end != '\0' || e.count < 0)
        throw InputError(path, line_no, "element", "expected 'element NAME COUNT'", l);
      e.line = line_no;
      elems.push_back(e);
    } else if (kw == "property") {
      if (elems.empty()) throw InputError(path, line_no, "property", "property before any element", l);
      Property p;
      std::string t;
      in >> t;
      if (t == "list") {
        std::string ct, it;
        in >> ct >> it >> p.name;
        p.list = true;
        if (!parse_ptype(ct, p.count_type) || !parse_ptype(it, p.type) || p.name.empty())
          throw InputError(path, line_no, "property", "expected 'property list COUNT_TYPE ITEM_TYPE NAME'", l);
      } else {
        in >> p.name;
        if (!parse_ptype(t, p.type) || p.name.empty())
          throw InputError(path, line_no, "property", "unknown property type or missing name", l);
      }
      elems.back().props.push_back(p);
    } else {
      throw InputError(path, line_no, "header", "unknown header keyword", kw);
    }
  }
  if (!ended) throw InputError(path, line_no, "header", "no end_header line");
  if (format.empty()) throw InputError(path, line_no, "format", "no format line in the header");

  PlyData out;
  TriMesh& m = out.mesh;
  bool have_vertex = false;
  const bool ascii = format == "ascii";
  BinReader br{data, pos, format == "binary_big_endian", path};
  for (const Element& e : elems) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, iface = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& n = e.props[k].name;
      if (is_vertex && !e.props[k].list) {
        if (n == "x") ix = int(k);
        if (n == "y") iy = int(k);
        if (n == "z") iz = int(k);
        if (n == "nx") inx = int(k);
        if (n == "ny") iny = int(k);
        if (n == "nz") inz = int(k);
      }
      if (is_face && e.props[k].list && (n == "vertex_indices" || n == "vertex_index")) iface = int(k);
    }
    if (is_vertex) {
      if (ix < 0 || iy < 0 || iz < 0) throw InputError(path, e.line, "vertex", "vertex element needs x, y and z properties");
      have_vertex = true;
      if (e.count > 200000000) throw InputError(path, e.line, "vertex", "too many vertices", std::to_string(e.count));
      m.vertices_m.reserve(static_cast<size_t>(e.count));
    }
    if (is_face && iface < 0) throw InputError(path, e.line, "face", "face element needs a vertex_indices list");
    const bool normals = is_vertex && inx >= 0 && iny >= 0 && inz >= 0;
    for (long long r = 0; r < e.count; ++r) {
      std::vector<double> scalars(e.props.size(), 0.0);
      std::vector<double> listv;
      int row_line = 0;
      const std::string where = fmt::format("{} {}", e.name, r);
      if (ascii) {
        if (!next_line(l)) throw InputError(path, line_no, e.name, fmt::format("file ends before {} {} of {}", e.name, r, e.count));
        row_line = line_no;
        std::istringstream in(l);
        auto num = [&](const std::string& prop) {
          std::string tok;
          if (!(in >> tok)) throw InputError(path, row_line, e.name + "." + prop, "missing value", l);
          char* end = nullptr;
          const double v = std::strtod(tok.c_str(), &end);
          if (end == tok.c_str() || *end != '\0') throw InputError(path, row_line, e.name + "." + prop, "not a number", tok);
          return v;
        };
        for (size_t k = 0; k < e.props.size(); ++k) {
          if (e.props[k].list) {
            const double c = num(e.props[k].name);
            if (c < 0 || c != std::floor(c) || c > 1000)
              throw InputError(path, row_line, e.name + "." + e.props[k].name, "bad list count", fmt::format("{}", c));
            std::vector<double> vals;
            for (int q = 0; q < int(c); ++q) vals.push_back(num(e.props[k].name));
            if (int(k) == iface) listv = vals;
          } else {
            scalars[k] = num(e.props[k].name);
          }
        }
        std::string extra;
        if (in >> extra) throw InputError(path, row_line, e.name, "more values than the header declares", l);
      } else {
        for (size_t k = 0; k < e.props.size(); ++k) {
          if (e.props[k].list) {
            const double c = br.read(e.props[k].count_type, where);
            if (c < 0 || c > 1000) throw InputError(path, 0, where, "bad list count", fmt::format("{}", c));
            std::vector<double> vals;
            for (int q = 0; q < int(c); ++q) vals.push_back(br.read(e.props[k].type, where));
            if (int(k) == iface) listv = vals;
          } else {
            scalars[k] = br.read(e.props[k].type, where);
          }
        }
      }
      if (is_vertex) {
        const Vec3 p(scalars[ix], scalars[iy], scalars[iz]);
        if (!p.allFinite())
          throw InputError(path, row_line, ascii ? "vertex" : where, "vertex coordinate is not finite (NaN or inf)",
                           fmt::format("{} {} {}", p.x(), p.y(), p.z()));
        m.vertices_m.push_back(p);
        if (normals) out.normals.emplace_back(scalars[inx], scalars[iny], scalars[inz]);
      } else if (is_face) {
        if (listv.size() < 3)
          throw InputError(path, row_line, ascii ? "face" : where, "a face needs at least 3 vertex indices");
        for (double v : listv)
          if (v < 0 || v != std::floor(v) || v >= static_cast<double>(m.vertices_m.size()) + 0.5)
            throw InputError(path, row_line, ascii ? "face" : where,
                             fmt::format("vertex index out of range ({} vertices)", m.vertices_m.size()), fmt::format("{}", v));
        for (size_t q = 1; q + 1 < listv.size(); ++q)
          m.triangles.push_back({int(listv[0]), int(listv[q]), int(listv[q + 1])});
      }
    }
  }
  if (!have_vertex) throw InputError(path, line_no, "vertex", "the PLY file has no vertex element");
  return out;
}

std::string format_ply(const TriMesh& m, const std::vector<Vec3>& normals, const std::string& comment) {
  MB_DEMAND(normals.empty() || normals.size() == m.vertices_m.size(), "one normal per vertex");
  std::string s = "ply\nformat binary_little_endian 1.0\n";
  if (!comment.empty()) s += "comment " + comment + "\n";
  s += fmt::format("element vertex {}\nproperty double x\nproperty double y\nproperty double z\n", m.vertices_m.size());
  if (!normals.empty()) s += "property double nx\nproperty double ny\nproperty double nz\n";
  if (!m.triangles.empty()) s += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", m.triangles.size());
  s += "end_header\n";
  auto put = [&s](const void* p, size_t n) { s.append(static_cast<const char*>(p), n); };
  static_assert(std::endian::native == std::endian::little, "format_ply writes little-endian");
  for (size_t i = 0; i < m.vertices_m.size(); ++i) {
    put(m.vertices_m[i].data(), 3 * sizeof(double));
    if (!normals.empty()) put(normals[i].data(), 3 * sizeof(double));
  }
  for (const auto& t : m.triangles) {
    const unsigned char three = 3;
    put(&three, 1);
    const int32_t idx[3] = {t[0], t[1], t[2]};
    put(idx, sizeof(idx));
  }
  return s;
}

// ---------------------------------------------------------------- loading

TriMesh load_mesh(const std::string& path, const std::string& field) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, field, "mesh file not found");
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  TriMesh m;
  if (ext == ".ply") {
    m = read_ply(path).mesh;
  } else if (ext == ".stl" || ext == ".obj" || ext == ".off" || ext == ".gltf" || ext == ".glb") {
    open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
    open3d::geometry::TriangleMesh tm;
    open3d::io::ReadTriangleMeshOptions opt;
    opt.enable_post_processing = false;
    opt.print_progress = false;
    if (!open3d::io::ReadTriangleMesh(path, tm, opt) || tm.triangles_.empty())
      throw InputError(path, 0, field, "cannot read a triangle mesh from this file (" + ext + ")");
    for (const auto& v : tm.vertices_) m.vertices_m.emplace_back(v.x(), v.y(), v.z());
    for (const auto& t : tm.triangles_) m.triangles.push_back({t.x(), t.y(), t.z()});
  } else {
    throw InputError(path, 0, field, "unknown mesh format (expected .ply, .stl, .obj, .off, .gltf or .glb)", ext);
  }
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
