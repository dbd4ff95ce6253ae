#include "metrobot/planning/environment.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <type_traits>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "config_lines.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mesh_io.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace fs = std::filesystem;

namespace metrobot::plan {

const char* to_string(CellObject::Type t) {
  switch (t) {
    case CellObject::Type::Box:
      return "box";
    case CellObject::Type::Sphere:
      return "sphere";
    case CellObject::Type::Cylinder:
      return "cylinder";
    case CellObject::Type::Mesh:
      return "mesh";
    case CellObject::Type::Border:
      return "border";
  }
  return "?";
}

TriMesh load_mesh(const std::string& path, const std::string& field) {
  TriMesh m = welded(read_mesh_file(path, field).mesh);
  if (m.triangles.empty()) throw InputError(path, 0, field, "mesh has no triangles");
  return m;
}

namespace {

Iso3 pose_of(const std::vector<double>& v, const std::string& src, int line, const std::string& field) {
  if (v.size() != 6) throw InputError(src, line, field, "expected [x, y, z, roll, pitch, yaw] (m, rad)");
  for (int i = 0; i < 3; ++i)
    if (std::abs(v[i]) > 100) throw InputError(src, line, field, "position beyond 100 m: units must be metres");
  return make_transform(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]));
}

CellObject::Type type_of(const std::string& t, const std::string& src, int line, const std::string& field) {
  for (auto type : {CellObject::Type::Box, CellObject::Type::Sphere, CellObject::Type::Cylinder, CellObject::Type::Mesh,
                    CellObject::Type::Border})
    if (t == to_string(type)) return type;
  throw InputError(src, line, field, "unknown object type (box, sphere, cylinder, mesh, border)", t);
}

/// What the checks after the reader need: its lines, the file, the mesh folder.
struct CellReading {
  const config::YamlReader& reader;
  const std::string& src;
  const std::string& base_dir;
  int line(const std::string& field) const { return detail::line_near(reader, field, 1); }
};

void load_object_mesh(CellObject& c, const CellObjectConfig& o, const std::string& f, const CellReading& in) {
  if (o.file.empty()) throw InputError(in.src, in.line(f), f + ".file", "a mesh object needs a file");
  fs::path p = o.file;
  if (p.is_relative()) p = fs::path(in.base_dir) / p;
  c.file = p.string();
  try {
    c.mesh = load_mesh(c.file, f + ".file");
  } catch (const InputError& e) {
    throw InputError(in.src, in.line(f + ".file"), f + ".file", e.message(), c.file);
  }
  const std::vector<double>& sz = o.size;
  Vec3 scale = Vec3::Ones();
  if (sz.size() == 1)
    scale.setConstant(sz[0]);
  else if (sz.size() == 3)
    scale = Vec3(sz[0], sz[1], sz[2]);
  else if (!sz.empty())
    throw InputError(in.src, in.line(f + ".size"), f + ".size", "mesh scale is [s] or [sx, sy, sz]");
  for (auto& v : c.mesh.vertices_m) v = v.cwiseProduct(scale);
  c.size = scale;
}

/// The checked object `i` (with its mesh loaded), InputError naming objects[i].<key> and its line.
CellObject make_object(const CellObjectConfig& o, size_t i, const CellReading& in) {
  const std::string f = fmt::format("objects[{}]", i);
  CellObject c;
  c.source_line = in.line(f);
  c.name = o.name.empty() ? fmt::format("object{}", i) : o.name;
  if (o.type.empty())
    throw InputError(in.src, in.line(f), f + ".type", "missing (box, sphere, cylinder, mesh, border)");
  c.type = type_of(o.type, in.src, in.line(f + ".type"), f + ".type");
  if (o.pose.empty()) throw InputError(in.src, in.line(f), f + ".pose", "missing [x, y, z, roll, pitch, yaw]");
  c.pose = pose_of(o.pose, in.src, in.line(f + ".pose"), f + ".pose");
  const std::vector<double>& sz = o.size;
  const int need = c.type == CellObject::Type::Box        ? 3
                   : c.type == CellObject::Type::Sphere   ? 1
                   : c.type == CellObject::Type::Cylinder ? 2
                                                          : 0;
  if (need > 0 && int(sz.size()) != need)
    throw InputError(in.src, in.line(f + ".size"), f + ".size",
                     fmt::format("a {} needs {} size value(s)", o.type, need));
  for (double s : sz)
    if (!(s > 0))
      throw InputError(in.src, in.line(f + ".size"), f + ".size", "sizes must be positive (m)", fmt::format("{}", s));
  for (size_t k = 0; k < sz.size() && k < 3; ++k) c.size[k] = sz[k];
  if (c.type == CellObject::Type::Mesh) load_object_mesh(c, o, f, in);
  c.collision = o.collision;
  c.allowed_base_contact = o.allowed_base_contact;
  return c;
}

StudiedObject make_studied(const CellConfig& c, const CellReading& in) {
  StudiedObject s;
  if (c.studied_pose.empty()) throw InputError(in.src, in.line("studied_object"), "studied_object.pose", "missing");
  s.pose = pose_of(c.studied_pose, in.src, in.line("studied_object.pose"), "studied_object.pose");
  if (!c.studied_size.empty()) {
    std::vector<double> sz = c.studied_size;
    const int line = in.line("studied_object.size");
    if (sz.size() == 1) sz = {sz[0], sz[0], sz[0]};
    if (sz.size() != 3) throw InputError(in.src, line, "studied_object.size", "expected [sx, sy, sz] or [d]");
    for (double v : sz)
      if (!(v > 0)) throw InputError(in.src, line, "studied_object.size", "sizes must be positive");
    s.size = Vec3(sz[0], sz[1], sz[2]);
  }
  s.defined = true;
  return s;
}

}  // namespace

template <class A>
void CellObjectConfig::serialize(A& a) {
  a("name", name, "object name (default object<i>)");
  a("type", type, "box, sphere, cylinder, mesh or border (required)");
  a("pose", pose, "[x, y, z, roll, pitch, yaw] in the robot base frame (m, rad; required)");
  a("size", size, "box [x, y, z] extents; sphere [r]; cylinder [r, length]; mesh scale [s] or [sx, sy, sz]");
  a("file", file, "mesh file (STL/OBJ/PLY/MSH/MESH), relative to the YAML file");
  a("collision", collision, "collides with the robot");
  a("allowed_base_contact", allowed_base_contact, "the robot base may touch it (the table it stands on)");
}

template <class A>
void CellConfig::serialize(A& a) {
  a.list("objects", objects, "obstacles: primitives, meshes and borders");
  if (std::is_same_v<A, config::YamlWriter> && !studied_defined) return;  // absent: not written
  a.section("studied_object", [&] {
    a("pose", studied_pose, "[x, y, z, roll, pitch, yaw] (m, rad; required in the section)");
    a("size", studied_size, "bounding box extents [sx, sy, sz] or [d] (m)");
  });
}

template void CellObjectConfig::serialize(config::YamlReader&);
template void CellObjectConfig::serialize(config::YamlWriter&);
template void CellObjectConfig::serialize(config::KeyLister&);
template void CellConfig::serialize(config::YamlReader&);
template void CellConfig::serialize(config::YamlWriter&);
template void CellConfig::serialize(config::KeyLister&);

Environment Environment::from_yaml_file(const std::string& path) {
  return from_yaml_string(read_text_file(path), path, fs::path(path).parent_path().string());
}

Environment Environment::from_yaml_string(const std::string& text, const std::string& src,
                                          const std::string& base_dir) {
  YAML::Node root = parse_yaml(text, src);
  // yaml-cpp exceptions (a scalar where a mapping is expected...) -> InputError with file:line:key
  return read_yaml_checked(root, src, [&]() -> Environment {
    Environment env;
    env.source = src;
    if (root.IsNull()) return env;
    if (!root.IsMap()) throw InputError(src, 1, "", "expected a mapping with 'objects' and 'studied_object'");
    config::YamlReader r(root, src);
    env.config.serialize(r);
    r.finish();
    env.config.studied_defined = r.line_of("studied_object") != 0;
    const CellReading in{r, src, base_dir};
    for (size_t i = 0; i < env.config.objects.size(); ++i)
      env.objects.push_back(make_object(env.config.objects[i], i, in));
    if (env.config.studied_defined) env.studied = make_studied(env.config, in);
    return env;
  });
}

std::string Environment::to_yaml() const { return config::write_config(config); }

}  // namespace metrobot::plan
