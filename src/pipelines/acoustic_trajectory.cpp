// The acoustic_mesh trajectory: a mesh and the probe poses on it.
#include "metrobot/pipelines/acoustic_trajectory.hpp"

namespace metrobot::pipelines {

using namespace metrobot::acoustics;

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

}  // namespace metrobot::pipelines
