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
  /// Parses a cell YAML. InputError (file, line, field) on unknown types,
  /// negative or missing sizes, missing mesh files, malformed YAML.
  static Environment from_yaml_file(const std::string& path);
  static Environment from_yaml_string(const std::string& text, const std::string& source,
                                      const std::string& base_dir = ".");
};

const char* to_string(CellObject::Type t);

}  // namespace metrobot::plan
