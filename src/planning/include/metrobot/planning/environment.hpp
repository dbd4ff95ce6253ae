#pragma once
// Robot cell description (YAML): obstacles as primitives or meshes, and the
// studied object. All poses are in the robot base frame: [x, y, z, roll,
// pitch, yaw] in m and rad (URDF RPY convention). Example: data/cells/table-wall.yaml
//
//   objects:
//     - name: table
//       type: box            # box | sphere | cylinder | mesh | border
//       pose: [0.4, 0, -0.02, 0, 0, 0]
//       size: [1.2, 1.0, 0.04]   # box: x y z extents; sphere: [r]; cylinder: [r, length along z]
//                                # mesh: scale [s] or [sx, sy, sz] (default 1); border: ignored
//       file: part.stl       # mesh only (STL/OBJ/PLY/MSH/MESH), relative to the YAML file
//       collision: true      # default true
//       allowed_base_contact: true   # the robot base may touch it (the table it stands on)
//   studied_object:
//     pose: [0.5, 0, 0.25, 0, 0, 0]
//     size: [0.2, 0.2, 0.3]  # bounding box extents (m)
//
// A border is an infinite plane through its pose with normal = the pose's z
// axis; the half-space behind it (negative z side) is forbidden.
//
// The keys are declared once, in CellConfig::serialize (the config archive,
// core/config_archive.hpp): the strict reader (unknown key = InputError with
// its line), the writer (Environment::to_yaml) and the key list of
// docs/CONFIG.md all walk it.
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/mesh.hpp"

namespace metrobot::plan {

/// A cell or tool mesh file (.stl, .obj, .ply, .msh, .mesh; core/mesh_io.hpp)
/// with its vertices welded (core welded(): STL stores one copy per facet),
/// so that vertex normals and offsets see the connected surface. InputError
/// naming the file and `field` when it is missing, malformed or has no triangles.
TriMesh load_mesh(const std::string& path, const std::string& field = "file");

/// One `objects:` entry as written in the YAML (before checks and meshes).
struct CellObjectConfig {
  std::string name;          ///< "" : object<i>
  std::string type;          ///< box | sphere | cylinder | mesh | border (required)
  std::vector<double> pose;  ///< [x, y, z, roll, pitch, yaw] (m, rad; required)
  std::vector<double> size;  ///< see the example above
  std::string file;          ///< mesh: relative to the YAML file
  bool collision = true;
  bool allowed_base_contact = false;
  template <class A>
  void serialize(A& a);  ///< defined in environment.cpp (YamlReader, YamlWriter, KeyLister)
  bool operator==(const CellObjectConfig&) const = default;
};

/// A cell YAML's content as written: the objects and the studied object.
struct CellConfig {
  std::vector<CellObjectConfig> objects;
  bool studied_defined = false;      ///< a `studied_object:` section is given
  std::vector<double> studied_pose;  ///< [x, y, z, roll, pitch, yaw] (required in the section)
  std::vector<double> studied_size;  ///< [sx, sy, sz] or [d] (m)
  template <class A>
  void serialize(A& a);  ///< defined in environment.cpp
  bool operator==(const CellConfig&) const = default;
};

struct CellObject {
  enum class Type { Box, Sphere, Cylinder, Mesh, Border };
  std::string name;
  Type type = Type::Box;
  Iso3 pose = Iso3::Identity();  ///< T_base_object
  Vec3 size = Vec3::Zero();      ///< box extents; sphere (r,0,0); cylinder (r,len,0); mesh scale
  std::string file;              ///< mesh path (resolved)
  TriMesh mesh;                  ///< loaded, scaled, in the object frame
  bool collision = true;
  bool allowed_base_contact = false;
  int source_line = 0;
};

struct StudiedObject {
  bool defined = false;
  Iso3 pose = Iso3::Identity();
  Vec3 size = Vec3::Zero();
  Vec3 center() const { return pose.translation(); }
};

struct Environment {
  std::string source;
  std::vector<CellObject> objects;
  StudiedObject studied;
  CellConfig config;  ///< the YAML's content as read (to_yaml() writes it back)
  /// Parses a cell YAML. InputError (file, line, field) on unknown types,
  /// negative or missing sizes, missing mesh files, malformed YAML.
  static Environment from_yaml_file(const std::string& path);
  static Environment from_yaml_string(const std::string& text, const std::string& source,
                                      const std::string& base_dir = ".");
  /// The cell YAML (every key of `config`): from_yaml_string() of it, with the
  /// same base_dir, gives the same cell.
  std::string to_yaml() const;
};

const char* to_string(CellObject::Type t);

}  // namespace metrobot::plan
