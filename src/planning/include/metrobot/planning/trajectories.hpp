#pragma once
// Standard measurement trajectories: sensor poses around the studied object,
// the sensor axis (z of the returned frames) pointing at the object centre
// (or along the inward normal of a measurement mesh), in the order a robot
// would visit them (rings from the top down, serpentine in azimuth).
//
// YAML (`trajectory:` section):
//   type: sphere   # sphere | circle | line | rings | mesh
//   center: [x, y, z]        # default: the cell's studied object centre
//   diameter: 0.5            # sphere
//   resolution: 0.05         # sphere: target spacing between points (m)
//   min_elevation: -1.5708   # sphere: drop points below this elevation (rad)
//   latitude: 0.785          # circle: elevation of the circle (rad)
//   radius: 0.25             # circle, rings: distance from the centre (m)
//   count: 20                # circle, line, rings (per ring)
//   latitudes: [1.047, 0.785, 0.524]   # rings
//   start: [x, y, z]  end: [x, y, z]   # line
//   file: mesh.stl           # mesh: its vertices are the measurement points
//   pose: [x, y, z, r, p, y] # mesh: placement of the mesh in the base frame
//   offset: 0.0              # mesh: stand-off along the outward normal (m)
// The keys are declared once, in TrajectorySpec::serialize (the config
// archive, core/config_archive.hpp): strict reading, to_yaml() and the key list.
#include <string>
#include <vector>

#include "metrobot/planning/environment.hpp"

namespace metrobot::plan {

struct TrajectorySpec {
  std::string type = "sphere";
  bool center_given = false;
  Vec3 center = Vec3::Zero();
  double diameter = 0.5, resolution = 0.05, min_elevation = -M_PI / 2;
  double latitude = 0.0, radius = 0.25;
  int count = 20;
  std::vector<double> latitudes;
  Vec3 start = Vec3::Zero(), end = Vec3::Zero();
  std::string file;
  Iso3 mesh_pose = Iso3::Identity();
  double offset = 0.0;
  std::string source;  ///< file the spec came from (messages)
  int source_line = 0;
  /// The keys, once (defined in trajectories.cpp for YamlReader, YamlWriter
  /// and KeyLister); checks of a key's shape throw InputError(line 0, key).
  template <class A>
  void serialize(A& a);
  /// From a YAML mapping (the `trajectory:` section of a file holding one and
  /// other sections, or the file's own mapping); `file` resolved against base_dir.
  static TrajectorySpec from_yaml_file(const std::string& path);
  static TrajectorySpec from_yaml_string(const std::string& text, const std::string& source,
                                         const std::string& base_dir = ".");
  /// The effective spec as a `trajectory:` section (every key; `file` as
  /// resolved): from_yaml_string() of it gives the same spec.
  std::string to_yaml() const;
  void validate() const;
};

struct MeasurementPose {
  int id = 0;
  Iso3 T_base_sensor = Iso3::Identity();  ///< z axis: sensor axis, pointing at the object
};

/// Generates the poses. InputError if no centre is known (no `center` and no
/// studied object), or for a degenerate spec.
std::vector<MeasurementPose> generate_trajectory(const TrajectorySpec& spec, const Environment& env);

/// look_frame(p, dir, x_hint) lives in core/geometry.hpp (shared with acoustics and scan).
using metrobot::look_frame;

}  // namespace metrobot::plan
