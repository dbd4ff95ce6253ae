// PLY (ASCII, binary little / big endian): the reader and writer of every
// module (formerly scan's and acoustics' two readers).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "mesh_formats.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::mesh_formats {

namespace {

enum class PType { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_ptype(const std::string& s, PType& t) {
  static const std::map<std::string, PType> m = {
      {"char", PType::I8},   {"int8", PType::I8},     {"uchar", PType::U8},   {"uint8", PType::U8},
      {"short", PType::I16}, {"int16", PType::I16},   {"ushort", PType::U16}, {"uint16", PType::U16},
      {"int", PType::I32},   {"int32", PType::I32},   {"uint", PType::U32},   {"uint32", PType::U32},
      {"float", PType::F32}, {"float32", PType::F32}, {"double", PType::F64}, {"float64", PType::F64}};
  auto it = m.find(s);
  if (it == m.end()) return false;
  t = it->second;
  return true;
}

size_t ptype_size(PType t) {
  switch (t) {
    case PType::I8:
    case PType::U8:
      return 1;
    case PType::I16:
    case PType::U16:
      return 2;
    case PType::I32:
    case PType::U32:
    case PType::F32:
      return 4;
    case PType::F64:
      return 8;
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

/// The file as header lines, then the body (ASCII lines or binary bytes).
struct Cursor {
  const std::string& data;
  const std::string& source;
  size_t pos = 0;
  int line_no = 0;
  bool next_line(std::string& l) {
    if (pos >= data.size()) return false;
    size_t e = data.find('\n', pos);
    if (e == std::string::npos) e = data.size();
    l = data.substr(pos, e - pos);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    pos = e + 1;
    ++line_no;
    return true;
  }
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
      case PType::I8: {
        int8_t v;
        std::memcpy(&v, b, 1);
        return v;
      }
      case PType::U8: {
        uint8_t v;
        std::memcpy(&v, b, 1);
        return v;
      }
      case PType::I16: {
        int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PType::U16: {
        uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PType::I32: {
        int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PType::U32: {
        uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PType::F32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PType::F64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
    }
    return 0;
  }
};

struct Header {
  std::string format;
  std::vector<Element> elements;
};

Property parse_property(std::istringstream& in, const std::string& l, const Cursor& c) {
  Property p;
  std::string t;
  in >> t;
  if (t == "list") {
    std::string ct, it;
    in >> ct >> it >> p.name;
    p.list = true;
    if (!parse_ptype(ct, p.count_type) || !parse_ptype(it, p.type) || p.name.empty())
      throw InputError(c.source, c.line_no, "property", "expected 'property list COUNT_TYPE ITEM_TYPE NAME'", l);
  } else {
    in >> p.name;
    if (!parse_ptype(t, p.type) || p.name.empty())
      throw InputError(c.source, c.line_no, "property", "unknown property type or missing name", l);
  }
  return p;
}

Header parse_header(Cursor& c) {
  std::string l;
  if (!c.next_line(l) || l != "ply")
    throw InputError(c.source, 1, "header", "not a PLY file (first line must be 'ply')", l.substr(0, 40));
  Header h;
  bool ended = false;
  while (c.next_line(l)) {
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
      in >> h.format >> ver;
      if (h.format != "ascii" && h.format != "binary_little_endian" && h.format != "binary_big_endian")
        throw InputError(c.source, c.line_no, "format",
                         "unknown PLY format (ascii, binary_little_endian, binary_big_endian)", h.format);
    } else if (kw == "element") {
      Element e;
      std::string cnt;
      in >> e.name >> cnt;
      char* end = nullptr;
      e.count = std::strtoll(cnt.c_str(), &end, 10);
      if (e.name.empty() || cnt.empty() || *end != '\0' || e.count < 0)
        throw InputError(c.source, c.line_no, "element", "expected 'element NAME COUNT'", l);
      e.line = c.line_no;
      h.elements.push_back(e);
    } else if (kw == "property") {
      if (h.elements.empty()) throw InputError(c.source, c.line_no, "property", "property before any element", l);
      h.elements.back().props.push_back(parse_property(in, l, c));
    } else {
      throw InputError(c.source, c.line_no, "header", "unknown header keyword", kw);
    }
  }
  if (!ended) throw InputError(c.source, c.line_no, "header", "no end_header line");
  if (h.format.empty()) throw InputError(c.source, c.line_no, "format", "no format line in the header");
  return h;
}

/// One row of an element: its scalar properties and the list named `list_index`.
struct Row {
  std::vector<double> scalars;
  std::vector<double> list;
  int line = 0;  ///< ASCII body line; 0 in a binary body
};

Row read_ascii_row(Cursor& c, const Element& e, long long r, int list_index) {
  std::string l;
  if (!c.next_line(l))
    throw InputError(c.source, c.line_no, e.name, fmt::format("file ends before {} {} of {}", e.name, r, e.count));
  Row row;
  row.scalars.assign(e.props.size(), 0.0);
  row.line = c.line_no;
  std::istringstream in(l);
  auto num = [&](const std::string& prop) {
    std::string tok;
    if (!(in >> tok)) throw InputError(c.source, row.line, e.name + "." + prop, "missing value", l);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0')
      throw InputError(c.source, row.line, e.name + "." + prop, "not a number", tok);
    return v;
  };
  for (size_t k = 0; k < e.props.size(); ++k) {
    if (e.props[k].list) {
      const double n = num(e.props[k].name);
      if (n < 0 || n != std::floor(n) || n > 1000)
        throw InputError(c.source, row.line, e.name + "." + e.props[k].name, "bad list count", fmt::format("{}", n));
      std::vector<double> vals;
      for (int q = 0; q < int(n); ++q) vals.push_back(num(e.props[k].name));
      if (int(k) == list_index) row.list = vals;
    } else {
      row.scalars[k] = num(e.props[k].name);
    }
  }
  std::string extra;
  if (in >> extra) throw InputError(c.source, row.line, e.name, "more values than the header declares", l);
  return row;
}

Row read_binary_row(BinReader& br, const Element& e, const std::string& where, int list_index) {
  Row row;
  row.scalars.assign(e.props.size(), 0.0);
  for (size_t k = 0; k < e.props.size(); ++k) {
    if (e.props[k].list) {
      const double n = br.read(e.props[k].count_type, where);
      if (n < 0 || n > 1000) throw InputError(br.path, 0, where, "bad list count", fmt::format("{}", n));
      std::vector<double> vals;
      for (int q = 0; q < int(n); ++q) vals.push_back(br.read(e.props[k].type, where));
      if (int(k) == list_index) row.list = vals;
    } else {
      row.scalars[k] = br.read(e.props[k].type, where);
    }
  }
  return row;
}

int scalar_index(const Element& e, const char* name) {
  for (size_t k = 0; k < e.props.size(); ++k)
    if (!e.props[k].list && e.props[k].name == name) return int(k);
  return -1;
}

int face_list_index(const Element& e) {
  for (size_t k = 0; k < e.props.size(); ++k)
    if (e.props[k].list && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index")) return int(k);
  return -1;
}

void add_face(TriMesh& m, const Row& row, const std::string& source, const std::string& field) {
  if (row.list.size() < 3) throw InputError(source, row.line, field, "a face needs at least 3 vertex indices");
  for (double v : row.list)
    if (v < 0 || v != std::floor(v) || v >= static_cast<double>(m.vertices_m.size()) + 0.5)
      throw InputError(source, row.line, field,
                       fmt::format("vertex index out of range ({} vertices)", m.vertices_m.size()),
                       fmt::format("{}", v));
  for (size_t q = 1; q + 1 < row.list.size(); ++q)
    m.triangles.push_back({int(row.list[0]), int(row.list[q]), int(row.list[q + 1])});
}

}  // namespace

MeshData parse_ply(const std::string& data, const std::string& source) {
  Cursor c{data, source};
  const Header h = parse_header(c);
  MeshData out;
  TriMesh& m = out.mesh;
  bool have_vertex = false;
  const bool ascii = h.format == "ascii";
  BinReader br{data, c.pos, h.format == "binary_big_endian", source};
  for (const Element& e : h.elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    const int ix = scalar_index(e, "x"), iy = scalar_index(e, "y"), iz = scalar_index(e, "z");
    const int inx = scalar_index(e, "nx"), iny = scalar_index(e, "ny"), inz = scalar_index(e, "nz");
    const int iface = is_face ? face_list_index(e) : -1;
    if (is_vertex) {
      if (ix < 0 || iy < 0 || iz < 0)
        throw InputError(source, e.line, "vertex", "vertex element needs x, y and z properties");
      have_vertex = true;
      if (e.count > 200000000) throw InputError(source, e.line, "vertex", "too many vertices", std::to_string(e.count));
      m.vertices_m.reserve(static_cast<size_t>(e.count));
    }
    if (is_face && iface < 0) throw InputError(source, e.line, "face", "face element needs a vertex_indices list");
    const bool normals = is_vertex && inx >= 0 && iny >= 0 && inz >= 0;
    for (long long r = 0; r < e.count; ++r) {
      const std::string where = fmt::format("{} {}", e.name, r);
      const Row row = ascii ? read_ascii_row(c, e, r, iface) : read_binary_row(br, e, where, iface);
      const std::string field = ascii ? e.name : where;
      if (is_vertex) {
        const Vec3 p(row.scalars[ix], row.scalars[iy], row.scalars[iz]);
        if (!p.allFinite())
          throw InputError(source, row.line, field, "vertex coordinate is not finite (NaN or inf)",
                           fmt::format("{} {} {}", p.x(), p.y(), p.z()));
        m.vertices_m.push_back(p);
        if (normals) out.normals.emplace_back(row.scalars[inx], row.scalars[iny], row.scalars[inz]);
      } else if (is_face) {
        add_face(m, row, source, field);
      }
    }
  }
  if (!have_vertex) throw InputError(source, c.line_no, "vertex", "the PLY file has no vertex element");
  return out;
}

namespace {
template <typename T>
void put(std::string& s, T v) {
  static_assert(std::endian::native == std::endian::little, "format_ply writes little-endian");
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
}  // namespace

std::string format_ply(const TriMesh& m, const MeshWriteOptions& o) {
  const bool with_n = !o.normals.empty();
  MB_DEMAND(!with_n || o.normals.size() == m.vertices_m.size(), "one normal per vertex");
  std::string s = fmt::format("ply\nformat {} 1.0\n", o.binary ? "binary_little_endian" : "ascii");
  for (const auto& c : o.comments) s += "comment " + c + "\n";
  s += fmt::format("element vertex {}\nproperty double x\nproperty double y\nproperty double z\n", m.vertices_m.size());
  if (with_n) {
    const char* t = o.float_normals ? "float" : "double";
    s += fmt::format("property {0} nx\nproperty {0} ny\nproperty {0} nz\n", t);
  }
  if (!m.triangles.empty())
    s += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", m.triangles.size());
  s += "end_header\n";
  if (!o.binary) {
    for (size_t i = 0; i < m.vertices_m.size(); ++i) {
      const Vec3& v = m.vertices_m[i];
      s += fmt::format("{} {} {}", v.x(), v.y(), v.z());
      if (with_n && o.float_normals)
        s += fmt::format(" {} {} {}", float(o.normals[i].x()), float(o.normals[i].y()), float(o.normals[i].z()));
      else if (with_n)
        s += fmt::format(" {} {} {}", o.normals[i].x(), o.normals[i].y(), o.normals[i].z());
      s += '\n';
    }
    for (const auto& t : m.triangles) s += fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
    return s;
  }
  s.reserve(s.size() + m.vertices_m.size() * 48 + m.triangles.size() * 13);
  for (size_t i = 0; i < m.vertices_m.size(); ++i) {
    for (int a = 0; a < 3; ++a) put<double>(s, m.vertices_m[i][a]);
    if (with_n)
      for (int a = 0; a < 3; ++a)
        o.float_normals ? put<float>(s, float(o.normals[i][a])) : put<double>(s, o.normals[i][a]);
  }
  for (const auto& t : m.triangles) {
    put<unsigned char>(s, 3);
    for (int a = 0; a < 3; ++a) put<int32_t>(s, t[a]);
  }
  return s;
}

}  // namespace metrobot::mesh_formats
