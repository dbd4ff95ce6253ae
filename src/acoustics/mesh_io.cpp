// Measurement-mesh files: the core readers and writers (core/mesh_io.hpp),
// with the element kind a mesh was made for recorded in the file and the
// acoustic mesh check (watertight, no duplicate nodes) on reading.
#include <optional>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mesh_io.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot::acoustics {

namespace {

std::string element_marker(ElementKind kind) { return std::string("metrobot elements ") + to_string(kind); }

/// PLY and Medit: comments; Gmsh: the triangles' physical name.
MeshWriteOptions write_options(MeshFormat f, std::optional<ElementKind> kind) {
  MeshWriteOptions o;
  if (f == MeshFormat::Ply) o.comments.push_back("metrobot measurement mesh, metres, robot base frame");
  if (kind && f == MeshFormat::Gmsh) {
    o.name = element_marker(*kind);
    o.gmsh_physical_name = true;
  } else if (kind) {
    o.comments.push_back(element_marker(*kind));
  }
  return o;
}

TriMesh parse_checked(const std::string& text, const std::string& source, MeshFormat f) {
  TriMesh m = parse_mesh(text, source, f).mesh;
  check_mesh(m, source);
  return m;
}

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
  return format_mesh(m, MeshFormat::Gmsh, write_options(MeshFormat::Gmsh, kind));
}
TriMesh parse_gmsh(const std::string& text, const std::string& source) {
  return parse_checked(text, source, MeshFormat::Gmsh);
}
std::string format_ply(const TriMesh& m, std::optional<ElementKind> kind) {
  return format_mesh(m, MeshFormat::Ply, write_options(MeshFormat::Ply, kind));
}
TriMesh parse_ply(const std::string& text, const std::string& source) {
  return parse_checked(text, source, MeshFormat::Ply);
}
std::string format_medit(const TriMesh& m, std::optional<ElementKind> kind) {
  return format_mesh(m, MeshFormat::Medit, write_options(MeshFormat::Medit, kind));
}
TriMesh parse_medit(const std::string& text, const std::string& source) {
  return parse_checked(text, source, MeshFormat::Medit);
}

TriMesh read_mesh(const std::string& path, std::optional<ElementKind>* declared) {
  const MeshFormat f = mesh_format_from_path(path, "mesh_path");
  const std::string text = read_text_file(path);
  if (declared) *declared = declared_element_kind(text);
  return parse_checked(text, path, f);
}

std::string format_mesh_for_path(const TriMesh& mesh, const std::string& path, std::optional<ElementKind> kind) {
  const std::string e = lower_extension(path);
  if (e != ".msh" && e != ".ply" && e != ".mesh")
    throw InputError("", 0, "output_path", "unknown mesh format (extension .msh, .ply or .mesh)", path);
  const MeshFormat f = mesh_format_from_path(path, "output_path");
  return format_mesh(mesh, f, write_options(f, kind));
}

}  // namespace metrobot::acoustics
