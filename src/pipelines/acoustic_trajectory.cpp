// The acoustic_mesh trajectory: a mesh and the probe poses on it.
#include "metrobot/pipelines/acoustic_trajectory.hpp"

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::pipelines {

using namespace metrobot::acoustics;
namespace fs = std::filesystem;

namespace {

void add_poses(AcousticTrajectory& a) {
  const auto pts = measurement_points(a.mesh, a.elements);
  for (size_t i = 0; i < pts.size(); ++i) {
    plan::MeasurementPose p;
    p.id = static_cast<int>(i);
    p.T_base_sensor = pts[i].T_base_probe;
    a.poses.push_back(p);
  }
  a.summary["elements"] = to_string(a.elements);
  a.summary["points"] = pts.size();
}

}  // namespace

AcousticTrajectory acoustic_sphere_trajectory(double diameter_m, double resolution_m, const Vec3& center,
                                              ElementKind elements) {
  GeodesicSphereOptions so;
  so.center_m = center;
  so.diameter_m = diameter_m;
  so.target_edge_m = resolution_m;
  so.validate();
  AcousticTrajectory a;
  a.elements = elements;
  int nu = 0;
  a.mesh = geodesic_sphere(so, &nu);
  a.summary["sphere"] = {{"diameter_m", so.diameter_m},
                         {"target_edge_m", so.target_edge_m},
                         {"frequency", nu},
                         {"center_m", {center.x(), center.y(), center.z()}}};
  add_poses(a);
  return a;
}

AcousticTrajectory acoustic_mesh_trajectory(TriMesh mesh, const std::string& name, ElementKind elements) {
  AcousticTrajectory a;
  a.elements = elements;
  a.mesh = std::move(mesh);
  a.summary["mesh"] = name;
  add_poses(a);
  return a;
}

namespace {
int line_of(const YAML::Node& n) { return n.Mark().line + 1; }
}  // namespace

AcousticTrajectory acoustic_trajectory(const YAML::Node& t, const std::string& path, const plan::Environment& env) {
  YAML::Node doc;
  doc["trajectory"] = t;  // the keys as the user wrote them: trajectory.KEY
  const auto c = config::read_config<AcousticMeshTrajectoryConfig>(doc, path);
  auto at = [&](const char* key) { return t[key] ? line_of(t[key]) : line_of(t); };
  ElementKind elements = ElementKind::P0;
  try {
    elements = parse_element_kind(c.elements, "trajectory.elements");
  } catch (const InputError& e) {
    throw InputError(path, at("elements"), e.field(), e.message(), e.value());
  }
  if (t["center"] && c.center.size() != 3)
    throw InputError(path, at("center"), "trajectory.center", "expected [x, y, z] (m)");
  if (!c.mesh.empty()) {
    if (t["diameter"] || t["resolution"])
      throw InputError(path, at("mesh"), "trajectory.mesh", "give either mesh or diameter/resolution, not both");
    fs::path mp = c.mesh;
    if (mp.is_relative()) mp = fs::path(path).parent_path() / mp;
    return acoustic_mesh_trajectory(read_mesh(mp.string()), mp.string(), elements);
  }
  if (c.center.empty() && !env.studied.defined)
    throw InputError(path, line_of(t), "trajectory.center",
                     "no centre: give trajectory.center or a cell with a studied_object");
  const Vec3 center = c.center.empty() ? env.studied.center() : Vec3(c.center[0], c.center[1], c.center[2]);
  try {
    return acoustic_sphere_trajectory(c.diameter, c.resolution, center, elements);
  } catch (const InputError& e) {
    const char* key = e.field() == "diameter_m" ? "diameter" : "resolution";
    throw InputError(path, at(key), std::string("trajectory.") + key, e.message(), e.value());
  }
}

}  // namespace metrobot::pipelines
