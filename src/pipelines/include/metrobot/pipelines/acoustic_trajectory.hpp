#pragma once
// The measurement trajectory of an acoustic campaign (trajectory type
// `acoustic_mesh`): a geodesic sphere or a given closed mesh, one probe pose
// per measurement point (P0: per triangle, P1: per vertex), the probe's z
// axis along the inward normal (acoustics::measurement_points), in the mesh's
// visiting order. Units m; poses in the robot base frame.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/trajectories.hpp"

namespace YAML {
class Node;
}

namespace metrobot::pipelines {

/// The `trajectory:` section (keys declared once, core/config_archive.hpp;
/// docs/CONFIG.md lists them).
struct AcousticMeshTrajectoryConfig {
  std::string type = "acoustic_mesh";
  std::vector<double> center;                                       ///< [x, y, z] m; empty: the cell's studied object
  double diameter = acoustics::GeodesicSphereOptions{}.diameter_m;  ///< m
  double resolution = acoustics::GeodesicSphereOptions{}.target_edge_m;  ///< mean edge, m
  std::string mesh;                                                      ///< a mesh file instead of the sphere
  std::string elements = "P0";
  template <class A>
  void serialize(A& a) {
    a.section("trajectory", [&] {
      a("type", type, "acoustic_mesh");
      a("center", center, "sphere centre [x, y, z], m, base frame (default: the cell's studied object)");
      a("diameter", diameter, "geodesic sphere diameter, m");
      a("resolution", resolution, "mean edge, m");
      a("mesh", mesh, "a mesh file (.msh/.ply/.mesh, base frame) instead of the sphere");
      a("elements", elements, "P0 (one point per triangle) or P1 (per vertex)");
    });
  }
};

/// Mesh and probe poses of an `acoustic_mesh` trajectory.
struct AcousticTrajectory {
  acoustics::TriMesh mesh;
  acoustics::ElementKind elements = acoustics::ElementKind::P0;
  std::vector<plan::MeasurementPose> poses;  ///< id = index in visiting order
  /// Recorded in the campaign's plan: {"sphere": {diameter_m, target_edge_m,
  /// frequency, center_m}} or {"mesh": name}, and "elements", "points".
  nlohmann::json summary = nlohmann::json::object();
};
/// On the geodesic sphere of `diameter_m` and mean edge `resolution_m` about
/// `center_m`. InputError naming diameter_m / target_edge_m (GeodesicSphereOptions).
AcousticTrajectory acoustic_sphere_trajectory(double diameter_m, double resolution_m, const Vec3& center_m,
                                              acoustics::ElementKind elements);
/// On a given mesh (`name` recorded in the summary).
AcousticTrajectory acoustic_mesh_trajectory(acoustics::TriMesh mesh, const std::string& name,
                                            acoustics::ElementKind elements);

/// A campaign file's `trajectory:` (type acoustic_mesh) section: the mesh
/// (`mesh: FILE`, relative to `config_path`) or the geodesic sphere
/// (`diameter`, `resolution`, `center`, default: the cell's studied object).
/// InputError with file, line and key on bad input.
AcousticTrajectory acoustic_trajectory(const YAML::Node& trajectory, const std::string& config_path,
                                       const plan::Environment& env);

}  // namespace metrobot::pipelines
