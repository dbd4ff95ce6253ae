#pragma once
// Per-format readers and writers behind core/mesh_io.hpp (private to core).
#include <string>

#include "metrobot/core/mesh_io.hpp"

namespace metrobot::mesh_formats {

MeshData parse_ply(const std::string& data, const std::string& source);
std::string format_ply(const TriMesh& mesh, const MeshWriteOptions& options);
MeshData parse_stl(const std::string& data, const std::string& source);
std::string format_stl(const TriMesh& mesh, const MeshWriteOptions& options);
MeshData parse_obj(const std::string& data, const std::string& source);
std::string format_obj(const TriMesh& mesh, const MeshWriteOptions& options);
MeshData parse_gmsh(const std::string& data, const std::string& source);
std::string format_gmsh(const TriMesh& mesh, const MeshWriteOptions& options);
MeshData parse_medit(const std::string& data, const std::string& source);
std::string format_medit(const TriMesh& mesh, const MeshWriteOptions& options);

}  // namespace metrobot::mesh_formats
