#include "metrobot/planning/tool.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mesh_io.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace fs = std::filesystem;

namespace metrobot::plan {
namespace {

std::vector<Vec3> vertex_normals(const TriMesh& m) {
  std::vector<Vec3> n(m.vertices_m.size(), Vec3::Zero());
  for (const auto& t : m.triangles) {
    const Vec3 fn = (m.vertices_m[t[1]] - m.vertices_m[t[0]]).cross(m.vertices_m[t[2]] - m.vertices_m[t[0]]);
    if (fn.norm() < 1e-300) continue;
    for (int j = 0; j < 3; ++j) {
      const Vec3 e1 = m.vertices_m[t[(j + 1) % 3]] - m.vertices_m[t[j]],
                 e2 = m.vertices_m[t[(j + 2) % 3]] - m.vertices_m[t[j]];
      n[t[j]] += std::atan2(e1.cross(e2).norm(), e1.dot(e2)) * fn.normalized();
    }
  }
  for (auto& v : n)
    if (v.norm() > 0) v.normalize();
  return n;
}

}  // namespace

ToolDescription ToolDescription::from_mesh(const std::string& path, const Iso3& tcp, double safety, double mass,
                                           const std::string& name, double scale) {
  if (!(safety >= 0 && safety < 0.5))
    throw InputError("", 0, "safety_distance_m", "must be in [0, 0.5) m", fmt::format("{}", safety));
  if (!(mass >= 0 && mass < 100)) throw InputError("", 0, "mass_kg", "must be in [0, 100) kg", fmt::format("{}", mass));
  if (!(scale > 0)) throw InputError("", 0, "scale", "must be positive");
  ToolDescription t;
  t.name = name;
  t.visual = load_mesh(path, "mesh_path");
  for (auto& v : t.visual.vertices_m) v *= scale;
  const double extent = (mesh_max(t.visual) - mesh_min(t.visual)).norm();
  if (extent > 3.0)
    throw InputError(path, 0, "mesh_path",
                     fmt::format("mesh is {:.1f} m across: units must be metres (scale 0.001 for mm)", extent));
  t.T_flange_tcp = tcp;
  t.safety_distance_m = safety;
  t.mass_kg = mass;
  // Grow every vertex along its (angle-weighted) normal by d / min cos, the
  // smallest offset that moves each adjacent face plane out by at least d
  // (a cube corner moves d*sqrt(3) along its diagonal); capped at 3d on
  // very sharp features. The normals' orientation is checked globally.
  t.collision = t.visual;
  auto n = vertex_normals(t.visual);
  Vec3 c = Vec3::Zero();
  for (const auto& v : t.visual.vertices_m) c += v;
  c /= double(t.visual.vertices_m.size());
  double out = 0;
  for (size_t i = 0; i < n.size(); ++i) out += n[i].dot(t.visual.vertices_m[i] - c);
  const double sign = out >= 0 ? 1.0 : -1.0;
  std::vector<double> min_cos(n.size(), 1.0);
  for (const auto& tr : t.visual.triangles) {
    Vec3 fn = (t.visual.vertices_m[tr[1]] - t.visual.vertices_m[tr[0]])
                  .cross(t.visual.vertices_m[tr[2]] - t.visual.vertices_m[tr[0]]);
    if (fn.norm() < 1e-300) continue;
    fn.normalize();
    for (int j = 0; j < 3; ++j) min_cos[tr[j]] = std::min(min_cos[tr[j]], n[tr[j]].dot(fn));
  }
  for (size_t i = 0; i < n.size(); ++i)
    t.collision.vertices_m[i] += sign * safety / std::max(min_cos[i], 1.0 / 3.0) * n[i];
  return t;
}

std::string stl_text(const TriMesh& m, const std::string& name) {
  MeshWriteOptions o;
  o.name = name;
  return format_mesh(m, MeshFormat::Stl, o);
}

template <class A>
void ToolConfig::serialize(A& a) {
  a.required("name", name, "tool name (its link in the URDF: <name>, <name>_tcp)");
  a.required("visual", visual, "visual mesh file in the flange frame (m), relative to the tool folder");
  a.required("collision", collision, "collision mesh file (the visual grown by the safety distance)");
  a.required("tcp", tcp, "TCP pose in the flange frame [x, y, z, roll, pitch, yaw] (m, rad)");
  a.required("safety_distance", safety_distance, "collision mesh growth along the vertex normals (m), [0, 0.5)");
  a.required("mass", mass, "kg, [0, 100)");
}

template void ToolConfig::serialize(config::YamlReader&);
template void ToolConfig::serialize(config::YamlWriter&);
template void ToolConfig::serialize(config::KeyLister&);

ToolConfig ToolDescription::config() const {
  ToolConfig c;
  c.name = name;
  const Vec3 p = T_flange_tcp.translation();
  const Vec3 rpy = matrix_to_rpy(T_flange_tcp.linear());
  c.tcp = {p.x(), p.y(), p.z(), rpy.x(), rpy.y(), rpy.z()};
  c.safety_distance = safety_distance_m;
  c.mass = mass_kg;
  return c;
}

std::string ToolDescription::yaml() const {
  return "# metrobot tool: meshes in the flange frame (m); TCP pose in the flange frame [x, y, z, roll, pitch, yaw]\n" +
         config::write_config(config());
}

ToolConfig ToolDescription::read_config(const std::string& text, const std::string& path) {
  const YAML::Node y = parse_yaml(text, path);
  return read_yaml_checked(y, path, [&] {
    if (!y.IsMap())
      throw InputError(path, 1, "", "expected a mapping (name, visual, collision, tcp, safety_distance, mass)");
    config::YamlReader r(y, path);
    ToolConfig c;
    c.serialize(r);
    r.finish();
    if (c.tcp.size() != 6) throw InputError(path, r.line_of("tcp"), "tcp", "expected 6 numbers");
    const auto range = [&](const char* key, double v, double lo, double hi) {
      if (!(v >= lo && v < hi))
        throw InputError(path, r.line_of(key), key, fmt::format("must be in [{}, {})", lo, hi), fmt::format("{}", v));
    };
    range("safety_distance", c.safety_distance, 0.0, 0.5);
    range("mass", c.mass, 0.0, 100.0);
    return c;
  });
}

ToolDescription ToolDescription::load(const std::string& dir) {
  const std::string path = (fs::path(dir) / "tool.yaml").string();
  const ToolConfig c = read_config(read_text_file(path), path);
  ToolDescription t;
  t.dir = dir;
  t.name = c.name;
  t.T_flange_tcp = make_transform(Vec3(c.tcp[0], c.tcp[1], c.tcp[2]), Vec3(c.tcp[3], c.tcp[4], c.tcp[5]));
  t.safety_distance_m = c.safety_distance;
  t.mass_kg = c.mass;
  t.visual = load_mesh((fs::path(dir) / c.visual).string(), "visual");
  t.collision = load_mesh((fs::path(dir) / c.collision).string(), "collision");
  return t;
}

ToolGeometry ToolDescription::geometry() const {
  ToolGeometry g;
  g.name = name;
  g.mesh = collision;
  return g;
}

std::string robot_with_tool_urdf(const RobotModel& robot, const std::string& flange, const ToolDescription& t,
                                 const std::string& visual_uri, const std::string& collision_uri) {
  if (!robot.has_link(flange)) throw InputError(robot.source(), 0, "flange_link", "no such link in the URDF", flange);
  std::string xml = robot.urdf_text();
  const auto end = xml.rfind("</robot>");
  MB_DEMAND(end != std::string::npos, "URDF without </robot> parsed earlier");
  const Vec3 p = t.T_flange_tcp.translation(), rpy = matrix_to_rpy(t.T_flange_tcp.linear());
  const Vec3 c = 0.5 * (mesh_min(t.visual) + mesh_max(t.visual)), ext = mesh_max(t.visual) - mesh_min(t.visual);
  const double m = std::max(t.mass_kg, 1e-3);
  const std::string add = fmt::format(
      "  <!-- tool '{0}' attached by metrobot tool create (safety distance {1} m) -->\n"
      "  <link name=\"{0}\">\n"
      "    <visual><geometry><mesh filename=\"{2}\"/></geometry></visual>\n"
      "    <collision><geometry><mesh filename=\"{3}\"/></geometry></collision>\n"
      "    <inertial><origin xyz=\"{4:.9g} {5:.9g} {6:.9g}\"/><mass value=\"{7:.9g}\"/>"
      "<inertia ixx=\"{8:.9g}\" ixy=\"0\" ixz=\"0\" iyy=\"{9:.9g}\" iyz=\"0\" izz=\"{10:.9g}\"/></inertial>\n"
      "  </link>\n"
      "  <joint name=\"{0}_mount\" type=\"fixed\"><parent link=\"{11}\"/><child link=\"{0}\"/>"
      "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/></joint>\n"
      "  <link name=\"{0}_tcp\"/>\n"
      "  <joint name=\"{0}_tcp_joint\" type=\"fixed\"><parent link=\"{0}\"/><child link=\"{0}_tcp\"/>"
      "<origin xyz=\"{12} {13} {14}\" rpy=\"{15} {16} {17}\"/></joint>\n",
      t.name, t.safety_distance_m, visual_uri, collision_uri, c.x(), c.y(), c.z(), m,
      m * (ext.y() * ext.y() + ext.z() * ext.z()) / 12, m * (ext.x() * ext.x() + ext.z() * ext.z()) / 12,
      m * (ext.x() * ext.x() + ext.y() * ext.y()) / 12, flange, p.x(), p.y(), p.z(), rpy.x(), rpy.y(), rpy.z());
  return xml.substr(0, end) + add + xml.substr(end);
}

}  // namespace metrobot::plan
