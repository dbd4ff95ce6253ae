#pragma once
// Reference objects for scans: generated closed triangle meshes, the shipped
// Stanford bunny (data/objects/bunny.ply, 10 cm, see LICENSE-bunny.md), and
// mesh files (PLY read here with file:line errors; STL / OBJ / OFF / glTF
// through Open3D's reader). All meshes are in metres in their own object
// frame; `transformed(mesh, T_base_object)` places one in the robot base frame.
// Generated shapes have outward (counter-clockwise) triangles, and are closed.
#include <string>
#include <vector>

#include "metrobot/core/mesh_io.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

/// Box of the given edge lengths, centred at the origin (12 triangles).
TriMesh make_box(const Vec3& size_m);
/// Cylinder along z, centred at the origin, with `segments` facets around
/// (vertices on the true circle) and flat caps.
TriMesh make_cylinder(double radius_m, double height_m, int segments = 128);
/// Geodesic sphere (icosahedron subdivided `subdivisions` times, 20 * 4^s
/// triangles, vertices on the sphere), centred at the origin.
TriMesh make_sphere(double radius_m, int subdivisions = 5);
/// Non-symmetric composite of three overlapping closed parts (each oriented
/// outwards; the parts interpenetrate, so some triangles lie inside another
/// part and are never visible): for size L, a box L x 0.6L x 0.4L centred at
/// the origin, a cylinder (radius 0.15L, height 0.5L, axis z) at
/// (0.25L, 0.1L, 0.4L) standing on the box, and a sphere of radius 0.18L at
/// (-0.42L, -0.15L, 0.28L) sunk into the box's top edge at -x
/// (bounds [-0.6L, 0.5L] x [-0.33L, 0.3L] x [-0.2L, 0.65L]).
TriMesh make_composite(double size_m = 0.1);

/// The Stanford bunny as shipped in data/objects/bunny.ply (bounding box
/// centred at the origin, z up, largest extent 0.100 m); `path` is that file
/// (the jobs layer finds it with find_data_file("objects/bunny.ply")).
TriMesh load_bunny(const std::string& path);

/// A reference object by name: "bunny" (needs `bunny_path`), "box:SX,SY,SZ",
/// "cylinder:R,H", "sphere:R", "composite[:L]" (metres), or else a mesh file path.
TriMesh reference_object(const std::string& spec, const std::string& field = "reference",
                         const std::string& bunny_path = "");

/// A PLY file (core/mesh_io.hpp: ASCII, binary little- or big-endian;
/// vertices, optional per-vertex normals, faces fanned into triangles; a
/// point cloud has no triangles), whatever its extension. Errors name the
/// file and the header / ASCII body line.
using PlyData = MeshData;
PlyData read_ply(const std::string& path);
/// Binary little-endian PLY (double coordinates) of a mesh or cloud (no faces),
/// with optional per-vertex normals.
std::string format_ply(const TriMesh& mesh, const std::vector<Vec3>& normals = {}, const std::string& comment = {});

/// Reads a triangle mesh file (.ply, .stl, .obj, .msh, .mesh through
/// core/mesh_io.hpp; .off, .gltf, .glb through Open3D) and checks it
/// (check_mesh). InputError names the file and `field`.
TriMesh load_mesh(const std::string& path, const std::string& field = "reference");

/// InputError (source, field) when the mesh has no triangles, an index out of
/// range, non-finite vertices or zero total area.
void check_mesh(const TriMesh& mesh, const std::string& source, const std::string& field = "");

struct MeshStats {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  ///< axis-aligned bounds
  double area_m2 = 0;
  double volume_m3 = 0;  ///< signed (divergence theorem), positive for outward triangles
  bool closed = false;   ///< every edge shared by exactly two triangles, in opposite directions
  int boundary_edges = 0;
};
MeshStats mesh_stats(const TriMesh& mesh);

double largest_extent(const TriMesh& mesh);
/// Uniform scale about the object-frame origin.
TriMesh scaled(const TriMesh& mesh, double scale);
/// Uniform scale about the origin so that the largest bounding-box extent is L.
TriMesh scaled_to_size(const TriMesh& mesh, double largest_extent_m);
TriMesh transformed(const TriMesh& mesh, const Iso3& T_new_old);

}  // namespace metrobot::scan
