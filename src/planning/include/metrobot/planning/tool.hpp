#pragma once
// Tools made from a mesh (STL/OBJ): visual mesh, collision mesh inflated by a
// safety distance, TCP frame and mass; they attach to any robot's flange.
// A tool directory holds tool.yaml, visual.stl, collision.stl.
#include <string>
#include <vector>

#include "metrobot/planning/collision_world.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::plan {

/// tool.yaml as written: every key required. Declared once in serialize()
/// (the config archive, core/config_archive.hpp; defined in tool.cpp for
/// YamlReader, YamlWriter and KeyLister): ToolDescription::load reads it
/// strictly, ToolDescription::yaml writes it.
struct ToolConfig {
  std::string name = "tool";
  std::string visual = "visual.stl";             ///< relative to the tool folder
  std::string collision = "collision.stl";       ///< relative to the tool folder
  std::vector<double> tcp = {0, 0, 0, 0, 0, 0};  ///< TCP in the flange frame [x, y, z, roll, pitch, yaw] (m, rad)
  double safety_distance = 0.0;                  ///< m, [0, 0.5)
  double mass = 0.0;                             ///< kg, [0, 100)
  template <class A>
  void serialize(A& a);
  bool operator==(const ToolConfig&) const = default;
};

struct ToolDescription {
  std::string name = "tool";
  TriMesh visual;                        ///< flange frame, m
  TriMesh collision;                     ///< visual grown by safety_distance_m along vertex normals
  Iso3 T_flange_tcp = Iso3::Identity();  ///< TCP (sensor) frame in the flange frame
  double safety_distance_m = 0.0;
  double mass_kg = 0.0;
  std::string dir;  ///< where it was loaded from

  /// Builds a tool from a mesh file (units: m; use `scale` for mm files).
  /// InputError naming the parameter (safety_distance_m in [0, 0.5),
  /// mass_kg in [0, 100), scale > 0, mesh_path unreadable or not in metres).
  static ToolDescription from_mesh(const std::string& mesh_path, const Iso3& T_flange_tcp, double safety_distance_m,
                                   double mass_kg, const std::string& name = "tool", double scale = 1.0);
  /// Loads DIR/tool.yaml (+ its meshes). InputError naming file/line/field.
  static ToolDescription load(const std::string& dir);
  /// tool.yaml text (meshes are referenced as visual.stl / collision.stl).
  std::string yaml() const;
  /// tool.yaml's content (what yaml() writes).
  ToolConfig config() const;
  /// Reads tool.yaml text strictly (`path` names it in errors): InputError
  /// naming file, line and key (unknown, missing, wrong type, out of range).
  static ToolConfig read_config(const std::string& text, const std::string& path);
  ToolGeometry geometry() const;
};

/// ASCII STL of a mesh.
std::string stl_text(const TriMesh& mesh, const std::string& name);

/// The robot URDF with the tool attached to `flange_link` (fixed joint), a
/// `<name>` link with visual / collision meshes and inertial, and a
/// `<name>_tcp` link at the TCP. Mesh paths are written as given.
/// InputError naming flange_link when the robot has no such link.
std::string robot_with_tool_urdf(const RobotModel& robot, const std::string& flange_link, const ToolDescription& tool,
                                 const std::string& visual_uri, const std::string& collision_uri);

}  // namespace metrobot::plan
