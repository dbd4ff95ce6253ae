#pragma once
// Measurement meshes for acoustic campaigns.
//
// Units: metres. Frame: every coordinate is in the robot base frame; a
// geodesic sphere is centred on `center_m` (a parameter, default the origin).
// Triangles are wound counter-clockwise seen from outside (outward normals).
//
// Element kinds: P0 measures at one point per triangle (for a sphere, the
// centroid pushed radially onto the sphere); P1 measures at the vertices.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/mesh.hpp"

namespace metrobot::acoustics {

/// Triangle surface mesh: the core type (core/mesh.hpp). What acoustics adds
/// (the element kind a mesh was made for, measurement points and normals)
/// travels beside it.
using TriMesh = metrobot::TriMesh;

enum class ElementKind { P0, P1 };
/// "P0" / "P1" (case-insensitive); InputError naming `field` otherwise.
ElementKind parse_element_kind(const std::string& text, const std::string& field = "elements");
const char* to_string(ElementKind kind);

struct GeodesicSphereOptions {
  double diameter_m = 0.5;
  double target_edge_m = 0.05;  ///< the subdivision frequency is chosen so the mean edge is closest to this
  Vec3 center_m = Vec3::Zero();
  /// InputError naming the field when diameter or edge is not positive and
  /// finite, or when the edge needs a frequency above 200.
  void validate() const;
};

/// Class-I geodesic sphere: an icosahedron whose faces are split into
/// nu^2 triangles, vertices projected on the sphere. 10 nu^2 + 2 vertices,
/// 20 nu^2 triangles. `frequency_out` receives nu.
TriMesh geodesic_sphere(const GeodesicSphereOptions& options, int* frequency_out = nullptr);
/// The frequency geodesic_sphere() would choose.
int geodesic_frequency(double diameter_m, double target_edge_m);

struct EdgeStats {
  double mean_m = 0, min_m = 0, max_m = 0;
  int count = 0;
};
EdgeStats edge_statistics(const TriMesh& mesh);

/// Quality checks used when reading a mesh: indices in range, no degenerate
/// triangle, watertight (every edge shared by exactly two triangles), no
/// duplicate nodes (two vertices closer than `duplicate_tol_m`). Throws
/// InputError naming `source` (a file or flag) and what is wrong.
void check_mesh(const TriMesh& mesh, const std::string& source, double duplicate_tol_m = 1e-9);

/// A point where the robot places the microphone.
struct MeasurementPoint {
  Vec3 position_m;     ///< base frame
  Vec3 inward_normal;  ///< unit; the probe axis points along it
  Iso3 T_base_probe;   ///< probe pose: z axis = inward normal, x axis tangent (deterministic)
  int element = -1;    ///< triangle (P0) or vertex (P1) index in the mesh
};

/// Least-squares sphere through the vertices; true (and centre, radius) when
/// every vertex lies on it within `rel_tol` * radius.
bool fit_sphere(const std::vector<Vec3>& points, Vec3& center_m, double& radius_m, double rel_tol = 1e-6);

/// Measurement points of a mesh, in visiting order. P1: the vertices, normal =
/// area-weighted mean of the adjacent triangle normals. P0: the triangle
/// centroids; when the mesh is a sphere (fit_sphere) the centroids are pushed
/// radially onto it and the normals are radial; any other closed mesh gets
/// the centroids and normals of the BEM's curved PN elements (bem.hpp), so
/// measurements match the BEM's collocation points; an open mesh, the flat
/// centroids and triangle normals.
/// Visiting order: bands of polar angle about the sphere centre (or the mean
/// vertex), band height about the mean point spacing, serpentine in azimuth
/// (even bands increasing, odd bands decreasing), so the robot sweeps
/// ring after ring without long jumps.
std::vector<MeasurementPoint> measurement_points(const TriMesh& mesh, ElementKind kind);

/// True when x lies inside the closed, outward-wound mesh (winding number from
/// the solid angles of the triangles, Van Oosterom & Strackee 1983: 4 pi
/// inside, 0 outside).
bool inside_closed_mesh(const TriMesh& mesh, const Vec3& x);

/// Probe pose with the z axis along `inward_normal` at `position_m`.
Iso3 probe_pose(const Vec3& position_m, const Vec3& inward_normal);

// ---- files (ASCII, metres; core/mesh_io.hpp reads and writes them). ----
// Readers run check_mesh(). Writers given an element kind record it (PLY and
// Medit: a comment "metrobot elements P1"; Gmsh: the triangles' physical
// name), so that a command reading the mesh measures at the points it was
// made for.
/// Gmsh MSH 2.2 ASCII, 3-node triangles (type 2). Points and lines are skipped
/// when reading; other element types are InputErrors with the line.
std::string format_gmsh(const TriMesh& mesh, std::optional<ElementKind> kind = std::nullopt);
TriMesh parse_gmsh(const std::string& text, const std::string& source);
/// ASCII PLY: vertex x,y,z (other vertex properties ignored) and a face list.
std::string format_ply(const TriMesh& mesh, std::optional<ElementKind> kind = std::nullopt);
TriMesh parse_ply(const std::string& text, const std::string& source);
/// Medit .mesh (MeshVersionFormatted, Dimension 3, Vertices, Triangles; also
/// FreeFEM's output: Quadrilaterals are split, Edges / Corners / Ridges /
/// Required* / Normals / Tangents / volume elements are skipped, '#' comments).
std::string format_medit(const TriMesh& mesh, std::optional<ElementKind> kind = std::nullopt);
TriMesh parse_medit(const std::string& text, const std::string& source);
/// The element kind a file written above records, if any.
std::optional<ElementKind> declared_element_kind(const std::string& text);

/// By extension (.msh, .ply, .mesh, and .stl, .obj; core/mesh_io.hpp),
/// checked (check_mesh). InputError naming the file otherwise. `declared`
/// receives the element kind the file records (nullopt when it says nothing).
TriMesh read_mesh(const std::string& path, std::optional<ElementKind>* declared = nullptr);
std::string format_mesh_for_path(const TriMesh& mesh, const std::string& path,
                                 std::optional<ElementKind> kind = std::nullopt);

}  // namespace metrobot::acoustics
