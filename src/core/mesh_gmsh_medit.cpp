// Gmsh MSH 2.2 ASCII and Medit .mesh readers and writers (formerly in acoustics).
#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "mesh_formats.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot::mesh_formats {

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
    if (done())
      throw InputError(source, static_cast<int>(lines.size()), what, "unexpected end of file, expected " + what);
    return lines[pos++];
  }
};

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

std::string format_gmsh(const TriMesh& m, const MeshWriteOptions& o) {
  std::string s = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
  // The triangles are physical group 1; its name is written when asked for.
  if (o.gmsh_physical_name) s += "$PhysicalNames\n1\n2 1 \"" + o.name + "\"\n$EndPhysicalNames\n";
  s += "$Nodes\n";
  s += fmt::format("{}\n", m.vertices_m.size());
  for (size_t i = 0; i < m.vertices_m.size(); ++i)
    s += fmt::format("{} {} {} {}\n", i + 1, m.vertices_m[i].x(), m.vertices_m[i].y(), m.vertices_m[i].z());
  s += fmt::format("$EndNodes\n$Elements\n{}\n", m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t)
    s += fmt::format("{} 2 2 1 1 {} {} {}\n", t + 1, m.triangles[t][0] + 1, m.triangles[t][1] + 1,
                     m.triangles[t][2] + 1);
  s += "$EndElements\n";
  return s;
}

MeshData parse_gmsh(const std::string& text, const std::string& source) {
  Lines L(text, source);
  MeshData out;
  TriMesh& m = out.mesh;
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
  return out;
}

std::string format_medit(const TriMesh& m, const MeshWriteOptions& o) {
  std::string s = "MeshVersionFormatted 2\n";
  for (const auto& c : o.comments) s += "# " + c + "\n";
  s += fmt::format("Dimension 3\nVertices\n{}\n", m.vertices_m.size());
  for (const auto& v : m.vertices_m) s += fmt::format("{} {} {} 0\n", v.x(), v.y(), v.z());
  s += fmt::format("Triangles\n{}\n", m.triangles.size());
  for (const auto& t : m.triangles) s += fmt::format("{} {} {} 0\n", t[0] + 1, t[1] + 1, t[2] + 1);
  s += "End\n";
  return s;
}

MeshData parse_medit(const std::string& text, const std::string& source) {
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
  // std::stol / std::stod over the whole token; false when it is not one number.
  auto whole = [](const std::string& s, auto convert) {
    size_t used = 0;
    decltype(convert(s, &used)) v{};
    try {
      v = convert(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    return std::pair{used == s.size(), v};
  };
  auto integer = [&](const std::string& what) {
    const Tok& t = next(what);
    const auto [ok, v] = whole(t.s, [](const std::string& s, size_t* used) { return std::stol(s, used); });
    if (!ok) throw InputError(source, t.line, what, "not an integer", t.s);
    return v;
  };
  auto real = [&](const std::string& what) {
    const Tok& t = next(what);
    const auto [ok, v] = whole(t.s, [](const std::string& s, size_t* used) { return std::stod(s, used); });
    if (!ok || !std::isfinite(v)) throw InputError(source, t.line, what, "not a finite number", t.s);
    return v;
  };
  auto count_of = [&](const std::string& what) {
    const int line = pos < toks.size() ? toks[pos].line : last_line;
    const long n = integer(what + " count");
    if (n < 0 || n > 100000000) throw InputError(source, line, what, "bad count", std::to_string(n));
    return n;
  };
  // Sections skipped with their number of integers / reals per entry.
  const std::map<std::string, int> skip = {
      {"Edges", 3},         {"Corners", 1},           {"Ridges", 1},  {"RequiredVertices", 1},
      {"RequiredEdges", 1}, {"Tetrahedra", 5},        {"Normals", 3}, {"NormalAtVertices", 2},
      {"Tangents", 3},      {"TangentAtVertices", 2}, {"Prisms", 7},  {"Hexahedra", 9}};
  MeshData out;
  TriMesh& m = out.mesh;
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
            throw InputError(
                source, line, kw.s,
                fmt::format("vertex {} out of range 1..{} (Vertices must come first)", id, m.vertices_m.size()));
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
  return out;
}

}  // namespace metrobot::mesh_formats
