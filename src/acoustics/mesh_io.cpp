// Gmsh MSH 2.2, ASCII PLY and Medit .mesh readers and writers.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

namespace metrobot::acoustics {

namespace {

struct Lines {
  std::vector<std::string> lines;
  size_t pos = 0;
  std::string source;
  Lines(const std::string& text, std::string src) : source(std::move(src)) {
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l)) {
      if (!l.empty() && l.back() == '\r') l.pop_back();
      lines.push_back(l);
    }
  }
  bool done() const { return pos >= lines.size(); }
  int line() const { return static_cast<int>(pos); }  // 1-based number of the line last returned
  std::string next(const std::string& what) {
    if (done()) throw InputError(source, static_cast<int>(lines.size()), what, "unexpected end of file, expected " + what);
    return lines[pos++];
  }
};

std::string trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

template <typename T>
std::vector<T> numbers(const std::string& l, Lines& L, const std::string& field, size_t min_count) {
  std::istringstream in(l);
  std::vector<T> v;
  std::string tok;
  while (in >> tok) {
    std::istringstream t(tok);
    T x;
    if (!(t >> x) || !t.eof()) throw InputError(L.source, L.line(), field, "not a number", tok);
    if constexpr (std::is_floating_point_v<T>)
      if (!std::isfinite(x)) throw InputError(L.source, L.line(), field, "not a finite number", tok);
    v.push_back(x);
  }
  if (v.size() < min_count)
    throw InputError(L.source, L.line(), field, fmt::format("expected at least {} numbers", min_count), l);
  return v;
}

}  // namespace

namespace {
std::string element_marker(ElementKind kind) { return std::string("metrobot elements ") + to_string(kind); }
}  // namespace

std::optional<ElementKind> declared_element_kind(const std::string& text) {
  // Written by the writers below: a PLY / Medit comment, a Gmsh physical name.
  const std::string key = "metrobot elements P";
  const auto at = text.find(key);
  if (at == std::string::npos || at + key.size() >= text.size()) return std::nullopt;
  const char c = text[at + key.size()];
  if (c == '0') return ElementKind::P0;
  if (c == '1') return ElementKind::P1;
  return std::nullopt;
}

std::string format_gmsh(const TriMesh& m, std::optional<ElementKind> kind) {
  std::string s = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
  // The triangles' physical group 1 carries the element kind the points were made for.
  if (kind) s += "$PhysicalNames\n1\n2 1 \"" + element_marker(*kind) + "\"\n$EndPhysicalNames\n";
  s += "$Nodes\n";
  s += fmt::format("{}\n", m.vertices_m.size());
  for (size_t i = 0; i < m.vertices_m.size(); ++i)
    s += fmt::format("{} {} {} {}\n", i + 1, m.vertices_m[i].x(), m.vertices_m[i].y(), m.vertices_m[i].z());
  s += fmt::format("$EndNodes\n$Elements\n{}\n", m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t)
    s += fmt::format("{} 2 2 1 1 {} {} {}\n", t + 1, m.triangles[t][0] + 1, m.triangles[t][1] + 1, m.triangles[t][2] + 1);
  s += "$EndElements\n";
  return s;
}

TriMesh parse_gmsh(const std::string& text, const std::string& source) {
  Lines L(text, source);
  TriMesh m;
  std::map<long, int> node_index;
  bool have_format = false, have_nodes = false, have_elements = false;
  while (!L.done()) {
    const std::string sec = trim(L.next("section"));
    if (sec.empty()) continue;
    if (sec == "$MeshFormat") {
      auto v = numbers<double>(L.next("format"), L, "$MeshFormat", 3);
      if (v[0] < 2.0 || v[0] >= 3.0)
        throw InputError(source, L.line(), "$MeshFormat", "only Gmsh MSH 2.x is read (save as version 2 ASCII)",
                         fmt::format("{}", v[0]));
      if (v[1] != 0) throw InputError(source, L.line(), "$MeshFormat", "binary MSH is not read (save as ASCII)");
      have_format = true;
    } else if (sec == "$Nodes") {
      const long n = numbers<long>(L.next("node count"), L, "$Nodes", 1)[0];
      for (long i = 0; i < n; ++i) {
        auto v = numbers<double>(L.next("node"), L, "$Nodes", 4);
        const long id = static_cast<long>(v[0]);
        if (!node_index.emplace(id, static_cast<int>(m.vertices_m.size())).second)
          throw InputError(source, L.line(), "$Nodes", fmt::format("node id {} appears twice", id));
        m.vertices_m.emplace_back(v[1], v[2], v[3]);
      }
      have_nodes = true;
    } else if (sec == "$Elements") {
      const long n = numbers<long>(L.next("element count"), L, "$Elements", 1)[0];
      for (long i = 0; i < n; ++i) {
        auto v = numbers<long>(L.next("element"), L, "$Elements", 3);
        const long type = v[1], ntags = v[2];
        const size_t first = 3 + static_cast<size_t>(ntags);
        if (type == 15 || type == 1) continue;  // points, lines (boundaries of a surface model)
        if (type != 2)
          throw InputError(source, L.line(), "$Elements",
                           fmt::format("element type {} is not a 3-node triangle (type 2)", type));
        if (v.size() != first + 3)
          throw InputError(source, L.line(), "$Elements", "triangle needs 3 node ids after its tags");
        std::array<int, 3> t{};
        for (int q = 0; q < 3; ++q) {
          auto it = node_index.find(v[first + q]);
          if (it == node_index.end())
            throw InputError(source, L.line(), "$Elements", fmt::format("unknown node id {}", v[first + q]));
          t[q] = it->second;
        }
        m.triangles.push_back(t);
      }
      have_elements = true;
    } else if (sec.rfind("$End", 0) == 0) {
      continue;
    } else if (sec[0] == '$') {  // other sections ($PhysicalNames, ...): skip to their end
      const std::string end = "$End" + sec.substr(1);
      while (trim(L.next(end)) != end) {
      }
    }
  }
  if (!have_format) throw InputError(source, 1, "$MeshFormat", "not a Gmsh mesh (no $MeshFormat section)");
  if (!have_nodes) throw InputError(source, 0, "$Nodes", "no $Nodes section");
  if (!have_elements) throw InputError(source, 0, "$Elements", "no $Elements section");
  check_mesh(m, source);
  return m;
}

std::string format_ply(const TriMesh& m, std::optional<ElementKind> kind) {
  std::string s = fmt::format(
      "ply\nformat ascii 1.0\ncomment metrobot measurement mesh, metres, robot base frame\n{}"
      "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n"
      "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
      kind ? "comment " + element_marker(*kind) + "\n" : std::string(), m.vertices_m.size(), m.triangles.size());
  for (const auto& v : m.vertices_m) s += fmt::format("{} {} {}\n", v.x(), v.y(), v.z());
  for (const auto& t : m.triangles) s += fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
  return s;
}

TriMesh parse_ply(const std::string& text, const std::string& source) {
  Lines L(text, source);
  if (trim(L.next("ply")) != "ply") throw InputError(source, 1, "ply", "not a PLY file (first line must be 'ply')");
  long nv = -1, nf = -1;
  std::string current;
  std::vector<std::string> vprops;
  bool face_list = false;
  for (;;) {
    std::istringstream in(L.next("end_header"));
    std::string kw;
    in >> kw;
    if (kw == "end_header") break;
    if (kw == "comment" || kw == "obj_info" || kw.empty()) continue;
    if (kw == "format") {
      std::string f;
      in >> f;
      if (f != "ascii") throw InputError(source, L.line(), "format", "only ASCII PLY is read", f);
    } else if (kw == "element") {
      long n = -1;
      in >> current >> n;
      if (n < 0) throw InputError(source, L.line(), "element", "bad element count");
      if (current == "vertex") nv = n;
      else if (current == "face") nf = n;
    } else if (kw == "property") {
      std::string type;
      in >> type;
      if (current == "vertex") {
        if (type == "list") throw InputError(source, L.line(), "property", "list property on vertices is not read");
        std::string name;
        in >> name;
        vprops.push_back(name);
      } else if (current == "face") {
        if (type == "list") face_list = true;
        else throw InputError(source, L.line(), "property", "face properties other than the index list are not read");
      }
    }
  }
  if (nv < 0) throw InputError(source, L.line(), "element vertex", "no vertex element");
  if (nf < 0 || !face_list) throw InputError(source, L.line(), "element face", "no face element with an index list");
  int ix = -1, iy = -1, iz = -1;
  for (size_t i = 0; i < vprops.size(); ++i) {
    if (vprops[i] == "x") ix = static_cast<int>(i);
    if (vprops[i] == "y") iy = static_cast<int>(i);
    if (vprops[i] == "z") iz = static_cast<int>(i);
  }
  if (ix < 0 || iy < 0 || iz < 0) throw InputError(source, L.line(), "property", "vertex needs x, y and z");
  TriMesh m;
  for (long i = 0; i < nv; ++i) {
    auto v = numbers<double>(L.next("vertex"), L, "vertex", vprops.size());
    m.vertices_m.emplace_back(v[ix], v[iy], v[iz]);
  }
  for (long i = 0; i < nf; ++i) {
    auto v = numbers<long>(L.next("face"), L, "face", 1);
    if (v[0] < 3 || v.size() != static_cast<size_t>(v[0]) + 1)
      throw InputError(source, L.line(), "face", "face needs a count >= 3 followed by that many indices");
    for (long q = 1; q + 1 < v[0]; ++q)  // fan-triangulate polygons
      m.triangles.push_back({static_cast<int>(v[1]), static_cast<int>(v[q + 1]), static_cast<int>(v[q + 2])});
  }
  check_mesh(m, source);
  return m;
}

std::string format_medit(const TriMesh& m, std::optional<ElementKind> kind) {
  std::string s = fmt::format("MeshVersionFormatted 2\n{}Dimension 3\nVertices\n{}\n",
                              kind ? "# " + element_marker(*kind) + "\n" : std::string(), m.vertices_m.size());
  for (const auto& v : m.vertices_m) s += fmt::format("{} {} {} 0\n", v.x(), v.y(), v.z());
  s += fmt::format("Triangles\n{}\n", m.triangles.size());
  for (const auto& t : m.triangles) s += fmt::format("{} {} {} 0\n", t[0] + 1, t[1] + 1, t[2] + 1);
  s += "End\n";
  return s;
}


TriMesh parse_medit(const std::string& text, const std::string& source) {
  // Token stream with line numbers; '#' starts a comment to the end of the line.
  struct Tok {
    std::string s;
    int line;
  };
  std::vector<Tok> toks;
  {
    std::istringstream in(text);
    std::string l;
    int ln = 0;
    while (std::getline(in, l)) {
      ++ln;
      const auto hash = l.find('#');
      if (hash != std::string::npos) l.erase(hash);
      std::istringstream ls(l);
      std::string t;
      while (ls >> t) toks.push_back({t, ln});
    }
  }
  size_t pos = 0;
  const int last_line = toks.empty() ? 0 : toks.back().line;
  auto next = [&](const std::string& what) -> const Tok& {
    if (pos >= toks.size()) throw InputError(source, last_line, what, "unexpected end of file, expected " + what);
    return toks[pos++];
  };
  auto integer = [&](const std::string& what) {
    const Tok& t = next(what);
    size_t used = 0;
    long v = 0;
    try {
      v = std::stol(t.s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != t.s.size()) throw InputError(source, t.line, what, "not an integer", t.s);
    return v;
  };
  auto real = [&](const std::string& what) {
    const Tok& t = next(what);
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(t.s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != t.s.size() || !std::isfinite(v)) throw InputError(source, t.line, what, "not a finite number", t.s);
    return v;
  };
  auto count_of = [&](const std::string& what) {
    const int line = pos < toks.size() ? toks[pos].line : last_line;
    const long n = integer(what + " count");
    if (n < 0 || n > 100000000) throw InputError(source, line, what, "bad count", std::to_string(n));
    return n;
  };
  // Sections skipped with their number of integers / reals per entry.
  const std::map<std::string, int> skip = {{"Edges", 3},           {"Corners", 1},        {"Ridges", 1},
                                           {"RequiredVertices", 1}, {"RequiredEdges", 1},  {"Tetrahedra", 5},
                                           {"Normals", 3},         {"NormalAtVertices", 2}, {"Tangents", 3},
                                           {"TangentAtVertices", 2}, {"Prisms", 7},         {"Hexahedra", 9}};
  TriMesh m;
  bool have_version = false, have_vertices = false, have_triangles = false;
  while (pos < toks.size()) {
    const Tok kw = next("keyword");
    if (kw.s == "MeshVersionFormatted") {
      (void)integer("MeshVersionFormatted");
      have_version = true;
    } else if (kw.s == "Dimension") {
      const long d = integer("Dimension");
      if (d != 3) throw InputError(source, kw.line, "Dimension", "only 3-D surface meshes are read", std::to_string(d));
    } else if (kw.s == "Vertices") {
      const long n = count_of("Vertices");
      for (long i = 0; i < n; ++i) {
        const double x = real("Vertices"), y = real("Vertices"), z = real("Vertices");
        (void)integer("Vertices reference");
        m.vertices_m.emplace_back(x, y, z);
      }
      have_vertices = true;
    } else if (kw.s == "Triangles" || kw.s == "Quadrilaterals") {
      const int nv = kw.s == "Triangles" ? 3 : 4;
      const long n = count_of(kw.s);
      for (long i = 0; i < n; ++i) {
        std::array<int, 4> v{};
        int line = 0;
        for (int q = 0; q < nv; ++q) {
          line = pos < toks.size() ? toks[pos].line : last_line;
          const long id = integer(kw.s);
          if (id < 1 || id > static_cast<long>(m.vertices_m.size()))
            throw InputError(source, line, kw.s,
                             fmt::format("vertex {} out of range 1..{} (Vertices must come first)", id,
                                         m.vertices_m.size()));
          v[q] = static_cast<int>(id - 1);
        }
        (void)integer(kw.s + " reference");
        m.triangles.push_back({v[0], v[1], v[2]});
        if (nv == 4) m.triangles.push_back({v[0], v[2], v[3]});
      }
      have_triangles = true;
    } else if (kw.s == "End") {
      break;
    } else if (auto it = skip.find(kw.s); it != skip.end()) {
      const long n = count_of(kw.s);
      for (long i = 0; i < n * it->second; ++i) (void)next(kw.s);
    } else {
      throw InputError(source, kw.line, "keyword", "unknown Medit keyword", kw.s);
    }
  }
  if (!have_version) throw InputError(source, 1, "MeshVersionFormatted", "not a Medit mesh (no MeshVersionFormatted)");
  if (!have_vertices) throw InputError(source, 0, "Vertices", "no Vertices section");
  if (!have_triangles) throw InputError(source, 0, "Triangles", "no Triangles section");
  check_mesh(m, source);
  return m;
}

namespace {
std::string extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string e = path.substr(dot);
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}
}  // namespace

TriMesh read_mesh(const std::string& path, std::optional<ElementKind>* declared) {
  const std::string e = extension(path);
  if (e != ".msh" && e != ".ply" && e != ".mesh")
    throw InputError(path, 0, "--mesh", "unknown mesh format (extension .msh, .ply or .mesh)", e);
  const std::string text = read_text_file(path);
  if (declared) *declared = declared_element_kind(text);
  if (e == ".msh") return parse_gmsh(text, path);
  if (e == ".ply") return parse_ply(text, path);
  return parse_medit(text, path);
}

std::string format_mesh_for_path(const TriMesh& mesh, const std::string& path, std::optional<ElementKind> kind) {
  const std::string e = extension(path);
  if (e == ".msh") return format_gmsh(mesh, kind);
  if (e == ".ply") return format_ply(mesh, kind);
  if (e == ".mesh") return format_medit(mesh, kind);
  throw InputError("", 0, "--output", "unknown mesh format (extension .msh, .ply or .mesh)", path);
}

}  // namespace metrobot::acoustics
