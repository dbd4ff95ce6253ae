#pragma once
// Triangle mesh files, chosen by extension (case-insensitive):
//   .ply   PLY, ASCII or binary (little / big endian); vertex x y z, optional
//          nx ny nz, a face index list (polygons fanned), other elements skipped
//   .stl   STL, ASCII or binary (float32 coordinates); identical corners joined
//   .obj   Wavefront OBJ: v and f records (v, v/vt, v//vn, v/vt/vn, negative
//          indices; polygons fanned); other records ignored
//   .msh   Gmsh MSH 2.2 ASCII, 3-node triangles (points and lines skipped)
//   .mesh  Medit (also FreeFEM's output: quadrilaterals split, edges, corners,
//          normals, volume elements skipped, '#' comments)
// Readers check only what the file says: numbers, counts, indices in range,
// finite coordinates; errors are InputError naming the file, the line (0 for
// binary bodies) and the field. What a surface must be (closed, no duplicate
// nodes, non-zero area) is the caller's check.
#include <string>
#include <vector>

#include "metrobot/core/mesh.hpp"

namespace metrobot {

enum class MeshFormat { Ply, Stl, Obj, Gmsh, Medit };
const char* to_string(MeshFormat format);

/// The format of `path` by its extension; InputError naming the file and
/// `field` when the extension is none of the above.
MeshFormat mesh_format_from_path(const std::string& path, const std::string& field = "file");

/// A mesh as read, with the per-vertex normals the file carried (PLY nx ny nz;
/// empty otherwise).
struct MeshData {
  TriMesh mesh;
  std::vector<Vec3> normals;
};

/// Parses file contents; `source` names the file in errors.
MeshData parse_mesh(const std::string& data, const std::string& source, MeshFormat format);
/// Reads `path` in the format of its extension. InputError naming the file
/// and `field` when it does not exist, has an unknown extension or is malformed.
MeshData read_mesh_file(const std::string& path, const std::string& field = "file");

struct MeshWriteOptions {
  bool binary = false;                ///< PLY: binary little-endian; ASCII otherwise (other formats: ASCII)
  std::vector<std::string> comments;  ///< PLY "comment" lines, OBJ and Medit "#" lines (after the first line)
  std::string name = "mesh";  ///< STL solid name; Gmsh: physical name of the triangles when `gmsh_physical_name`
  bool gmsh_physical_name = false;
  std::vector<Vec3> normals;   ///< PLY: per-vertex nx ny nz (empty or one per vertex)
  bool float_normals = false;  ///< PLY: normals as float (coordinates are always double)
};

/// File contents in `format`. Coordinates are written in the shortest form
/// that reads back bit-identical (binary PLY: as doubles), except STL
/// (float32 by definition, 9 significant digits).
std::string format_mesh(const TriMesh& mesh, MeshFormat format, const MeshWriteOptions& options = {});

}  // namespace metrobot
